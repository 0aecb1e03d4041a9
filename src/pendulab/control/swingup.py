"""Swing-up controllers by name, with their nominal trajectories computed and cached.

``make_swingup(name, params)`` builds one of the paper's five controllers for the design
model ``params`` (its robot decides the presets): ``tvlqr`` and ``ilqr-riccati`` (each
stabilising the nominal iLQR swing-up, then handing over to LQR at the upright),
``ilqr-mpc`` (stabilising the nominal, then tracking the goal past its end, SPEC.md 4.3),
``ilqr-mpc-free`` and ``pfl`` (energy shaping, then LQR). The nominal trajectory is the
paper's iLQR problem (SPEC.md 4.2) on ``params`` with the trajectory-optimisation torque
limit (5 N m), cached on disk by a hash of the problem (``PENDULAB_CACHE`` or
``~/.cache/pendulab``), so the benchmark and the study compute it once.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..dynamics.angles import state_error
from ..errors import ConvergenceError, OptionError
from ..params import ModelParams
from ..trajopt import Trajectory, ilqr, paper_problem
from .combinators import CostToGoBelow, SwitchingController
from .lqr import LQRController
from .registry import register

__all__ = ["ALL_SWINGUP_CONTROLLERS", "HANDOVER_CUT", "NOMINAL_CONTROLLERS", "SWINGUP_CONTROLLERS",
           "nominal_trajectory", "make_swingup", "cache_dir", "model_family", "HANDOVER_LQR"]

#: The paper's five controllers (the study's); ``pfl-tuned`` is PFL with CMA-ES-tuned gains.
SWINGUP_CONTROLLERS = ("tvlqr", "ilqr-riccati", "ilqr-mpc", "ilqr-mpc-free", "pfl")
ALL_SWINGUP_CONTROLLERS = SWINGUP_CONTROLLERS + ("pfl-tuned",)
#: Those that stabilise the nominal trajectory (by default :func:`nominal_trajectory`).
NOMINAL_CONTROLLERS = ("tvlqr", "ilqr-riccati", "ilqr-mpc")
#: LQR used after the nominal trajectory ends (weights of SPEC.md 4.4, the paper's LQR).
HANDOVER_LQR = {"acrobot": {"Q": (0.97, 0.93, 0.39, 0.26), "R": 0.11},
                "pendubot": {"Q": (0.00125, 0.65, 0.000688, 0.000936), "R": 25.0}}
TRAJOPT_TORQUE_LIMIT = 5.0
#: Handover to the LQR when its cost-to-go drops below this (the trajectory-stabilising
#: controllers keep tracking the nominal's last state until then).
HANDOVER_CUT = 1.0


def cache_dir() -> Path:
    """Folder of cached nominal trajectories."""
    root = Path(os.environ.get("PENDULAB_CACHE", Path.home() / ".cache" / "pendulab"))
    path = root / "trajectories"
    path.mkdir(parents=True, exist_ok=True)
    return path


def model_family(params: ModelParams) -> str:
    """``M1`` or ``M2`` for presets that depend on the paper's model (from the name)."""
    name = params.name or ""
    for family, full in (("M1", "design_A.0/model_2"), ("M2", "design_C.0/model_3")):
        if name.startswith(family) or name.startswith(full):
            return family
    return "M1" if params.l1 > params.l2 else "M2"


def _problem(params: ModelParams):
    design = params.with_robot(params.robot, torque_limit=TRAJOPT_TORQUE_LIMIT)
    return paper_problem(params.robot, "M1", params=design)


def _problem_key(problem) -> str:
    data = {"params": problem.params.to_dict(), "robot": problem.params.robot,
            "cost": problem.cost.to_dict(), "N": problem.N, "dt": problem.dt,
            "x0": problem.x0.tolist(), "goal": problem.goal.tolist()}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def nominal_trajectory(params: ModelParams, cache: bool = True) -> Trajectory:
    """The paper's iLQR swing-up for ``params`` (computed once, then read from the cache)."""
    problem = _problem(params)
    path = cache_dir() / f"{params.robot}-{_problem_key(problem)}.csv"
    if cache and path.is_file():
        return Trajectory.from_csv(path)
    traj = ilqr(problem)
    err = np.abs(state_error(traj.X[-1], problem.goal))
    if np.any(err > [0.2, 0.2, 1.0, 1.0]):
        raise ConvergenceError(f"iLQR did not reach the upright for {params.name} "
                               f"({params.robot}): final state {np.round(traj.X[-1], 3)}")
    if cache:
        tmp = path.with_suffix(".tmp")
        traj.to_csv(tmp)
        tmp.replace(path)
    return traj


def _handover_lqr(params: ModelParams, torque_limit=None) -> LQRController:
    w = HANDOVER_LQR[params.robot]
    return LQRController(params, Q=w["Q"], R=w["R"], torque_limit=torque_limit)


def _trajectory(params: ModelParams, trajectory) -> Trajectory:
    if trajectory is None:
        return nominal_trajectory(params)
    if isinstance(trajectory, (str, os.PathLike)):
        return Trajectory.from_csv(trajectory)
    return trajectory


def make_swingup(name: str, params: ModelParams, trajectory=None, **options):
    """Build the swing-up controller ``name`` for the design model ``params``."""
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"swing-up controllers are for the acrobot or the pendubot, "
                          f"not {params.robot!r}")
    if name in ("pfl", "pfl-tuned"):
        from .pfl import pfl_preset, pfl_with_lqr

        preset = pfl_preset(params.robot, options.pop("model", model_family(params)),
                            tuned=name == "pfl-tuned")
        preset = {k: v for k, v in preset.items() if k != "source"}
        # PFL saturates at the paper's 5 N m (SPEC.md 2.3), whatever the plant allows
        preset = preset | {"torque_limit": TRAJOPT_TORQUE_LIMIT} | options
        return pfl_with_lqr(params, **preset)
    if name == "ilqr-mpc-free":
        from .ilqr_mpc import free_mpc

        if trajectory is not None:
            raise OptionError("ilqr-mpc-free has no nominal trajectory; give none")
        return free_mpc(params, **options)
    if name == "ilqr-mpc" and "cut" in options:
        raise OptionError("ilqr-mpc does not hand over to LQR, so it takes no 'cut'")
    traj = _trajectory(params, trajectory)
    lqr = _handover_lqr(params)
    cut = options.pop("cut", HANDOVER_CUT)
    if name == "tvlqr":
        from .tvlqr import tvlqr_with_lqr

        return tvlqr_with_lqr(params, traj, lqr=lqr, cut=cut, **options)
    if name == "ilqr-riccati":
        from .riccati import RiccatiController

        ctrl = RiccatiController(params, traj, **options)
        return SwitchingController(ctrl, lqr, CostToGoBelow(lqr, cut))
    if name == "ilqr-mpc":
        from .ilqr_mpc import stabilizing_mpc

        return stabilizing_mpc(params, traj, **options)
    raise OptionError(f"unknown swing-up controller {name!r}; expected one of "
                      f"{', '.join(SWINGUP_CONTROLLERS)}")


def _factory(name: str):
    def factory(params, trajectory=None, **options):
        return make_swingup(name, params, trajectory, **options)

    return factory


for _name, _help in (("tvlqr", "TVLQR along the iLQR swing-up, then LQR"),
                     ("ilqr-riccati", "iLQR swing-up replayed with its Riccati gains, then LQR"),
                     ("ilqr-mpc", "iLQR-MPC stabilising the iLQR swing-up"),
                     ("ilqr-mpc-free", "free iLQR-MPC to the upright (no nominal)"),
                     ("pfl", "partial feedback linearisation with energy shaping, then LQR"),
                     ("pfl-tuned", "PFL with CMA-ES-tuned gains (faster swing-up), then LQR")):
    register(_name, _help)(_factory(_name))
