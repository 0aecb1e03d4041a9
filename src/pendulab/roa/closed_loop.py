"""The closed loop whose region of attraction is estimated: a plant under saturated LQR.

Everything here works in error coordinates ``e = x - x*`` with a leading batch axis:
states ``E`` (n, d), inputs ``U`` (n, m). A :class:`Plant` is one elementwise function
``fn(e, u) -> de/dt`` (tuples of floats, numpy arrays or pydrake symbolic expressions, like
:mod:`pendulab.dynamics.equations`), so the sampling estimators and the SOS polynomial
model evaluate the same code. :class:`PendulumPlant` calls the package's one copy of the
equations of motion.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numba
import numpy as np

from .._typing import ArrayLike, FloatArray
from ..control.lqr import LQRController, lqr_policy
from ..dynamics import equations as eq
from ..dynamics import integrators
from ..dynamics.angles import UPRIGHT, wrap_to_pi
from ..errors import OptionError, ShapeError
from ..params import ModelParams
from .ellipsoid import check_lyapunov_matrix, quadratic_form

__all__ = ["Plant", "LinearPlant", "PendulumPlant", "ClosedLoop", "lqr_closed_loop",
           "stable_step", "DT_LADDER", "PENDULUM_BOX"]

#: Candidate integration steps (s) for closed-loop simulations, largest first.
DT_LADDER = (0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002, 0.0001)
#: ``|lambda| dt`` allowed for RK4 (its real-axis stability limit is about 2.785).
_RK4_MARGIN = 1.5
#: Default search box of the pendulum: |angle errors| <= pi rad, |velocities| <= 10 rad/s.
PENDULUM_BOX = (np.pi, np.pi, 10.0, 10.0)
#: States beyond this magnitude count as diverged.
_DIVERGED = 1e6


class Plant:
    """Open-loop vector field ``de/dt = fn(e, u)`` in error coordinates.

    ``fn(e, u)`` takes a d-tuple ``e`` and an m-tuple ``u`` and returns a d-tuple; it must
    be elementwise (floats, arrays, pydrake expressions). ``angles`` lists the coordinates
    that are angles (wrapped into (-pi, pi] before the feedback and the success test).
    ``box`` (d,) bounds the region the estimators search (``|e_i| <= box_i``).
    """

    #: What the symbolic model leaves out (recorded with SOS estimates).
    symbolic_notes = ""

    def __init__(self, fn: Callable[[tuple[Any, ...], tuple[Any, ...]], Sequence[Any]],
                 dim: int, n_inputs: int, angles: Sequence[int] = (),
                 box: ArrayLike | None = None, name: str = "") -> None:
        self.fn, self.dim, self.n_inputs = fn, int(dim), int(n_inputs)
        self.angles = tuple(int(i) for i in angles)
        self.box = None if box is None else np.broadcast_to(
            np.asarray(box, dtype=np.float64), (self.dim,)).copy()
        self.name = name

    def rhs(self, E: np.ndarray, U: np.ndarray) -> np.ndarray:
        """``de/dt`` (n, d) for states ``E`` (n, d) and inputs ``U`` (n, m)."""
        out = self.fn(tuple(E.T), tuple(U.T))
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    def step(self, E: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """One classic RK4 step (inputs held over the step), (n, d) -> (n, d)."""
        k1 = self.rhs(E, U)
        k2 = self.rhs(E + 0.5 * dt * k1, U)
        k3 = self.rhs(E + 0.5 * dt * k2, U)
        k4 = self.rhs(E + dt * k3, U)
        return E + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def symbolic(self, e: Sequence[Any], u: Sequence[Any]) -> tuple[Any, ...]:
        """The vector field on symbolic ``e``, ``u`` (for the SOS polynomial model)."""
        return tuple(self.fn(tuple(e), tuple(u)))

    def wrap(self, E: ArrayLike) -> FloatArray:
        """Errors with the angle coordinates wrapped into (-pi, pi], (n, d)."""
        E = np.array(E, dtype=np.float64)
        if self.angles:
            E[..., list(self.angles)] = wrap_to_pi(E[..., list(self.angles)])
        return E

    def feedback(self, E: ArrayLike, K: np.ndarray, u_max: np.ndarray) -> FloatArray:
        """Saturated linear feedback ``clip(-K wrap(e), -u_max, u_max)``, (n, m)."""
        return np.clip(-self.wrap(E) @ K.T, -u_max, u_max)

    def run_feedback(self, E0: ArrayLike, K: np.ndarray, u_max: np.ndarray, n_steps: int,
                     dt: float) -> tuple[FloatArray, np.ndarray]:
        """Integrate ``n_steps`` RK4 steps of ``dt`` s under :meth:`feedback` from ``E0`` (n, d).

        All rows run at once, the input held over each step. Returns the final states (n, d)
        and a mask (n,) of runs that stayed finite and bounded; diverged runs are frozen at
        zero.
        """
        E = np.array(E0, dtype=np.float64, ndmin=2)
        alive = np.ones(E.shape[0], dtype=bool)
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(n_steps):
                E = self.step(E, self.feedback(E, K, u_max), dt)
                bad = ~np.all(np.isfinite(E) & (np.abs(E) < _DIVERGED), axis=1)
                if np.any(bad):
                    alive &= ~bad
                    E[bad] = 0.0
        return E, alive


class LinearPlant(Plant):
    """``de/dt = A e + B u`` with ``A`` (d, d), ``B`` (d, m).

    Its ROA under unsaturated stabilising feedback is the whole space (a reference case for
    the estimators).
    """

    def __init__(self, A: ArrayLike, B: ArrayLike, box: ArrayLike | None = None,
                 name: str = "linear") -> None:
        A = np.atleast_2d(np.asarray(A, dtype=np.float64))
        B = np.asarray(B, dtype=np.float64).reshape(A.shape[0], -1)
        if A.shape[0] != A.shape[1]:
            raise ShapeError(f"A must be square, got {A.shape}")
        self.A, self.B = A, B
        a, b = A.tolist(), B.tolist()

        def fn(e: tuple[Any, ...], u: tuple[Any, ...]) -> tuple[Any, ...]:
            return tuple(sum(a[i][j] * e[j] for j in range(len(e)))
                         + sum(b[i][k] * u[k] for k in range(len(u))) for i in range(len(e)))

        super().__init__(fn, A.shape[0], B.shape[1], box=box, name=name)


class PendulumPlant(Plant):
    """The double pendulum about ``goal`` (default upright), driven on its active joints.

    Inputs are the active joints' torques (m = 1 for the acrobot and pendubot). The
    numeric path steps with :func:`pendulab.dynamics.integrators.rk4`, exactly as
    :func:`pendulab.sim.simulate` does with ``control_dt = dt``.
    """

    symbolic_notes = ("Coulomb friction cf atan(100 dq) left out of the polynomial model "
                      "(its Taylor series converges only for |dq| < 0.01 rad/s)")

    def __init__(self, params: ModelParams, goal: ArrayLike = UPRIGHT) -> None:
        self.params = params
        self.goal = np.asarray(goal, dtype=np.float64)
        self.active = params.active_joints
        self.pv = params.as_array()
        super().__init__(self._field_fn(self.pv), 4, len(self.active), angles=(0, 1),
                         box=PENDULUM_BOX, name=params.name or "pendulum")

    def _field_fn(self, pv: Sequence[float] | np.ndarray
                  ) -> Callable[[tuple[Any, ...], tuple[Any, ...]], tuple[Any, ...]]:
        goal = [float(g) for g in self.goal]
        active = self.active

        def fn(e: tuple[Any, ...], u: tuple[Any, ...]) -> tuple[Any, ...]:
            torque = [0.0 * e[0], 0.0 * e[0]]
            for k, j in enumerate(active):
                torque[j] = u[k]
            return eq.state_derivative(pv, goal[0] + e[0], goal[1] + e[1], goal[2] + e[2],
                                       goal[3] + e[3], torque[0], torque[1])

        return fn

    def _torques(self, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        full = np.zeros((U.shape[0], 2))
        full[:, list(self.active)] = U
        return full[:, 0], full[:, 1]

    def step(self, E: np.ndarray, U: np.ndarray, dt: float) -> np.ndarray:
        """One RK4 step of the package's integrator, (n, 4) -> (n, 4)."""
        x = tuple(self.goal[i] + E[:, i] for i in range(4))
        xn = integrators.rk4(self.pv, x, self._torques(U), dt)
        return np.stack([xn[i] - self.goal[i] for i in range(4)], axis=-1)

    def symbolic(self, e: Sequence[Any], u: Sequence[Any]) -> tuple[Any, ...]:
        """The vector field on symbolic ``e``, ``u``, without Coulomb friction."""
        ideal = self.params.replace(cf1=0.0, cf2=0.0)
        return tuple(self._field_fn(ideal.as_array().tolist())(tuple(e), tuple(u)))

    def run_feedback(self, E0: ArrayLike, K: np.ndarray, u_max: np.ndarray, n_steps: int,
                     dt: float) -> tuple[FloatArray, np.ndarray]:
        """Compiled version of :meth:`Plant.run_feedback`.

        One numba loop over the runs, with the LQR policy of
        :class:`~pendulab.control.lqr.LQRController`.
        """
        K_full = np.zeros((2, 4))
        limits = np.zeros(2)
        K_full[list(self.active)] = K
        limits[list(self.active)] = u_max
        data = np.concatenate([K_full.reshape(-1), self.goal, limits])
        X = np.array(E0, dtype=np.float64, ndmin=2) + self.goal
        alive = np.ones(X.shape[0], dtype=bool)
        _run_lqr(self.pv, data, X, int(n_steps), float(dt), alive)
        return X - self.goal, alive


@numba.njit(cache=True)
def _run_lqr(pv: np.ndarray, data: np.ndarray, X: np.ndarray, n_steps: int, dt: float,
             alive: np.ndarray) -> None:
    """RK4 runs under ``lqr_policy`` from every row of ``X`` (n, 4).

    ``X`` is overwritten with the final states (zero where a run diverged, which clears
    ``alive``).
    """
    for i in range(X.shape[0]):
        x = (X[i, 0], X[i, 1], X[i, 2], X[i, 3])
        for _ in range(n_steps):
            x = integrators.rk4(pv, x, lqr_policy(0.0, x, data), dt)
            if not (abs(x[0]) < _DIVERGED and abs(x[1]) < _DIVERGED
                    and abs(x[2]) < _DIVERGED and abs(x[3]) < _DIVERGED):
                alive[i] = False
                break
        for j in range(4):
            X[i, j] = x[j] if alive[i] else 0.0


def stable_step(rate: float, dt: float | None = None) -> float:
    """An RK4 step for a closed loop whose fastest linear mode has ``|lambda| = rate`` (1/s).

    ``dt=None`` picks the largest of :data:`DT_LADDER` with ``rate dt <= 1.5``; an explicit
    ``dt`` beyond RK4's stability limit raises :class:`OptionError`.
    """
    if dt is None:
        for candidate in DT_LADDER:
            if rate * candidate <= _RK4_MARGIN:
                return candidate
        return DT_LADDER[-1]
    if not dt > 0:
        raise OptionError(f"dt must be positive, got {dt}")
    if rate * dt > 2.5:
        raise OptionError(f"dt = {dt:g} s is beyond RK4's stability limit for this closed loop "
                          f"(fastest mode {rate:.4g} 1/s); use dt <= {_RK4_MARGIN / rate:.2g} s")
    return float(dt)


class ClosedLoop:
    """Saturated linear feedback ``u = clip(-K wrap(e), -u_max, u_max)`` on a plant.

    The Lyapunov candidate is ``V(e) = e^T S e``. ``K`` (m, d), ``S`` (d, d) symmetric
    positive definite, ``u_max`` (m,) (``inf``: no saturation).
    """

    def __init__(self, plant: Plant, K: ArrayLike, S: ArrayLike, u_max: ArrayLike = np.inf,
                 name: str = "") -> None:
        self.plant = plant
        self.K = np.asarray(K, dtype=np.float64).reshape(plant.n_inputs, plant.dim)
        self.S = check_lyapunov_matrix(S)
        if self.S.shape[0] != plant.dim:
            raise ShapeError(f"S must be ({plant.dim}, {plant.dim}), got {self.S.shape}")
        self.u_max = np.broadcast_to(np.asarray(u_max, dtype=np.float64),
                                     (plant.n_inputs,)).copy()
        if np.any(~(self.u_max > 0)):
            raise OptionError(f"torque limits of the active inputs must be positive, got "
                              f"{self.u_max}")
        self.name = name or plant.name

    @property
    def dim(self) -> int:
        """State dimension d of the plant."""
        return self.plant.dim

    def wrap(self, E: np.ndarray) -> np.ndarray:
        """Errors with the angle coordinates wrapped into (-pi, pi], (n, d)."""
        return self.plant.wrap(E)

    def control(self, E: np.ndarray) -> np.ndarray:
        """Saturated feedback (n, m) for states (n, d)."""
        return self.plant.feedback(E, self.K, self.u_max)

    def field(self, E: np.ndarray) -> np.ndarray:
        """Closed-loop vector field (n, d)."""
        E = np.asarray(E, dtype=np.float64)
        return self.plant.rhs(E, self.control(E))

    def V(self, E: ArrayLike) -> FloatArray:
        """``e^T S e`` (n,) (no wrapping: the estimates live in ``|angle error| <= pi``)."""
        return quadratic_form(self.S, E)

    def Vdot(self, E: ArrayLike) -> FloatArray:
        """``dV/dt = 2 e^T S f(e)`` along the closed loop, (n,)."""
        E = np.asarray(E, dtype=np.float64)
        return 2.0 * np.einsum("ni,ij,nj->n", E, self.S, self.field(E))

    def linearization(self, h: float = 1e-6) -> np.ndarray:
        """Jacobian of the closed-loop field at ``e = 0`` (central differences), (d, d)."""
        d = self.dim
        P = np.vstack([h * np.eye(d), -h * np.eye(d)])
        F = self.field(P)
        return ((F[:d] - F[d:]) / (2.0 * h)).T

    def fastest_rate(self) -> float:
        """Largest ``|eigenvalue|`` of the linearised closed loop (1/s)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.linearization()))))

    def saturation_level(self) -> float:
        """Largest rho whose ellipsoid needs no saturation: ``min_j u_max_j^2 / K_j S^-1 K_j^T``."""
        Sinv = np.linalg.inv(self.S)
        gains = np.einsum("ji,ik,jk->j", self.K, Sinv, self.K)
        with np.errstate(divide="ignore"):
            return float(np.min(self.u_max ** 2 / gains))

    def simulate(self, E0: ArrayLike, t_final: float, dt: float
                 ) -> tuple[FloatArray, np.ndarray]:
        """Runs of ``ceil(t_final / dt)`` RK4 steps from every row of ``E0`` (n, d).

        Returns the final states (n, d) and the mask (n,) of bounded runs, see
        :meth:`Plant.run_feedback`.
        """
        n_steps = int(np.ceil(t_final / dt - 1e-9))
        return self.plant.run_feedback(E0, self.K, self.u_max, n_steps, dt)

    def converges(self, E0: ArrayLike, t_final: float, dt: float, atol: ArrayLike = 0.01
                  ) -> np.ndarray:
        """Boolean (n,): the run from each state ends within ``atol`` of the goal (wrapped)."""
        E, alive = self.simulate(E0, t_final, dt)
        return alive & np.all(np.abs(self.wrap(E)) <= atol, axis=1)


def lqr_closed_loop(params: ModelParams, Q: ArrayLike = (1.0, 1.0, 1.0, 1.0),
                    R: ArrayLike = 1.0, S: ArrayLike | None = None, goal: ArrayLike = UPRIGHT,
                    design: ModelParams | None = None) -> ClosedLoop:
    """The pendulum ``params`` at ``goal`` under the saturated LQR of :class:`LQRController`.

    The LQR is designed on ``design`` (default: the plant itself) with ``Q`` (4,) or (4, 4)
    and ``R`` for the active input(s); the torque limits are the design model's. ``S``
    (4, 4) overrides the Lyapunov matrix (default: the LQR cost-to-go).
    """
    design = params if design is None else design
    if design.actuation is not params.actuation:
        raise OptionError(f"the design model is a {design.robot}, the plant a {params.robot}")
    ctrl = LQRController(design, Q=Q, R=R, goal=goal)
    active = list(params.active_joints)
    return ClosedLoop(PendulumPlant(params, goal), ctrl.K[active],
                      ctrl.S if S is None else S, ctrl.torque_limit[active],
                      name=f"{params.name or 'pendulum'} [{params.robot}]")
