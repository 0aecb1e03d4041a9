"""Performance protocols of the leaderboards (SPEC.md 9): the runs that produce the scores.

A :class:`PerformanceProtocol` is versioned data, like the robustness protocols: the plant,
the run, the torque limits, the success rule, which signals the criteria read and, for v3,
the resets. Shipped (:data:`PERFORMANCE_PROTOCOLS`):

- ``v1``, ``v2``, ``v3``: what the community's leaderboard code computes from the same run
  (``docs/benchmark.md``): the plant's actuation matrix B inferred from the zero torque
  limit of the passive joint; success when the run ends "up", whatever its length; the
  measured state and the commanded torque; v3 resets by a PID (10, 0.1, 1) with gravity
  compensation on a plant limited to 6 N m on both joints, the tested controller keeping its
  own limits.
- ``v1-strict``, ``v2-strict``, ``v3-pd``: pendulab's own task of SPEC.md 9 (0.5 N m allowed
  on the passive joint, the true state and the applied torque; success also needs the
  planned length; v3 resets by a PD (40, 4) without gravity compensation).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import params as P
from ..contracts import Controller
from ..control.registry import controller_record
from ..control.reset import ResetPID
from ..dynamics.angles import wrap_to_pi
from ..errors import OptionError
from ..sim import INTEGRATORS, SimResult, SimulationError, simulate
from .judge import community_swingup
from .scores import (
    V2_NORMALISERS,
    Criteria,
    is_up,
    performance_criteria,
    score_v1,
    score_v2,
    score_v3,
)
from .spec import VersionedSpec

if TYPE_CHECKING:
    from .._typing import ArrayLike, ControllerLike, FloatArray, SeedLike

__all__ = ["PerformanceProtocol", "PERFORMANCE_PROTOCOLS", "get_performance_protocol",
           "load_performance_protocol", "leaderboard_plant", "run_performance", "run_v3",
           "judge_performance", "task_controller", "ResetPID", "PERFORMANCE_SUCCESS_RULES",
           "RESET_CONTROLLERS",
           "SIGNALS"]

#: ``community``: the run ends "up" (the final contiguous up segment starts before the last
#: sample, their scan), whatever its length; ``strict``: up at the end and the run lasted at
#: least 0.99 of its planned length (SPEC.md 9).
PERFORMANCE_SUCCESS_RULES = ("community", "strict")
#: ``pid-gravity``: the community's PID plus gravity compensation (gains kp, ki, kd);
#: ``pd``: pendulab's PD (gains kp, kd), no gravity compensation.
RESET_CONTROLLERS = ("pid-gravity", "pd")
#: What the criteria read: ``measured`` (the measured state and the commanded torque, as the
#: community's scorer reads X_meas and U_con) or ``true`` (the true state, the applied torque).
SIGNALS = ("measured", "true")


@dataclass(frozen=True)
class PerformanceProtocol(VersionedSpec):
    """One leaderboard performance task.

    Parameters
    ----------
    name : str
        Its name (part of the version).
    score : {"v1", "v2", "v3"}
        ``v1``, ``v2`` (10 s swing-up) or ``v3`` (uptime with random resets).
    success_rule : str
        One of :data:`PERFORMANCE_SUCCESS_RULES`.
    model : str
        The plant's model (``design_C.1/model_1.0``).
    variant : int
        Its variant (1: ``model_1.1``).
    t_final, dt : float
        Run length and step (s).
    integrator : str
        As :func:`~pendulab.sim.simulate`.
    torque_limit : float
        The active joint's limit (N m).
    passive_limit : float
        The plant's limit on the passive joint (N m) while the tested controller runs; 0
        makes the passive joint unactuated (the community's B).
    signals : str
        One of :data:`SIGNALS`.
    normalisers : str
        The v2 normalisers (``simulation`` or ``real``).
    resets : int
        v3: the number of resets.
    reset_length : float
        v3: the length of a reset (s).
    reset_controller : str
        One of :data:`RESET_CONTROLLERS`.
    reset_gains : tuple of float
        Its gains: ``(kp, ki, kd)`` or ``(kp, kd)``.
    reset_limit : float
        The plant's limit on both joints during a reset (N m).

    Raises
    ------
    OptionError
        For an unknown name of an option or a value out of range.
    """

    name: str
    score: str
    success_rule: str
    model: str = "design_C.1/model_1.0"
    variant: int = 1
    t_final: float = 10.0
    dt: float = 0.002
    integrator: str = "rk4"
    torque_limit: float = 6.0
    passive_limit: float = 0.0
    signals: str = "measured"
    normalisers: str = "simulation"
    resets: int = 0
    reset_length: float = 0.2
    reset_controller: str = "pid-gravity"
    reset_gains: tuple[float, ...] = (10.0, 0.1, 1.0)
    reset_limit: float = 6.0

    def __post_init__(self) -> None:
        for key, allowed in (("score", ("v1", "v2", "v3")),
                             ("success_rule", PERFORMANCE_SUCCESS_RULES),
                             ("integrator", INTEGRATORS), ("signals", SIGNALS),
                             ("normalisers", tuple(V2_NORMALISERS)),
                             ("reset_controller", RESET_CONTROLLERS)):
            if getattr(self, key) not in allowed:
                raise OptionError(f"performance protocol {self.name}: unknown {key} "
                                  f"{getattr(self, key)!r}; known: {', '.join(allowed)}")
        for key in ("t_final", "dt", "torque_limit", "reset_length", "reset_limit"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise OptionError(f"performance protocol {self.name}: {key} must be positive, "
                                  f"got {value}")
        if not (np.isfinite(self.passive_limit) and self.passive_limit >= 0):
            raise OptionError(f"performance protocol {self.name}: passive_limit must be >= 0, "
                              f"got {self.passive_limit}")
        if self.resets < 0 or (self.score == "v3") != (self.resets > 0):
            raise OptionError(f"performance protocol {self.name}: resets (> 0) belong to the "
                              f"v3 score only, got {self.resets} for {self.score}")
        n_gains = 3 if self.reset_controller == "pid-gravity" else 2
        if len(self.reset_gains) != n_gains or not np.all(np.isfinite(self.reset_gains)):
            raise OptionError(f"performance protocol {self.name}: {self.reset_controller} "
                              f"takes {n_gains} finite gains, got {list(self.reset_gains)}")


def _parity(score: str) -> PerformanceProtocol:
    if score == "v3":
        return PerformanceProtocol("v3", "v3", "community", t_final=60.0, resets=15)
    return PerformanceProtocol(score, score, "community")


def _strict(score: str) -> PerformanceProtocol:
    common: dict[str, Any] = {"passive_limit": 0.5, "signals": "true", "success_rule": "strict"}
    if score == "v3":
        return PerformanceProtocol("v3-pd", "v3", t_final=60.0, resets=15, reset_controller="pd",
                                   reset_gains=(40.0, 4.0), **common)
    return PerformanceProtocol(f"{score}-strict", score, **common)


PERFORMANCE_PROTOCOLS = {p.name: p for p in (_parity("v1"), _parity("v2"), _parity("v3"),
                                             _strict("v1"), _strict("v2"), _strict("v3"))}


def get_performance_protocol(name: str) -> PerformanceProtocol:
    """A shipped performance protocol by name (:data:`PERFORMANCE_PROTOCOLS`)."""
    if name not in PERFORMANCE_PROTOCOLS:
        raise OptionError(f"unknown performance protocol {name!r}; available: "
                          f"{', '.join(PERFORMANCE_PROTOCOLS)}")
    return PERFORMANCE_PROTOCOLS[name]


def load_performance_protocol(name_or_path: str | os.PathLike[str] | PerformanceProtocol
                              ) -> PerformanceProtocol:
    """A shipped performance protocol by name, or the one of a YAML file (or ``protocol``)."""
    if isinstance(name_or_path, PerformanceProtocol):
        return name_or_path
    text = os.fspath(name_or_path)
    if text in PERFORMANCE_PROTOCOLS:
        return PERFORMANCE_PROTOCOLS[text]
    if text.endswith((".yml", ".yaml")) or Path(text).is_file():
        return PerformanceProtocol.from_yaml(text)
    raise OptionError(f"unknown performance protocol {text!r}; available: "
                      f"{', '.join(PERFORMANCE_PROTOCOLS)}, or a YAML file")


def design_model(robot: str, protocol: PerformanceProtocol) -> P.ModelParams:
    """The model the tested controller is designed on: the plant with its robot's actuation."""
    return P.load(protocol.model, robot=robot, variant=protocol.variant,
                  torque_limit=protocol.torque_limit)


def task_controller(name: str, robot: str, options: dict[str, Any] | None = None,
                    protocol: PerformanceProtocol | str = "v2") -> ControllerLike:
    """The controller ``name`` built for the :func:`design_model` of ``protocol``.

    ``name`` is a registered name, preset or plug-in spec, built with ``options``.
    """
    design = design_model(robot, load_performance_protocol(protocol))
    return controller_record(name).build(design, **(options or {}))


def leaderboard_plant(robot: str, protocol: PerformanceProtocol) -> P.ModelParams:
    """The simulated plant while the tested controller runs.

    The robot itself when ``passive_limit`` is 0 (B inferred from the zero limit), else both
    motors present with the passive one limited to ``passive_limit``.
    """
    nominal = design_model(robot, protocol)
    if protocol.passive_limit == 0:
        return nominal
    limits = [protocol.passive_limit if nominal.selection[j] == 0 else protocol.torque_limit
              for j in range(2)]
    return nominal.replace(actuation="full", tl1=limits[0], tl2=limits[1])


def judge_performance(t: ArrayLike, x: ArrayLike, u: ArrayLike, l1: float, l2: float,
                      protocol: PerformanceProtocol, t_planned: float | None = None
                      ) -> Criteria:
    """The criteria of a run under ``protocol.success_rule``.

    The run is ``t`` (n,) (s), ``x`` (n, 4) (rad, rad/s) and ``u`` (n, 2) (N m), on links of
    lengths ``l1``, ``l2`` (m). The community's rule: the run ends up, any length, and their
    uptime, each up sample counting for the step before it; strict: SPEC.md 9, with the
    planned length ``t_planned`` (s) run.
    """
    crit = performance_criteria(t, x, u, l1, l2, t_planned)
    if protocol.success_rule == "strict":
        return crit
    t = np.asarray(t, dtype=np.float64)
    up = is_up(x, l1, l2)
    swingup, success = community_swingup(t, up)
    # their uptime: each up sample counts for the step that led to it (from time 0)
    uptime = float(np.sum(np.diff(t, prepend=0.0)[up]))
    return replace(crit, success=success, swingup_time=swingup if success else None,
                   uptime=uptime)


def _signals(res: SimResult, protocol: PerformanceProtocol) -> tuple[FloatArray, FloatArray]:
    return (res.x_meas, res.u_con) if protocol.signals == "measured" else (res.x, res.u)


def _simulate_or_partial(*args: Any, **kwargs: Any) -> tuple[SimResult, str | None]:
    """The run, or its part up to a failure (divergence, a raising controller) and why."""
    try:
        return simulate(*args, **kwargs), None
    except SimulationError as exc:
        if exc.partial is None or exc.partial.t.size < 2:
            raise
        return exc.partial, str(exc)


def run_performance(controller: ControllerLike, robot: str,
                    protocol: PerformanceProtocol | str = "v2",
                    seed: SeedLike | np.random.Generator = None) -> dict[str, Any]:
    """The swing-up from the hanging rest under a v1/v2 performance protocol.

    Returns
    -------
    dict
        ``criteria`` (a dict), ``score_v1``, ``score_v2``, ``score`` (the protocol's),
        ``protocol`` (its version), ``failed`` (why the run ended early, or None) and the
        run ``result`` (:class:`~pendulab.sim.SimResult`).
    """
    protocol = load_performance_protocol(protocol)
    if protocol.score == "v3":
        raise OptionError(f"protocol {protocol.name} is a v3 task: use run_v3")
    plant = leaderboard_plant(robot, protocol)
    res, failed = _simulate_or_partial(plant, controller, np.zeros(4), protocol.t_final,
                                       protocol.dt, integrator=protocol.integrator, seed=seed)
    x, u = _signals(res, protocol)
    crit = judge_performance(res.t, x, u, plant.l1, plant.l2, protocol, protocol.t_final)
    scores = {"score_v1": score_v1(crit), "score_v2": score_v2(crit, protocol.normalisers)}
    return {"criteria": crit.to_dict(), **scores, "score": scores[f"score_{protocol.score}"],
            "protocol": protocol.version, "failed": failed, "result": res}


class _ResetPD(Controller):
    """PD on both joints towards a target (wrapped position errors), pendulab's v3 reset."""

    def __init__(self, target: ArrayLike, kp: float, kd: float, limit: float) -> None:
        self.target, self.kp, self.kd, self.limit = np.asarray(target), kp, kd, limit

    def __call__(self, t: float, x: FloatArray) -> FloatArray:
        e = wrap_to_pi(x[:2] - self.target)
        return np.clip(-self.kp * e - self.kd * x[2:], -self.limit, self.limit)


def _reset_controller(protocol: PerformanceProtocol, target: ArrayLike, plant: P.ModelParams
                      ) -> Controller:
    if protocol.reset_controller == "pd":
        kp, kd = protocol.reset_gains  # two gains (checked by the protocol)
        return _ResetPD(target, kp, kd, protocol.reset_limit)
    return ResetPID(target, protocol.reset_gains, plant, protocol.dt, protocol.reset_limit)


def _reset_times(rng: np.random.Generator, t_final: float, n: int, length: float) -> FloatArray:
    """``n`` reset start times (s) on a grid of ``length`` (s).

    None is in the first slot, and each is followed by at least one slot of the controller
    (no two resets back to back).
    """
    slots = int(np.floor(t_final / length + 1e-9))  # whole slots in the run
    spare = slots - 1 - 2 * n  # slots left after the first and a reset plus a gap each
    if spare < 0:
        raise OptionError(f"{n} resets of {length} s with a gap each do not fit in {t_final} s")
    picks = np.sort(rng.choice(spare + n, size=n, replace=False))
    return (picks + np.arange(n) + 1) * length


def run_v3(controller: ControllerLike, robot: str, seed: int = 0,
           protocol: PerformanceProtocol | str = "v3", t_final: float | None = None,
           n_resets: int | None = None) -> dict[str, Any]:
    """The v3 run: segments of the controller and of the reset controller; uptime score.

    The resets go to random targets (angles in [-pi, pi), zero velocity, seeded by
    ``seed``). ``t_final`` (s) and ``n_resets`` override the protocol's (for short tests).

    Returns
    -------
    dict
        ``criteria`` (a dict), ``score_v3``, ``score`` (the same), ``protocol`` (its
        version), ``reset_times`` (s) and the run ``result`` (:class:`~pendulab.sim.SimResult`).
    """
    protocol = load_performance_protocol(protocol)
    if protocol.score != "v3":
        raise OptionError(f"protocol {protocol.name} is not a v3 task")
    t_final = protocol.t_final if t_final is None else t_final
    n_resets = protocol.resets if n_resets is None else n_resets
    rng = np.random.default_rng(seed)
    plant = leaderboard_plant(robot, protocol)
    reset_plant = plant.replace(actuation="full", tl1=protocol.reset_limit,
                                tl2=protocol.reset_limit)
    starts = _reset_times(rng, t_final, n_resets, protocol.reset_length)
    bounds = [0.0]
    for s in starts:
        bounds += [s, s + protocol.reset_length]
    bounds.append(t_final)
    x, t0 = np.zeros(4), 0.0
    pieces: list[SimResult] = []
    if hasattr(controller, "reset"):
        controller.reset()
    dt = protocol.dt
    for i in range(len(bounds) - 1):
        length = round((bounds[i + 1] - bounds[i]) / dt) * dt
        if length <= 0:
            continue
        if i % 2 == 1:  # a reset
            target = rng.uniform(-np.pi, np.pi, 2)
            ctrl: ControllerLike = _reset_controller(protocol, target, reset_plant)
            p = reset_plant
        else:
            ctrl, p = controller, plant
        seg = simulate(p, ctrl, x, length, dt, integrator=protocol.integrator, t0=t0,
                       reset_controller=False, seed=rng)
        pieces.append(seg if i == len(bounds) - 2 else _drop_last(seg))
        x, t0 = seg.x[-1], seg.t[-1]
    t_all, x_all, u_all, u_con, u_pert, x_meas, x_est = (
        np.concatenate([getattr(s, k) for s in pieces])
        for k in ("t", "x", "u", "u_con", "u_pert", "x_meas", "x_est"))
    run = SimResult(t_all, x_all, u_all, u_con, u_pert, x_meas, x_est,
                    meta={"resets": starts.tolist(), "seed": seed})
    xs, us = _signals(run, protocol)
    crit = judge_performance(run.t, xs, us, plant.l1, plant.l2, protocol, t_final)
    score = score_v3(crit.uptime, t_final)
    return {"criteria": crit.to_dict(), "score_v3": score, "score": score,
            "protocol": protocol.version, "reset_times": starts, "result": run}


def _drop_last(seg: SimResult) -> SimResult:
    return SimResult(seg.t[:-1], seg.x[:-1], seg.u[:-1], seg.u_con[:-1], seg.u_pert[:-1],
                     seg.x_meas[:-1], seg.x_est[:-1], seg.meta)
