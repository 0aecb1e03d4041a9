"""The swing-up controllers' records, with their nominal trajectories computed and cached.

One :class:`~pendulab.control.registry.ControllerRecord` per controller (registered on
import; build with ``make_controller(name, params)``), for the design model ``params``
(its robot decides the presets): ``tvlqr`` and ``ilqr-riccati`` (each
stabilising the nominal iLQR swing-up, then handing over to LQR at the upright),
``ilqr-mpc`` (stabilising the nominal, then tracking the goal past its end, SPEC.md 4.3),
``ilqr-mpc-free`` and ``pfl`` (energy shaping, then LQR). The nominal trajectory is the
paper's iLQR problem (SPEC.md 4.2) on ``params`` with the trajectory-optimisation torque
limit (5 N m), cached on disk by a hash of the problem (``PENDULAB_CACHE`` or
``~/.cache/pendulab``), so the benchmark and the study compute it once; the ``tvlqr``
record's design along it is cached beside it (:func:`~pendulab.control.tvlqr.tvlqr_design`).
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._typing import ArrayLike, ControllerLike, PathLike
from ..dynamics.angles import state_error
from ..errors import ConvergenceError, DataFormatError, OptionError
from ..io.cache import cached_value
from ..params import ModelParams
from ..trajopt import Trajectory, ilqr, paper_problem
from ..trajopt.packed import read_packed
from .combinators import CostToGoBelow, StateInBox, SwitchingController
from .community import with_velocity_filter
from .ilqr_mpc import MPC_OPTIONS
from .lqr import LQRController
from .pfl import PFL_START, has_rotor_inertia, pfl_preset, pfl_with_lqr
from .registry import ControllerRecord, RigSettings, RunSettings, make_controller, register_record

if TYPE_CHECKING:
    from ..trajopt.ilqr import ILQROptions
    from ..trajopt.problem import TrajOptProblem
    from .ilqr_mpc import ILQRMPCController

__all__ = ["HANDOVER_CUT", "SWINGUP_CONTROLLERS", "TRAJOPT_TORQUE_LIMIT", "nominal_trajectory",
           "make_swingup", "cache_dir", "nominal_path", "model_family", "HANDOVER_LQR",
           "PFL_OPTIONS", "with_balance_filter", "cached_swingup", "END_TOLERANCE",
           "FREE_MPC_HANDOVER", "SHIPPED_NOMINALS", "shipped_nominal", "cached_trajectory",
           "RIG_ESTIMATOR_OPTIONS"]

#: The paper's five controllers (the study's); ``pfl-tuned`` is PFL with CMA-ES-tuned gains.
SWINGUP_CONTROLLERS = ("tvlqr", "ilqr-riccati", "ilqr-mpc", "ilqr-mpc-free", "pfl")
#: LQR used after the nominal trajectory ends (weights of SPEC.md 4.4, the paper's LQR).
HANDOVER_LQR: dict[str, dict[str, ArrayLike]] = {
    "acrobot": {"Q": (0.97, 0.93, 0.39, 0.26), "R": 0.11},
    "pendubot": {"Q": (0.00125, 0.65, 0.000688, 0.000936), "R": 25.0}}
#: The paper's torque limit of trajectory optimisation and PFL (N m, SPEC.md 2.3).
TRAJOPT_TORQUE_LIMIT = 5.0
#: Handover to the LQR when its cost-to-go drops below this (the trajectory-stabilising
#: controllers keep tracking the nominal's last state until then).
HANDOVER_CUT = 1.0


#: Folder of the shipped solutions (packed, :mod:`pendulab.trajopt.packed`) of the main
#: job's default nominal (``pendulab swingup``: the acrobot on M2.1), written by
#: ``python tools/ship_nominal.py``.
SHIPPED_NOMINALS = Path(__file__).resolve().parent / "nominals"


def cache_dir(kind: str = "trajectories") -> Path:
    """Folder of cached nominal trajectories (or of another ``kind``: ``tvlqr`` designs)."""
    root = Path(os.environ.get("PENDULAB_CACHE", Path.home() / ".cache" / "pendulab"))
    path = root / kind
    path.mkdir(parents=True, exist_ok=True)
    return path


def model_family(params: ModelParams) -> str:
    """``M1`` or ``M2`` for presets that depend on the paper's model (from the name)."""
    name = params.name or ""
    for family, full in (("M1", "design_A.0/model_2"), ("M2", "design_C.0/model_3")):
        if name.startswith(family) or name.startswith(full):
            return family
    return "M1" if params.l1 > params.l2 else "M2"


def _problem(params: ModelParams) -> TrajOptProblem:
    design = params.with_robot(params.robot, torque_limit=TRAJOPT_TORQUE_LIMIT)
    return paper_problem(params.robot, "M1", params=design)


def _problem_key(problem: TrajOptProblem) -> str:
    data = {"params": problem.params.to_dict(), "robot": problem.params.robot,
            "cost": problem.cost.to_dict(), "N": problem.N, "dt": problem.dt,
            "x0": problem.x0.tolist(), "goal": problem.goal.tolist()}
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]


def nominal_path(params: ModelParams) -> Path:
    """The cache file of :func:`nominal_trajectory` for ``params`` (it may not exist yet)."""
    return cache_dir() / f"{params.robot}-{_problem_key(_problem(params))}.csv"


def shipped_nominal(path: Path) -> Path | None:
    """The package's packed copy of the cache file ``path`` (:data:`SHIPPED_NOMINALS`), if any.

    A cache file's name is the hash of its problem (:func:`nominal_path`), so a shipped copy
    is found only for the very problem it solves; ``tests/control/test_shipped_nominal.py``
    solves it again and checks the copy bit for bit.
    """
    seed = SHIPPED_NOMINALS / f"{path.stem}.npz"
    return seed if seed.is_file() else None


def nominal_trajectory(params: ModelParams, cache: bool = True) -> Trajectory:
    """The paper's iLQR swing-up for ``params`` (computed once, then read from the cache)."""
    return cached_swingup(_problem(params), nominal_path(params) if cache else None,
                          what="iLQR")


#: Miss of a swing-up nominal's end beyond which it is refused (rad, rad, rad/s, rad/s).
END_TOLERANCE = (0.2, 0.2, 1.0, 1.0)


def cached_swingup(problem: TrajOptProblem, path: Path | None, *, what: str,
                   options: ILQROptions | None = None) -> Trajectory:
    """The iLQR solution of ``problem``: read from ``path`` if it is there, else solved.

    A new solution must end within :data:`END_TOLERANCE` of the goal (else
    :class:`~pendulab.errors.ConvergenceError`, naming ``what`` solved it) and is then written
    to ``path`` (atomically; ``None``: no cache). The package ships the solutions of the
    main job's default problems (:func:`shipped_nominal`, by the same file name): one of
    those seeds the cache instead of a solve.
    """
    def solve() -> Trajectory:
        seed = None if path is None else shipped_nominal(path)
        if seed is not None:  # the package's copy of this very solution: no iLQR, no compile
            return read_packed(seed)
        traj = ilqr(problem) if options is None else ilqr(problem, options=options)
        if np.any(np.abs(state_error(traj.X[-1], problem.goal)) > END_TOLERANCE):
            raise ConvergenceError(f"{what} did not reach the upright for "
                                   f"{problem.params.name} ({problem.params.robot}): final "
                                   f"state {np.round(traj.X[-1], 3)}")
        return traj

    return cached_trajectory(path, solve)


def cached_trajectory(path: os.PathLike | None, solve: Callable[[], Trajectory]) -> Trajectory:
    """The trajectory cached at ``path`` if it is there, else ``solve()``, then written.

    :func:`~pendulab.io.cache.cached_value`: the write is atomic (a temporary file of this
    process, then a rename), so parallel workers never read a half-written file; the cache
    folder is bounded (least recently used files evicted; a file evicted before its read
    is solved again); ``path`` ``None``: no cache.
    """
    return cached_value(path, solve, Trajectory.from_csv, Trajectory.to_csv,
                        unreadable=(DataFormatError,))


def _handover_lqr(params: ModelParams, torque_limit: ArrayLike | None = None,
                  Q: ArrayLike | None = None, R: ArrayLike | None = None) -> LQRController:
    """The balancing LQR: the paper's weights (:data:`HANDOVER_LQR`) unless ``Q``, ``R``."""
    w = HANDOVER_LQR[params.robot]
    return LQRController(params, Q=w["Q"] if Q is None else Q, R=w["R"] if R is None else R,
                         torque_limit=torque_limit)


def _trajectory(params: ModelParams, trajectory: Trajectory | PathLike | None) -> Trajectory:
    if trajectory is None:
        return nominal_trajectory(params)
    if isinstance(trajectory, (str, os.PathLike)):
        return Trajectory.from_csv(trajectory)
    return trajectory


def _check_robot(params: ModelParams) -> None:
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"swing-up controllers are for the acrobot or the pendubot, "
                          f"not {params.robot!r}")


def with_balance_filter(switch: SwitchingController,
                        balance_filter: float | None) -> SwitchingController:
    """``switch`` whose fallback (the balancing LQR) sees low-passed velocities.

    The low-pass is ``y <- (1 - a) y + a x`` (per control step) of ``balance_filter`` ``a``
    in (0, 1] (positions unfiltered), started at the handover; unchanged for ``None``. The
    swing-up part and the handover condition keep the readings.
    """
    if balance_filter is None:
        return switch
    try:
        a = np.asarray(balance_filter, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.full(2, np.nan)
    if a.shape != () or not 0.0 < float(a) <= 1.0:
        raise OptionError(f"balance_filter must be one number in (0, 1] (the low-pass of the "
                          f"balancing LQR's velocities), got {balance_filter!r}")
    filtered = with_velocity_filter(switch.fallback, (1.0, 1.0, float(a), float(a)))
    return SwitchingController(switch.primary, filtered, switch.condition, switch.latch)


def _tvlqr(params: ModelParams, trajectory: Trajectory | PathLike | None = None, *,
           cut: float = HANDOVER_CUT, Q: ArrayLike | None = None, R: ArrayLike | None = None,
           Qf: ArrayLike | None = None, torque_limit: ArrayLike | None = None,
           balance_filter: float | None = None, lqr_Q: ArrayLike | None = None,
           lqr_R: ArrayLike | None = None) -> SwitchingController:
    from .tvlqr import tvlqr_with_lqr

    _check_robot(params)
    traj = _trajectory(params, trajectory)
    weights = {k: v for k, v in (("Q", Q), ("R", R), ("Qf", Qf)) if v is not None}
    lqr = _handover_lqr(params, Q=lqr_Q, R=lqr_R)
    return with_balance_filter(tvlqr_with_lqr(params, traj, lqr=lqr, cut=cut,
                                              torque_limit=torque_limit,
                                              cache=cache_dir("tvlqr"), **weights),
                               balance_filter)


def _riccati(params: ModelParams, trajectory: Trajectory | PathLike | None = None, *,
             cut: float = HANDOVER_CUT, torque_limit: ArrayLike | None = None,
             balance_filter: float | None = None, lqr_Q: ArrayLike | None = None,
             lqr_R: ArrayLike | None = None) -> SwitchingController:
    from .riccati import RiccatiController

    _check_robot(params)
    traj = _trajectory(params, trajectory)
    lqr = _handover_lqr(params, Q=lqr_Q, R=lqr_R)
    ctrl = RiccatiController(params, traj, torque_limit=torque_limit)
    return with_balance_filter(SwitchingController(ctrl, lqr, CostToGoBelow(lqr, cut)),
                               balance_filter)


def _mpc(params: ModelParams, trajectory: Trajectory | PathLike | None = None,
         **overrides: Any) -> ILQRMPCController:
    from .ilqr_mpc import stabilizing_mpc

    _check_robot(params)
    return stabilizing_mpc(params, _trajectory(params, trajectory), **overrides)


def _free_mpc(params: ModelParams, handover: ArrayLike | None = None,
              **overrides: Any) -> ILQRMPCController | SwitchingController:
    """The paper's free iLQR-MPC; with a ``handover`` box, then the balancing LQR.

    ``handover`` (4,) (rad, rad/s): hand over (for good) to :data:`HANDOVER_LQR` once
    ``|wrapped x - x*| < handover`` elementwise; ``None`` (the default, the paper's): the MPC
    alone. ``overrides`` replace the free preset's entries (:func:`~.ilqr_mpc.free_mpc`).
    """
    from .ilqr_mpc import free_mpc

    _check_robot(params)
    mpc = free_mpc(params, **overrides)
    if handover is None:
        return mpc
    lqr = _handover_lqr(params, torque_limit=overrides.get("torque_limit"))
    return SwitchingController(mpc, lqr, StateInBox(mpc.goal, handover))


def _pfl(tuned: bool) -> Callable[..., SwitchingController]:
    def factory(params: ModelParams, model: str | None = None,
                **options: Any) -> SwitchingController:
        _check_robot(params)
        preset = pfl_preset(params.robot, model_family(params) if model is None else model,
                            tuned=tuned, identified=has_rotor_inertia(params))
        preset = {k: v for k, v in preset.items() if k != "source"}
        # PFL saturates at the paper's 5 N m (SPEC.md 2.3), whatever the plant allows
        preset = preset | {"torque_limit": TRAJOPT_TORQUE_LIMIT} | options
        return pfl_with_lqr(params, **preset)

    return factory


#: Options of the PFL records: the preset's ``model`` and :func:`pfl_with_lqr`'s keywords.
PFL_OPTIONS = ("model",) + tuple(inspect.signature(pfl_with_lqr).parameters)[1:]
#: The paper's timing (SPEC.md 8): TVLQR and iLQR-Riccati for the length of the nominal at
#: 1 ms, MPCs 10 s at 5 ms, PFL 20 s at 2 ms.
_NOMINAL_TIMING, _MPC_TIMING, _PFL_TIMING = (RunSettings(6.0, 0.001), RunSettings(10.0, 0.005),
                                             RunSettings(20.0, 0.002))
#: PFL cancels the dynamics of its active joint exactly, so that joint's friction, left to
#: feedback by the paper's pendubot compensation (the passive elbow only), breaks it there
#: (design_C.1/model_1.0: cf1 = 0.16 N m); its motors compensate both joints.
_PFL_COMPENSATION = "both"
#: The free MPC (2 iterations per step over a 1 s horizon) applies the first input of a
#: plan whose warm start is rolled out open loop from the measured state: near the upright a
#: 0.01 N m mismatch between plant and model grows over the horizon into a wild plan. An
#: uncompensated active joint's friction is far more (design_C.1/model_1.0: cf1 = 0.16 N m,
#: the pendubot then never swings up), so its motors compensate both joints, as PFL's.
_FREE_MPC_COMPENSATION = "both"
#: What the compensation leaves (a compensation held over the 5 ms control step against the
#: steep Coulomb term where a velocity changes sign, i.e. whenever the robot balances) is
#: still such a mismatch: on a compensated run the free MPC swings up and hands over to the
#: balancing LQR (:data:`HANDOVER_LQR`) in the paper's success box (rad, rad, rad/s, rad/s).
FREE_MPC_HANDOVER = (0.1, 0.1, 0.5, 0.5)
#: On a rig (``pendulab rig run``; docs/hardware.md, "The balance on the virtual rig"): a
#: Kalman estimate near the upright (the acrobot's trusting the model more: torque std
#: 0.13 N m while balancing instead of 0.33); on the pendubot a balancing LQR stiffer than
#: the paper's and an estimate that trusts the model less (the arm crept 0.1 rad off on the
#: compensated elbow's friction with either alone).
RIG_ESTIMATOR_OPTIONS = {"acrobot": {"Q_proc": (1e-8, 1e-8, 1e-6, 1e-6)},
               "pendubot": {"Q_proc": (1e-8, 1e-8, 1e-4, 1e-4)}}
_RIG_LQR = RigSettings("kalman", {"pendubot": {"lqr_Q": (10.0, 10.0, 1.0, 1.0), "lqr_R": 1.0}},
                       RIG_ESTIMATOR_OPTIONS)
_RIG_ESTIMATE = RigSettings("kalman", estimator_options=RIG_ESTIMATOR_OPTIONS)
#: PFL on a rig: the shipped gains swing the joints through several turns on the identified
#: model (`swingup --params design_C.1/model_1.0`: acrobot |q1| up to 54 rad, pendubot 11
#: and 12.5 rad), beyond the rig's +-2 pi position limit. These swing up within 4.3 and
#: 5.8 rad (the `simulate` search of docs/hardware.md, near the tuned presets: acrobot M1,
#: pendubot M2).
_RIG_PFL = RigSettings("kalman", {
    "acrobot": {"kp": 0.00018, "kd": 13.91624, "ke": 17.00199, "cut": 5.08658},
    "pendubot": {"kp": 104.69067, "kd": 2.30947, "ke": 5.88456, "cut": 70.37925}},
    RIG_ESTIMATOR_OPTIONS)
for _record in (
        ControllerRecord("tvlqr", _tvlqr, "TVLQR along the iLQR swing-up, then LQR",
                         nominal=True, timing=_NOMINAL_TIMING, presets=("tvlqr",), rig=_RIG_LQR),
        ControllerRecord("ilqr-riccati", _riccati,
                         "iLQR swing-up replayed with its Riccati gains, then LQR", nominal=True,
                         timing=_NOMINAL_TIMING, rig=_RIG_LQR),
        ControllerRecord("ilqr-mpc", _mpc, "iLQR-MPC stabilising the iLQR swing-up",
                         nominal=True, timing=_MPC_TIMING, dt=0.005,
                         options=("trajectory",) + MPC_OPTIONS, presets=("ilqr_mpc",),
                         rig=_RIG_ESTIMATE),
        ControllerRecord("ilqr-mpc-free", _free_mpc, "free iLQR-MPC to the upright (no nominal)",
                         timing=_MPC_TIMING, dt=0.005, options=("handover",) + MPC_OPTIONS,
                         presets=("ilqr_mpc_free",), friction_comp=_FREE_MPC_COMPENSATION,
                         compensated={"handover": FREE_MPC_HANDOVER}),
        ControllerRecord("pfl", _pfl(False),
                         "partial feedback linearisation with energy shaping, then LQR",
                         x0=PFL_START, timing=_PFL_TIMING, options=PFL_OPTIONS,
                         presets=("pfl",), friction_comp=_PFL_COMPENSATION, rig=_RIG_PFL),
        ControllerRecord("pfl-tuned", _pfl(True),
                         "PFL with CMA-ES-tuned gains (faster swing-up), then LQR", x0=PFL_START,
                         timing=_PFL_TIMING, options=PFL_OPTIONS, presets=("pfl",),
                         friction_comp=_PFL_COMPENSATION)):
    register_record(_record)


def make_swingup(name: str, params: ModelParams, trajectory: Trajectory | PathLike | None = None,
                 **options: Any) -> ControllerLike:
    """Build the controller ``name`` for the design model ``params`` (for scripts).

    :func:`~pendulab.control.registry.make_controller` with ``trajectory=`` if given.
    """
    if trajectory is not None:
        options["trajectory"] = trajectory
    return make_controller(name, params, **options)
