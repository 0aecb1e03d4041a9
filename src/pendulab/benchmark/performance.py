"""Performance protocols of the leaderboards (SPEC.md 9): the runs that produce the scores.

v1/v2: a 10 s swing-up from the hanging rest at dt = 2 ms (RK4), 6 N m on the active joint
and 0.5 N m on the passive joint (for friction compensation). v3: 60 s with 15 random
resets of 0.2 s in which a PD controller drives both joints towards a random state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import params as P
from ..contracts import Controller
from ..control.registry import controller_record
from ..dynamics.angles import wrap_to_pi
from ..errors import OptionError
from ..sim import SimResult, simulate
from .scores import performance_criteria, score_v1, score_v2, score_v3

__all__ = ["PerformanceTask", "leaderboard_plant", "design_model", "task_controller",
           "run_performance", "run_v3", "RESET_PD_GAINS"]

#: PD gains (kp, kd) of the v3 reset controller, per joint.
RESET_PD_GAINS = (40.0, 4.0)


@dataclass(frozen=True)
class PerformanceTask:
    """Settings of the leaderboard swing-up task."""

    model: str = "design_C.1/model_1.0"
    variant: int = 1
    t_final: float = 10.0
    dt: float = 0.002
    torque_limit: float = 6.0
    passive_limit: float = 0.5
    integrator: str = "rk4"


def leaderboard_plant(robot: str, task: PerformanceTask = PerformanceTask()) -> P.ModelParams:
    """The simulated rig: both motors present, the passive one limited to ``passive_limit``."""
    nominal = P.load(task.model, robot=robot, variant=task.variant,
                     torque_limit=task.torque_limit)
    limits = [task.passive_limit if nominal.selection[j] == 0 else task.torque_limit
              for j in range(2)]
    return nominal.replace(actuation="full", tl1=limits[0], tl2=limits[1])


def design_model(robot: str, task: PerformanceTask = PerformanceTask()) -> P.ModelParams:
    """The model the entries are designed for: the task's model and variant, its limit."""
    return P.load(task.model, robot=robot, variant=task.variant, torque_limit=task.torque_limit)


def task_controller(name: str, robot: str, options: dict | None = None,
                    task: PerformanceTask = PerformanceTask()):
    """The controller ``name`` (a registered name, preset or plug-in spec) built with
    ``options`` for :func:`design_model`."""
    return controller_record(name).build(design_model(robot, task), **(options or {}))


def run_performance(controller, robot: str, task: PerformanceTask = PerformanceTask(),
                    normalisers: str = "simulation", seed=None) -> dict:
    """The 10 s swing-up: criteria and v1/v2 scores."""
    plant = leaderboard_plant(robot, task)
    res = simulate(plant, controller, np.zeros(4), task.t_final, task.dt,
                   integrator=task.integrator, seed=seed)
    crit = performance_criteria(res.t, res.x, res.u, plant.l1, plant.l2, task.t_final)
    return {"criteria": crit.to_dict(), "score_v1": score_v1(crit),
            "score_v2": score_v2(crit, normalisers), "result": res}


class _ResetPD(Controller):
    """PD on both joints towards a target (wrapped position errors), the v3 reset phase."""

    def __init__(self, target, kp: float, kd: float, limit: float) -> None:
        self.target, self.kp, self.kd, self.limit = np.asarray(target), kp, kd, limit

    def __call__(self, t, x):
        e = wrap_to_pi(x[:2] - self.target)
        return np.clip(-self.kp * e - self.kd * x[2:], -self.limit, self.limit)


def _reset_times(rng: np.random.Generator, t_final: float, n: int, length: float) -> np.ndarray:
    """``n`` reset start times (s) on a grid of ``length``, none in the first slot, each
    followed by at least one slot of the controller (no two resets back to back)."""
    slots = int(np.floor(t_final / length + 1e-9))  # whole slots in the run
    spare = slots - 1 - 2 * n  # slots left after the first and a reset plus a gap each
    if spare < 0:
        raise OptionError(f"{n} resets of {length} s with a gap each do not fit in {t_final} s")
    picks = np.sort(rng.choice(spare + n, size=n, replace=False))
    return (picks + np.arange(n) + 1) * length


def run_v3(controller, robot: str, seed: int = 0, t_final: float = 60.0, n_resets: int = 15,
           reset_length: float = 0.2, task: PerformanceTask = PerformanceTask()) -> dict:
    """The v3 run: segments of the controller and of the reset PD; uptime score."""
    rng = np.random.default_rng(seed)
    plant = leaderboard_plant(robot, task)
    reset_plant = plant.replace(tl1=task.torque_limit, tl2=task.torque_limit)
    starts = _reset_times(rng, t_final, n_resets, reset_length)
    bounds = [0.0]
    for s in starts:
        bounds += [s, s + reset_length]
    bounds.append(t_final)
    x, pieces, t0 = np.zeros(4), [], 0.0
    if hasattr(controller, "reset"):
        controller.reset()
    for i in range(len(bounds) - 1):
        length = round((bounds[i + 1] - bounds[i]) / task.dt) * task.dt
        if length <= 0:
            continue
        resetting = i % 2 == 1
        if resetting:
            target = rng.uniform(-np.pi, np.pi, 2)
            ctrl, p = _ResetPD(target, *RESET_PD_GAINS, task.torque_limit), reset_plant
        else:
            ctrl, p = controller, plant
        seg = simulate(p, ctrl, x, length, task.dt, integrator=task.integrator, t0=t0,
                       reset_controller=False, seed=rng)
        pieces.append(seg if i == len(bounds) - 2 else _drop_last(seg))
        x, t0 = seg.x[-1], seg.t[-1]
    run = SimResult(*(np.concatenate([getattr(s, k) for s in pieces]) for k in
                      ("t", "x", "u", "u_con", "u_pert", "x_meas", "x_est")),
                    meta={"resets": starts.tolist(), "seed": seed})
    crit = performance_criteria(run.t, run.x, run.u, plant.l1, plant.l2, t_final)
    return {"criteria": crit.to_dict(), "score_v3": score_v3(crit.uptime, t_final),
            "reset_times": starts, "result": run}


def _drop_last(seg: SimResult) -> SimResult:
    return SimResult(seg.t[:-1], seg.x[:-1], seg.u[:-1], seg.u_con[:-1], seg.u_pert[:-1],
                     seg.x_meas[:-1], seg.x_est[:-1], seg.meta)
