"""The community's leaderboard entries as presets: their trajectory and their weights.

An entry is a preset file ``presets/<name>.yml`` (per robot: the settings of the entry as
``../shared/LEADERBOARDS.md`` lists them) whose ``trajectory`` names a folder of
``control/community/``: the community's files as published (``trajectory.csv.xz``, their
``trajectory.csv`` compressed unchanged; ``model_parameters.yml``, the model it was
optimised on; ``parameters.yml``, the iLQR weights that made it; BSD 3-Clause,
``LICENSE-data.txt``). :func:`community_trajectory` loads a folder, :func:`community_design`
gives the model an entry designs on: the trajectory's own model (friction-free, as the
community designs), with the robot and the torque limits of the model it is given, which
must be the same rig (same masses, lengths and inertias).

Registered here, each handing over once, for good, to LQR inside the entry's box
``handover_eps``: ``tvlqr-community`` (TVLQR along the trajectory; its rig settings are
those of the community's real runs, below),
``ilqr-riccati-community`` (the trajectory replayed with its own feed-forward and gains,
``u = u_d + k + K (x - x_d)``) and ``ilqr-mpc-community`` (iLQR-MPC tracking the trajectory
fitted by piecewise cubics, :func:`piecewise_fit`).

The simulation entries (their ``leaderboard/<robot>/simulation_v2/con_ilqr_tvlqr*.py``) set
no filter: the board ran TVLQR on the true state. Their real-rig scripts
(``experiments/design_C.1/tvlqr_<robot>.py``) differ, and the record's rig settings
(``RigSettings``, read by ``pendulab rig run`` only) carry them from the preset's ``rig``
mapping: the low-pass ``velocity_filter`` behind the dead zone ``velocity_cut``
(:class:`~pendulab.filters.CutLowPass`), the hand-over when the LQR cost-to-go drops below
``handover_rho``, their TVLQR weights, and for the acrobot ``design_limits`` [0.5, 5.0]:
their plant makes every joint with a nonzero limit actuated, so the real acrobot run
designed TVLQR and LQR with both joints driven, the shoulder motor within 0.5 N m (its
recorded balance torques are that LQR's to 1e-15 N m, docs/hardware.md).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np

from .._typing import ArrayLike, ControllerLike, PathLike
from ..dynamics.angles import UPRIGHT
from ..errors import OptionError
from ..filters import CutLowPass, LowPass
from ..params import ModelParams
from ..params.io import from_dict
from ..params.yaml_format import parse_yaml
from ..trajopt import Trajectory
from .combinators import CostToGoBelow, Filtered, StateInBox, SwitchingController, load_preset
from .lqr import LQRController
from .registry import ControllerRecord, RigSettings, RunSettings, register_record

if TYPE_CHECKING:
    from importlib.abc import Traversable  # importlib.resources.abc from Python 3.11

__all__ = ["CommunityTrajectory", "community_trajectory", "community_design",
           "community_entry", "community_qf", "piecewise_fit", "COMMUNITY_MODEL",
           "COMMUNITY_TIMING", "RIG_KEYS", "design_with_limits", "with_velocity_filter",
           "community_rig_settings", "piecewise_values", "community_resample"]

#: The leaderboards' task: 10 s at 2 ms (LEADERBOARDS.md "Common task").
COMMUNITY_TIMING = RunSettings(10.0, 0.002)
#: The model the shipped trajectories were made for (their folders' design and model).
COMMUNITY_MODEL = "design_C.1/model_1.1"
#: Parameters that make a rig: a trajectory is only valid on a model with the same values.
RIG_KEYS = ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "g", "gr")


@dataclass(frozen=True)
class CommunityTrajectory:
    """A community trajectory folder ``name``: its trajectory, model and iLQR weights.

    ``trajectory`` (t (n,), X (n, 4), U (n, 2), their ``K``, ``k``), ``model`` (the model it
    was optimised on) and ``ilqr`` (the iLQR weights).
    """

    name: str
    trajectory: Trajectory
    model: ModelParams
    ilqr: dict


def _folder(name: str) -> Traversable:
    root = resources.files("pendulab.control") / "community"
    folder = root / name
    if not isinstance(name, str) or "/" in name or not folder.is_dir():
        known = sorted(p.name for p in root.iterdir() if p.is_dir())
        raise OptionError(f"no community trajectory {name!r}; shipped: {', '.join(known)}")
    return folder


@lru_cache(maxsize=8)
def community_trajectory(name: str) -> CommunityTrajectory:
    """Load the shipped community trajectory folder ``name`` (cached; do not mutate)."""
    folder = _folder(name)
    with resources.as_file(folder / "trajectory.csv.xz") as path:
        traj = Trajectory.from_csv(path)
    traj.metadata["source"] = f"pendulab/control/community/{name}/trajectory.csv.xz"
    model_file = folder / "model_parameters.yml"
    model = from_dict(parse_yaml(model_file.read_bytes(), str(model_file)), name=name)
    ilqr = parse_yaml((folder / "parameters.yml").read_bytes(), f"{name}/parameters.yml")
    return CommunityTrajectory(name, traj, model, dict(ilqr))


def community_design(params: ModelParams, model: ModelParams, entry: str) -> ModelParams:
    """``model`` (a trajectory's own) with the robot and torque limits of ``params``.

    Raises :class:`OptionError` when ``params`` is another rig (a value of
    :data:`RIG_KEYS` differs by more than 1e-6 relative): the trajectory is not its swing-up.
    """
    off = [k for k in RIG_KEYS if not np.isclose(getattr(params, k), getattr(model, k),
                                                 rtol=1e-6, atol=1e-12)]
    if off:
        detail = ", ".join(f"{k} {getattr(params, k):.6g} (trajectory's {getattr(model, k):.6g})"
                           for k in off)
        raise OptionError(f"{entry} tracks the community's trajectory for {model.name}, which "
                          f"does not fit the model {params.name or '(unnamed)'}: {detail}; use "
                          "the rig's model (design_C.1/model_1.x) or a swing-up controller "
                          "that optimises its own (tvlqr)")
    return model.replace(actuation=params.actuation, tl1=params.tl1, tl2=params.tl2,
                         name=f"{model.name} (community design model)")


def design_with_limits(design: ModelParams, limits: ArrayLike | None) -> ModelParams:
    """``design`` with the torque limits ``limits`` (2,) N m read as the community's code does.

    Their plant makes a joint actuated unless its limit is zero (``B = diag(limit != 0)``),
    so limits such as [0.5, 5.0] design with both joints driven. ``None``: ``design``.
    """
    if limits is None:
        return design
    tl = np.broadcast_to(np.asarray(limits, dtype=np.float64), (2,))
    if not np.all(np.isfinite(tl)) or np.any(tl < 0) or not np.any(tl > 0):
        raise OptionError(f"design_limits must be two limits >= 0 (N m), one positive, got "
                          f"{np.asarray(limits).tolist()}")
    actuation = {(True, True): "full", (False, True): "acrobot", (True, False): "pendubot"}
    return design.replace(actuation=actuation[bool(tl[0] > 0), bool(tl[1] > 0)],
                          tl1=float(tl[0]), tl2=float(tl[1]))


def community_qf(spec: ArrayLike | str | dict[str, float], Q: np.ndarray, lqr: LQRController,
                 dt: float) -> np.ndarray:
    """Pendulab's Qf (4, 4) for the community's per-step ``spec``, times ``dt``.

    ``spec`` is a diagonal (4,), ``{"times_Q": c}`` (``Q`` (4, 4) times c) or
    ``"lqr_cost_to_go"`` (the ``S`` of ``lqr``). Their recursion does not scale the stage by
    ``dt`` (s), pendulab's does: the same gains need ``Qf dt``.
    """
    if isinstance(spec, str):
        if spec != "lqr_cost_to_go":
            raise OptionError(f"Qf {spec!r}: expected a diagonal, {{times_Q: c}} or "
                              "'lqr_cost_to_go'")
        qf = lqr.S
    elif isinstance(spec, dict):
        if set(spec) != {"times_Q"}:
            raise OptionError(f"Qf {spec!r}: a mapping must be {{times_Q: c}}")
        qf = float(spec["times_Q"]) * Q
    else:
        arr = np.asarray(spec, dtype=np.float64)
        qf = np.diag(arr) if arr.ndim == 1 else arr
    return np.asarray(qf, dtype=np.float64) * dt


def community_entry(file: str, robot: str) -> tuple[dict[str, Any], CommunityTrajectory]:
    """The preset ``presets/<file>.yml`` for ``robot`` and its trajectory folder."""
    preset = load_preset(file, robot)
    if "trajectory" not in preset:
        raise OptionError(f"preset {file}.yml for the {robot} names no trajectory folder")
    return preset, community_trajectory(str(preset["trajectory"]))


def piecewise_fit(trajectory: Trajectory, pieces: int = 40, degree: int = 3) -> Trajectory:
    """``X`` and ``U`` fitted per column by least-squares polynomials, gains dropped.

    Polynomials of ``degree`` on ``pieces`` equal pieces of the time span (a sample on a
    boundary belongs to the later piece; the last one to the last piece), at the
    trajectory's own times. The community's iLQR-MPC entry starts from (and tracks) this
    fit of its trajectory.
    """
    t = trajectory.t
    fit = piecewise_values(t, np.hstack([trajectory.X, trajectory.U]), pieces, degree)
    return Trajectory(t.copy(), fit[:, :4], fit[:, 4:] * (trajectory.U != 0).any(axis=0),
                      metadata=dict(trajectory.metadata, fit=f"{int(pieces)} pieces of degree "
                                    f"{int(degree)}"))


def piecewise_values(t: np.ndarray, Y: np.ndarray, pieces: int = 40, degree: int = 3,
                     split: str = "time", at: np.ndarray | None = None) -> np.ndarray:
    """``Y`` (n, m) at the times ``t`` (n,) s fitted per column by piecewise polynomials.

    Least-squares polynomials of ``degree`` on ``pieces`` pieces: equal pieces of the time
    span (``split="time"``; a sample on a boundary belongs to the later piece, the last one
    to the last piece) or of the samples (``"samples"``: consecutive runs of samples whose
    sizes differ by at most one, the longer first, as ``numpy.array_split`` cuts them: the
    community's ``InterpolateVector`` / ``InterpolateMatrix`` fits of trajectories and
    gains). Returns the fitted values (n, m), or with ``at`` (k,) s the fit at those
    times (k, m): for ``"samples"`` a time belongs to the first piece whose last sample is
    not before it, as their ``get_value`` picks it (times past the end: the last piece).
    """
    pieces, degree = int(pieces), int(degree)
    if pieces < 1 or degree < 0 or t.size < pieces * (degree + 1):
        raise OptionError(f"cannot fit {pieces} pieces of degree {degree} to {t.size} samples")
    if split == "time":
        edges = np.linspace(t[0], t[-1], pieces + 1)

        def piece_of(times: np.ndarray) -> np.ndarray:
            return np.clip(np.searchsorted(edges, times, side="right") - 1, 0, pieces - 1)
    elif split == "samples":
        parts = np.array_split(np.arange(t.size), pieces)
        last = np.array([t[part[-1]] for part in parts])
        edges = np.array([t[part[0]] for part in parts])

        def piece_of(times: np.ndarray) -> np.ndarray:
            return np.clip(np.searchsorted(last, times, side="left"), 0, pieces - 1)
    else:
        raise OptionError(f"split must be 'time' or 'samples', got {split!r}")
    piece = piece_of(t)
    out_t = t if at is None else np.asarray(at, dtype=np.float64)
    out_piece = piece if at is None else piece_of(out_t)
    fit = np.empty((out_t.size, Y.shape[1]), dtype=np.float64)
    for p in range(pieces):
        vander = np.vander(t[piece == p] - edges[p], degree + 1)  # local time: well conditioned
        coef, *_ = np.linalg.lstsq(vander, Y[piece == p], rcond=None)
        rows = out_piece == p
        fit[rows] = np.vander(out_t[rows] - edges[p], degree + 1) @ coef
    return fit


def community_resample(trajectory: Trajectory, dt: float, pieces: int = 40,
                       degree: int = 3) -> Trajectory:
    """The community MPC's reference: ``trajectory`` fitted, resampled at ``dt`` s.

    Their ``ResampleTrajectory``: ``X`` and ``U`` fitted per column by ``pieces``
    polynomials of ``degree`` over runs of samples (:func:`piecewise_values`, an all-zero
    column stays 0), evaluated at ``n = int(t_end / dt)`` times spread evenly over
    ``[0, t_end]`` (a step of ``t_end / (n - 1)``, not ``dt``). Their MPC takes sample
    ``k`` as the state ``k`` control steps in, so the returned trajectory holds the
    samples at ``k dt`` (n knots): the time base their controller runs on.
    """
    t = trajectory.t
    n = int(t[-1] / dt)
    if n < 2:
        raise OptionError(f"cannot resample a trajectory of {t[-1]:g} s at {dt:g} s")
    times = np.linspace(0.0, t[-1], n)
    Y = np.hstack([trajectory.X, trajectory.U])
    fit = piecewise_values(t, Y, pieces, degree, "samples", at=times)
    fit[:, 4:] *= (trajectory.U != 0).any(axis=0)
    return Trajectory(dt * np.arange(n), fit[:, :4], fit[:, 4:],
                      metadata=dict(trajectory.metadata, fit=f"{int(pieces)} pieces of degree "
                                    f"{int(degree)} over samples, resampled at {dt:g} s"))


def _entry(name: str, file: str, params: ModelParams, trajectory: Trajectory | PathLike | None,
           ) -> tuple[dict[str, Any], ModelParams, Trajectory]:
    """The preset, the design model and the trajectory of entry ``name``.

    ``trajectory``: None for theirs, a CSV path or a Trajectory.
    """
    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"{name} is for the acrobot or the pendubot, not {params.robot!r}")
    preset, entry = community_entry(file, params.robot)
    design = community_design(params, entry.model, name)
    if trajectory is None:
        traj = entry.trajectory
    else:
        traj = Trajectory.from_csv(trajectory) if isinstance(trajectory, (str, os.PathLike)) \
            else trajectory
    return preset, design, traj


def _lqr(preset: dict[str, Any], design: ModelParams, lqr_Q: ArrayLike | None,
         lqr_R: ArrayLike | None, torque_limit: ArrayLike | None) -> LQRController:
    """The entry's LQR at the upright (the preset's weights unless overridden)."""
    return LQRController(design, Q=preset["lqr"]["Q"] if lqr_Q is None else lqr_Q,
                         R=preset["lqr"]["R"] if lqr_R is None else lqr_R,
                         torque_limit=torque_limit)


def _handover(preset: dict[str, Any], primary: ControllerLike, lqr: LQRController,
              handover_eps: ArrayLike | None, rho: float | None = None,
              region: LQRController | None = None) -> SwitchingController:
    """``primary``, then once, for good, ``lqr`` inside the box ``handover_eps``.

    With ``rho``: once the cost-to-go ``e^T S e`` of ``region`` (default ``lqr``) is below
    ``rho`` instead (their real runs' rule, with the S of their LQR's region of attraction).
    """
    if rho is not None:
        return SwitchingController(primary, lqr, CostToGoBelow(region or lqr, float(rho)),
                                   latch=True)
    eps = preset["handover_eps"] if handover_eps is None else handover_eps
    return SwitchingController(primary, lqr, StateInBox(UPRIGHT, eps), latch=True)


def _tvlqr_community(params: ModelParams, trajectory: Trajectory | PathLike | None = None, *,
                     Q: ArrayLike | None = None, R: ArrayLike | None = None,
                     Qf: ArrayLike | str | dict[str, float] | None = None,
                     handover_eps: ArrayLike | None = None, lqr_Q: ArrayLike | None = None,
                     lqr_R: ArrayLike | None = None,
                     velocity_filter: ArrayLike | bool | None = None,
                     velocity_cut: float | None = None,
                     handover_rho: float | None = None,
                     design_limits: ArrayLike | None = None,
                     fit_pieces: int | None = None,
                     torque_limit: ArrayLike | None = None) -> ControllerLike:
    """The community's TVLQR entry: their trajectory, TVLQR weights and handover box.

    Options beyond the entry's weights (none set by the simulation entry; the rig settings
    set them, module docstring): ``velocity_filter`` (4,) the low-pass in front of it
    (``False``/``None``: none) behind the dead zone ``velocity_cut`` (rad/s),
    ``handover_rho`` the hand-over by the cost-to-go of the robot's LQR (instead of the
    box), ``design_limits`` (2,) N m the limits its TVLQR and LQR are designed with, a
    nonzero one actuating the joint (:func:`design_with_limits`).

    The TVLQR tracks the trajectory and its gains fitted by ``fit_pieces`` cubic pieces
    (:func:`piecewise_values`; default the preset's 40, their ``num_break``; 0: the knots
    themselves), as their TVLQR interpolates ``X``, ``U`` and ``K``.
    """
    from .tvlqr import TVLQRController

    preset, robot_design, traj = _entry("tvlqr-community", "tvlqr_community", params,
                                        trajectory)
    design = design_with_limits(robot_design, design_limits)
    lqr = _lqr(preset, design, lqr_Q, lqr_R, torque_limit)
    # the hand-over region: the robot's own LQR (their ROA files were made for it)
    region = lqr if design.actuation == robot_design.actuation else \
        _lqr(preset, robot_design, lqr_Q, lqr_R, None)
    Qv = np.asarray(preset["Q"] if Q is None else Q, dtype=np.float64)
    Qm = np.diag(Qv) if Qv.ndim == 1 else Qv
    qf = community_qf(preset["Qf"] if Qf is None else Qf, Qm, lqr, float(traj.dt))
    tv = TVLQRController(design, traj, Q=Qm, R=preset["R"] if R is None else R, Qf=qf,
                         torque_limit=torque_limit)
    pieces = int(preset.get("fit_pieces", 0) if fit_pieces is None else fit_pieces)
    if pieces:
        t, (X, U, K) = tv.nominal.t, tv.tracked
        def fit(Y: np.ndarray) -> np.ndarray:
            return piecewise_values(t, Y.reshape(t.size, -1), pieces, 3, "samples")

        tv.track(fit(X), fit(U), fit(K).reshape(-1, 2, 4))
    return with_velocity_filter(_handover(preset, tv, lqr, handover_eps, handover_rho, region),
                                preset.get("velocity_filter") if velocity_filter is None
                                else velocity_filter, velocity_cut)


def with_velocity_filter(controller: ControllerLike, alpha: ArrayLike | bool | None,
                         velocity_cut: float | None = None) -> ControllerLike:
    """``controller`` behind the low-pass ``alpha`` (4,) (per control step).

    Unchanged for ``False``/``None`` (an entry's ``velocity_filter``). With
    ``velocity_cut`` (rad/s), velocities below it read as 0 first (:class:`CutLowPass`).
    """
    if alpha is None or alpha is False:
        if velocity_cut:
            raise OptionError("velocity_cut needs a velocity_filter (the dead zone is the "
                              "low-pass's input stage)")
        return controller
    filt = LowPass(alpha) if not velocity_cut else CutLowPass(alpha, velocity_cut)
    return Filtered(controller, filt)


def community_rig_settings(file: str) -> RigSettings:
    """The rig settings of the entry ``presets/<file>.yml``: each robot's ``rig`` mapping.

    Its ``estimator`` (default ``none``) is the rig's estimate for that robot, the rest
    controller options (read by ``pendulab rig run`` only).
    """
    options, estimators = {}, {}
    for robot in ("acrobot", "pendubot"):
        rig = dict(load_preset(file, robot).get("rig") or {})
        estimators[robot] = str(rig.pop("estimator", "none"))
        options[robot] = rig
    return RigSettings(estimators, options)


def _riccati_community(params: ModelParams, trajectory: Trajectory | PathLike | None = None, *,
                       handover_eps: ArrayLike | None = None, lqr_Q: ArrayLike | None = None,
                       lqr_R: ArrayLike | None = None,
                       torque_limit: ArrayLike | None = None) -> SwitchingController:
    """The community's iLQR-Riccati entry: ``u = u_d + k + K (x - x_d)``, then LQR."""
    from .riccati import RiccatiController

    preset, design, traj = _entry("ilqr-riccati-community", "ilqr_riccati_community", params,
                                  trajectory)
    if traj.k is not None:  # their feed-forward enters with the nominal input
        traj = replace(traj, U=traj.U + traj.k)
    ctrl = RiccatiController(design, traj, torque_limit=torque_limit)
    return _handover(preset, ctrl, _lqr(preset, design, lqr_Q, lqr_R, torque_limit),
                     handover_eps)


#: The MPC settings ``ilqr-mpc-community`` takes as options (over its preset's ``mpc``).
_MPC_KEYS = ("N", "dt", "max_iter", "atol", "mu_init", "mu_min", "mu_max", "mu_up",
             "mu_down", "solver", "ls_steps", "Q", "R", "Qf", "final_phase")


def _mpc_community(params: ModelParams, trajectory: Trajectory | PathLike | None = None, *,
                   handover_eps: ArrayLike | None = None, lqr_Q: ArrayLike | None = None,
                   lqr_R: ArrayLike | None = None, torque_limit: ArrayLike | None = None,
                   fit_pieces: int | None = None, fit_degree: int | None = None,
                   **mpc: Any) -> SwitchingController:
    """The community's iLQR-MPC entry: MPC tracking their resampled trajectory, then LQR.

    The MPC tracks, and starts from, the trajectory fitted and resampled at its step
    (:func:`community_resample`) as their controller's ``load_init_traj`` makes it.
    """
    from .ilqr_mpc import stabilizing_mpc

    preset, design, traj = _entry("ilqr-mpc-community", "ilqr_mpc_community", params,
                                  trajectory)
    settings = preset["mpc"] | mpc
    reference = community_resample(
        traj, float(settings["dt"]), preset["fit_pieces"] if fit_pieces is None else fit_pieces,
        preset["fit_degree"] if fit_degree is None else fit_degree)
    ctrl = stabilizing_mpc(design, reference, **settings,
                           **({} if torque_limit is None else {"torque_limit": torque_limit}))
    return _handover(preset, ctrl, _lqr(preset, design, lqr_Q, lqr_R, torque_limit),
                     handover_eps)


for _record in (
        ControllerRecord("tvlqr-community", _tvlqr_community,
                         "the community's TVLQR entry: their iLQR trajectory, TVLQR, then LQR "
                         "inside their box", timing=COMMUNITY_TIMING,
                         model=COMMUNITY_MODEL,
                         presets=("tvlqr_community",),
                         rig=community_rig_settings("tvlqr_community")),
        ControllerRecord("ilqr-riccati-community", _riccati_community,
                         "the community's iLQR-Riccati entry: their trajectory with its own "
                         "gains, then LQR inside their box", timing=COMMUNITY_TIMING,
                         model=COMMUNITY_MODEL,
                         presets=("ilqr_riccati_community",)),
        ControllerRecord("ilqr-mpc-community", _mpc_community,
                         "the community's iLQR-MPC entry: MPC along their fitted trajectory, "
                         "then LQR inside their box", timing=COMMUNITY_TIMING,
                         model=COMMUNITY_MODEL,
                         options=("trajectory", "handover_eps", "lqr_Q", "lqr_R",
                                  "torque_limit", "fit_pieces", "fit_degree") + _MPC_KEYS,
                         presets=("ilqr_mpc_community",))):
    register_record(_record)
