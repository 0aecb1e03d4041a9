"""``check_controller``: a controller against the contract, as Gymnasium's ``check_env``.

The contract (DESIGN.md principle 4, :mod:`pendulab.contracts`): ``reset()`` and
``__call__(t, x) -> u`` with ``u`` of shape (2,) in N m, finite, zero on a passive joint;
the same inputs after a reset give the same outputs; a compiled form (``compiled()``
returning a :class:`CompiledPolicy`) gives the torques of the Python form.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._typing import ArrayLike
from ..contracts import CompiledPolicy
from ..dynamics.angles import HANGING, UPRIGHT
from ..dynamics.integrators import step
from ..params import ModelParams
from .registry import controller_record

__all__ = ["Check", "ControllerReport", "check_controller"]

#: Start of the closed-loop run of a controller without a record: off the rest, so it moves.
OFF_REST = (0.1, 0.1, 0.0, 0.0)


@dataclass(frozen=True)
class Check:
    """One check: its name, whether it passed, and what was found."""

    name: str
    passed: bool
    message: str


@dataclass
class ControllerReport:
    """The checks of one controller, in order; ``ok`` when all passed."""

    controller: str
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def failures(self) -> list[Check]:
        """The checks that failed, in order."""
        return [c for c in self.checks if not c.passed]

    def add(self, name: str, passed: bool, message: str) -> bool:
        """Record a check; returns whether it passed."""
        self.checks.append(Check(name, bool(passed), message))
        return bool(passed)

    def __str__(self) -> str:
        lines = [f"{'PASS' if c.passed else 'FAIL'}  {c.name}: {c.message}" for c in self.checks]
        n = len(self.failures)
        verdict = ("passes the controller contract" if self.ok else
                   f"fails {n} check{'s' if n > 1 else ''} of the controller contract")
        return "\n".join([*lines, f"{self.controller} {verdict}"])


def _states(rng: np.random.Generator, n_random: int,
            start: ArrayLike) -> list[tuple[str, np.ndarray]]:
    """Named test states: hanging, upright, the start, then seeded random ones."""
    fixed = [("hanging", HANGING), ("upright", UPRIGHT), ("start", np.asarray(start, float))]
    rand = np.column_stack([rng.uniform(-np.pi, np.pi, (n_random, 2)),
                            rng.uniform(-6.0, 6.0, (n_random, 2))])
    return [(n, np.array(x, dtype=float)) for n, x in fixed] + \
        [(f"random {i}", x) for i, x in enumerate(rand)]


def _outputs(controller: Any, states: list[tuple[str, np.ndarray]], dt: float) -> list[Any]:
    """Reset, then the raw outputs at ``states`` (at times 0, dt, 2 dt, ...)."""
    controller.reset()
    return [controller(k * dt, x.copy()) for k, (_, x) in enumerate(states)]


def _closed_loop(params: ModelParams, policy: Callable[[float, np.ndarray], ArrayLike],
                 x0: ArrayLike, steps: int, dt: float) -> np.ndarray:
    """Torques (steps, 2) of ``policy(t, x) -> u`` on the design model (RK4, clipped)."""
    pv, limit, sel = params.plant_array(), params.torque_limit, params.selection
    x, out = np.asarray(x0, dtype=float), np.full((steps, 2), np.nan)
    for k in range(steps):
        u = np.asarray(policy(k * dt, x), dtype=float).reshape(2)
        out[k] = u
        x = step("rk4", pv, x, np.clip(u, -limit, limit) * sel, dt)
        if not np.all(np.isfinite(x)):
            break
    return out


def check_controller(controller: object, params: ModelParams, *,
                     options: dict[str, Any] | None = None,
                     seed: int = 0, n_random: int = 8, steps: int = 100, dt: float = 0.002,
                     atol: float = 1e-9) -> ControllerReport:
    """Check a controller against the contract.

    Parameters
    ----------
    controller : a controller object, or a name / plug-in spec built with ``options`` for
        the design model ``params`` (its record's start state starts the closed-loop run;
        an object's starts at :data:`OFF_REST`).
    params : the design model (its actuation and torque limits are checked).
    seed : seed of the ``n_random`` random states (q in [-pi, pi], dq in [-6, 6] rad/s).
    steps, dt : the closed-loop run comparing the compiled and the Python form (s).
    atol : largest torque difference (N m) between the two forms.

    Returns
    -------
    ControllerReport : the passed and failed checks with their messages.
    """
    start = OFF_REST
    if isinstance(controller, str):
        record = controller_record(controller)
        report, start = ControllerReport(controller), record.x0
        try:
            controller = record.build(params, **(options or {}))
        except Exception as exc:  # noqa: BLE001 - reported, not raised
            report.add("build", False, f"{type(exc).__name__}: {exc}")
            return report
        report.add("build", True, f"built for the {params.robot} on {params.name}")
    else:
        report = ControllerReport(type(controller).__name__)
    robot = getattr(controller, "robot", None)
    report.add("robot", robot in (None, params.robot),
               f"designed for {robot or 'any actuation'}, checked on the {params.robot}")
    has_reset = callable(getattr(controller, "reset", None))
    ok = has_reset and callable(controller)
    if not report.add("reset", ok, "has reset() and __call__(t, x)" if ok else
                      "not callable" if has_reset else "no reset() method (the contract: "
                      "reset() and __call__(t, x) -> u)"):
        return report
    states = _states(np.random.default_rng(seed), n_random, start)
    try:
        first = _outputs(controller, states, dt)
    except Exception as exc:  # noqa: BLE001 - reported, not raised
        report.add("call", False, f"reset() or a call raised {type(exc).__name__}: {exc}")
        return report
    report.add("call", True, f"reset() and {len(states)} calls ran")
    shapes = [(n, np.shape(u)) for (n, _), u in zip(states, first, strict=True)]
    bad = [(n, s) for n, s in shapes if s != (2,)]
    if not report.add("shape", not bad, "every output has shape (2,)" if not bad else
                      f"output of shape {bad[0][1]} at the {bad[0][0]} state, expected (2,)"):
        return report
    try:
        U = np.array(first, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        report.add("finite", False, f"outputs are not numbers: {exc}")
        return report
    finite = np.all(np.isfinite(U), axis=1)
    name_of = [n for n, _ in states]
    report.add("finite", finite.all(), "every output is finite" if finite.all() else
               f"non-finite torque {U[~finite][0]} at the {name_of[int(np.argmin(finite))]} state")
    passive = [j for j in range(2) if params.selection[j] == 0]
    if passive:
        j = passive[0]
        nonzero = np.flatnonzero(U[:, j] != 0.0)
        report.add("passive joint", nonzero.size == 0, f"u{j + 1} = 0 on the passive joint"
                   if nonzero.size == 0 else f"u{j + 1} = {U[nonzero[0], j]:g} N m on the "
                   f"passive joint at the {name_of[nonzero[0]]} state")
    limit = np.asarray(params.torque_limit) * params.selection
    peak = np.nanmax(np.abs(U), axis=0)
    over = peak > limit + 1e-9
    report.add("torque limit", True, f"within the model's limits {limit.tolist()} N m"
               if not over.any() else f"unsaturated: up to {peak[over].max():.4g} N m beyond "
               f"the limits {limit.tolist()} N m (the plant clips it)")
    try:
        second = np.array(_outputs(controller, states, dt), dtype=np.float64)
    except Exception as exc:  # noqa: BLE001 - reported, not raised
        report.add("determinism", False, f"the second run raised {type(exc).__name__}: {exc}")
        return report
    same = np.array_equal(U, second, equal_nan=True)
    diff = np.flatnonzero(~np.all((U == second) | (np.isnan(U) & np.isnan(second)), axis=1))
    report.add("determinism", same, "the same outputs after reset()" if same else
               f"after reset() the output at the {name_of[diff[0]]} state changed from "
               f"{U[diff[0]]} to {second[diff[0]]}")
    _check_compiled(report, controller, params, start, steps, dt, atol)
    return report


def _check_compiled(report: ControllerReport, controller: Any, params: ModelParams,
                    x0: ArrayLike,
                    steps: int, dt: float, atol: float) -> None:
    compiled = getattr(controller, "compiled", None)
    try:
        controller.reset()
        policy = compiled() if callable(compiled) else None
    except Exception as exc:  # noqa: BLE001 - reported, not raised
        report.add("compiled", False, f"compiled() raised {type(exc).__name__}: {exc}")
        return
    if policy is None:
        report.add("compiled", True, "Python only (no compiled form)")
        return
    if not isinstance(policy, CompiledPolicy):
        report.add("compiled", False, f"compiled() returned a {type(policy).__name__}, not a "
                   "CompiledPolicy or None")
        return
    fn, data = policy.fn, policy.data
    try:  # the compiled form first: its data may be the controller's own buffer
        Uc = _closed_loop(params, lambda t, x: fn(float(t), (x[0], x[1], x[2], x[3]), data),
                          x0, steps, dt)
        controller.reset()
        Up = _closed_loop(params, controller, x0, steps, dt)
    except Exception as exc:  # noqa: BLE001 - reported, not raised
        report.add("compiled", False, f"the closed-loop comparison raised "
                   f"{type(exc).__name__}: {exc}")
        return
    both = np.isfinite(Up) & np.isfinite(Uc)
    gap = np.where(both, np.abs(Up - Uc), np.where(np.isnan(Up) == np.isnan(Uc), 0.0, np.inf))
    worst = float(gap.max())
    k = int(np.argmax(gap.max(axis=1)))
    report.add("compiled", worst <= atol,
               f"the compiled form gives the Python torques over {steps} steps of {dt:g} s "
               f"(largest difference {worst:.2g} N m)" if worst <= atol else
               f"the compiled form gives {Uc[k]} where the Python form gives {Up[k]} at "
               f"t = {k * dt:.4g} s of the closed loop (largest difference {worst:.3g} N m)")
