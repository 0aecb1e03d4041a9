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

Registered here: ``tvlqr-community`` (TVLQR along the trajectory, handing over once, for
good, to LQR inside the entry's box ``handover_eps``, behind the low-pass of their real run,
``velocity_filter``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from ..dynamics.angles import UPRIGHT
from ..errors import OptionError
from ..filters import LowPass
from ..params import ModelParams
from ..params.io import from_dict
from ..params.yaml_format import parse_yaml
from ..trajopt import Trajectory
from .combinators import Filtered, StateInBox, SwitchingController, load_preset
from .lqr import LQRController
from .registry import ControllerRecord, RunSettings, register_record

__all__ = ["CommunityTrajectory", "community_trajectory", "community_design",
           "community_entry", "community_qf", "COMMUNITY_TIMING", "RIG_KEYS"]

#: The leaderboards' task: 10 s at 2 ms (LEADERBOARDS.md "Common task").
COMMUNITY_TIMING = RunSettings(10.0, 0.002)
#: Parameters that make a rig: a trajectory is only valid on a model with the same values.
RIG_KEYS = ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "g", "gr")


@dataclass(frozen=True)
class CommunityTrajectory:
    """A community trajectory folder: ``trajectory`` (t (n,), X (n, 4), U (n, 2), their
    ``K``, ``k``), ``model`` (the model it was optimised on) and ``ilqr`` (the iLQR weights)."""

    name: str
    trajectory: Trajectory
    model: ModelParams
    ilqr: dict


def _folder(name: str):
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


def community_qf(spec, Q: np.ndarray, lqr: LQRController, dt: float) -> np.ndarray:
    """pendulab's Qf (4, 4) for the community's per-step ``spec``: a diagonal (4,),
    ``{"times_Q": c}`` or ``"lqr_cost_to_go"``, times ``dt`` (their recursion does not scale
    the stage by dt, pendulab's does: the same gains need ``Qf dt``)."""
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


def community_entry(file: str, robot: str) -> tuple[dict, CommunityTrajectory]:
    """The preset ``presets/<file>.yml`` for ``robot`` and its trajectory folder."""
    preset = load_preset(file, robot)
    if "trajectory" not in preset:
        raise OptionError(f"preset {file}.yml for the {robot} names no trajectory folder")
    return preset, community_trajectory(str(preset["trajectory"]))


def _tvlqr_community(params: ModelParams, trajectory=None, *, Q=None, R=None, Qf=None,
                     handover_eps=None, lqr_Q=None, lqr_R=None, velocity_filter=None,
                     torque_limit=None):
    """The community's TVLQR entry: their trajectory, TVLQR weights and handover box."""
    from .tvlqr import TVLQRController

    if params.robot not in ("acrobot", "pendubot"):
        raise OptionError(f"tvlqr-community is for the acrobot or the pendubot, "
                          f"not {params.robot!r}")
    preset, entry = community_entry("tvlqr_community", params.robot)
    design = community_design(params, entry.model, "tvlqr-community")
    if trajectory is None:
        traj = entry.trajectory
    else:
        traj = Trajectory.from_csv(trajectory) if isinstance(trajectory, (str, os.PathLike)) \
            else trajectory
    lqr = LQRController(design, Q=preset["lqr"]["Q"] if lqr_Q is None else lqr_Q,
                        R=preset["lqr"]["R"] if lqr_R is None else lqr_R,
                        torque_limit=torque_limit)
    Qv = np.asarray(preset["Q"] if Q is None else Q, dtype=np.float64)
    Qm = np.diag(Qv) if Qv.ndim == 1 else Qv
    qf = community_qf(preset["Qf"] if Qf is None else Qf, Qm, lqr, float(traj.dt))
    tv = TVLQRController(design, traj, Q=Qm, R=preset["R"] if R is None else R, Qf=qf,
                         torque_limit=torque_limit)
    eps = preset["handover_eps"] if handover_eps is None else handover_eps
    ctrl = SwitchingController(tv, lqr, StateInBox(UPRIGHT, eps), latch=True)
    return with_velocity_filter(ctrl, preset.get("velocity_filter")
                                if velocity_filter is None else velocity_filter)


def with_velocity_filter(controller, alpha):
    """``controller`` behind the low-pass ``alpha`` (4,) (per control step), or unchanged
    for ``False``/``None`` (an entry's ``velocity_filter``)."""
    if alpha is None or alpha is False:
        return controller
    return Filtered(controller, LowPass(alpha))


register_record(ControllerRecord(
    "tvlqr-community", _tvlqr_community,
    "the community's TVLQR entry: their iLQR trajectory, TVLQR, then LQR inside their box",
    timing=COMMUNITY_TIMING, presets=("tvlqr_community",)))
