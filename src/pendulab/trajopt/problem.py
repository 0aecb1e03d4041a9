"""Problem definitions: the quadratic cost and the swing-up problem of SPEC.md 4.2."""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from .._typing import ArrayLike, FloatArray
from ..dynamics import energy as total_energy
from ..dynamics.angles import HANGING, UPRIGHT
from ..errors import OptionError, ParameterError, ShapeError
from ..params import ModelParams, load
from ..params.yaml_format import parse_yaml

__all__ = ["QuadraticCost", "TrajOptProblem", "paper_problem", "as_weight_matrix",
           "check_actuated"]


def as_weight_matrix(value: ArrayLike, n: int, name: str,
                     selection: ArrayLike | None = None) -> FloatArray:
    """A symmetric (n, n) weight matrix from a scalar, a diagonal (n,) or an (n, n) array.

    A scalar with ``selection`` (the actuation diagonal) weighs the active inputs only.
    Entries of passive inputs are zeroed when ``selection`` is given.
    """
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        diag = np.full(n, float(arr))
        mat = np.diag(diag if selection is None else diag * np.asarray(selection))
    elif arr.shape == (n,):
        mat = np.diag(arr)
    elif arr.shape == (n, n):
        mat = 0.5 * (arr + arr.T)
    else:
        raise ShapeError(f"{name} must be a scalar, shape ({n},) or ({n}, {n}), got {arr.shape}")
    if not np.all(np.isfinite(mat)):
        raise OptionError(f"{name} contains non-finite weights")
    tol = 1e-12 * max(1.0, float(np.abs(mat).max()))
    if np.linalg.eigvalsh(mat).min() < -tol:
        raise OptionError(f"{name} must be positive semi-definite, got diagonal {np.diag(mat)}")
    if selection is not None:
        s = np.asarray(selection, dtype=bool)
        mat = mat * np.outer(s, s)
    return mat


@dataclass(frozen=True)
class QuadraticCost:
    """``l = e^T Q e + u^T R u + w (E - E*)^2``, ``l_f = e^T Qf e + w_f (E - E*)^2``.

    ``e`` is the state error to the goal/reference with wrapped angles (rad, rad/s), ``u`` the
    torque (N m), ``E`` the total energy (J). ``Q``, ``Qf`` (4, 4) and ``R`` (2, 2): given
    as scalars, diagonals or matrices (checked: finite, positive semi-definite). Build one
    with :meth:`from_weights` to weigh the active inputs only.
    """

    Q: np.ndarray
    R: np.ndarray
    Qf: np.ndarray
    energy: float = 0.0
    energy_final: float = 0.0

    def __post_init__(self) -> None:
        for name, n in (("Q", 4), ("R", 2), ("Qf", 4)):
            object.__setattr__(self, name, as_weight_matrix(getattr(self, name), n, name))
        for name in ("energy", "energy_final"):
            w = getattr(self, name)
            if not np.isfinite(w) or w < 0:
                raise OptionError(f"{name} weight must be finite and >= 0, got {w}")
            object.__setattr__(self, name, float(w))

    @classmethod
    def from_weights(cls, Q: ArrayLike, R: ArrayLike, Qf: ArrayLike, *, energy: float = 0.0,
                     energy_final: float = 0.0,
                     selection: ArrayLike | None = None) -> QuadraticCost:
        """The cost from weights given as scalars, diagonals or matrices.

        A scalar ``R`` weighs the active inputs only (``selection`` is the actuation
        diagonal, e.g. ``params.selection``).
        """
        return cls(np.asarray(Q), as_weight_matrix(R, 2, "R", selection), np.asarray(Qf),
                   energy, energy_final)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (for metadata and result files)."""
        return {"Q": self.Q.tolist(), "R": self.R.tolist(), "Qf": self.Qf.tolist(),
                "energy": self.energy, "energy_final": self.energy_final}


def check_actuated(params: ModelParams) -> None:
    """Raise :class:`ParameterError` when no active joint has a positive torque limit."""
    limits = params.torque_limit * params.selection
    if not np.any(limits > 0):
        active = ", ".join(f"joint {j + 1} (tl{j + 1} = {params.torque_limit[j]:g})"
                           for j in params.active_joints)
        raise ParameterError(
            f"the {params.robot} has no usable input: the torque limit of its active "
            f"{active} is 0 N m; set a positive torque limit (e.g. torque_limit=5.0)")


def _state(value: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (4,):
        raise ShapeError(f"{name} must have shape (4,) [q1, q2, dq1, dq2], got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise OptionError(f"{name} must be finite, got {arr}")
    return arr


@dataclass(frozen=True)
class TrajOptProblem:
    """A swing-up problem: model, cost, horizon ``N`` steps of ``dt`` s, start and goal.

    The stage-cost sum is scaled by ``1 / (N - 1)``, the final cost is not (SPEC.md 4.2).
    Torque bounds are the model's limits on the active joints; passive inputs are 0.
    """

    params: ModelParams
    cost: QuadraticCost
    N: int
    dt: float
    x0: np.ndarray = field(default_factory=lambda: HANGING.copy())
    goal: np.ndarray = field(default_factory=lambda: UPRIGHT.copy())

    def __post_init__(self) -> None:
        if not isinstance(self.params, ModelParams):
            raise ParameterError(f"params must be a ModelParams, got {type(self.params).__name__}")
        if isinstance(self.N, bool) or int(self.N) != self.N or self.N < 2:
            raise OptionError(f"N (number of steps) must be an integer >= 2, got {self.N!r}")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise OptionError(f"dt must be a positive time step in s, got {self.dt!r}")
        object.__setattr__(self, "N", int(self.N))
        object.__setattr__(self, "dt", float(self.dt))
        object.__setattr__(self, "x0", _state(self.x0, "x0"))
        object.__setattr__(self, "goal", _state(self.goal, "goal"))
        check_actuated(self.params)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Input bounds ``(lo, hi)`` (2,) in N m: the torque limits, 0 on passive joints."""
        hi = self.params.torque_limit * self.params.selection
        return -hi, hi

    @property
    def scale(self) -> float:
        """Factor on the stage-cost sum, ``1 / (N - 1)``."""
        return 1.0 / (self.N - 1)

    @property
    def goal_energy(self) -> float:
        """Total energy at the goal (J)."""
        return float(total_energy(self.params, self.goal))


def _presets() -> dict[str, Any]:
    data = (resources.files("pendulab.trajopt") / "presets" / "paper.yml").read_bytes()
    presets: dict[str, Any] = parse_yaml(data, "trajopt preset file paper.yml")
    return presets


def paper_problem(robot: str = "acrobot", model: str = "M1", **changes: Any) -> TrajOptProblem:
    """The paper's swing-up problem (SPEC.md 4.2) for ``robot`` on ``model``.

    The model is the ideal ``.1`` variant (``Ir = b = cf = 0``) with a 5 N m limit;
    ``changes`` override fields of the problem (e.g. ``N=2000``).
    """
    data = _presets()
    robot = str(robot).lower()
    if robot not in data["weights"]:
        raise OptionError(f"no paper weights for robot {robot!r}; expected one of "
                          f"{', '.join(data['weights'])}")
    common = data["problem"]
    params = load(model, robot=robot, variant=common["variant"],
                  torque_limit=common["torque_limit"])
    w = data["weights"][robot]
    cost = QuadraticCost.from_weights(w["Q"], w["R"], w["Qf"], selection=params.selection)
    values = dict(params=params, cost=cost, N=common["N"], dt=common["dt"],
                  x0=np.array(common["x0"], dtype=float), goal=UPRIGHT.copy())
    values.update(changes)
    return TrajOptProblem(**values)
