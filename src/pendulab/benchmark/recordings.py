"""Scoring recorded runs (real or virtual rig, CSV layout of SPEC.md 11) as the boards do.

The columns are the community scorer's: time ``time``, measured state ``pos_meas*`` and
``vel_meas*`` (else ``pos*``/``vel*``, as pendulab's rig writes its readings) and commanded
torque ``tau_con*`` (else ``tau*``). Each file is judged by
:func:`~pendulab.benchmark.judge.judge_run`; the real-hardware boards show the ``best`` and
the ``average`` of the community's scores over an entry's runs.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import params as P
from ..errors import OptionError
from ..io import check_time, pick_group, read_csv
from .judge import judge_run

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray

__all__ = ["score_recordings", "load_scored_run", "infer_robot", "PROTOCOLS",
           "PASSIVE_ALLOWANCE", "SCORED_COLUMNS"]

#: The columns the community's scorer uses, in order of preference (SPEC.md 11 prefixes).
SCORED_COLUMNS = {"position": ("pos_meas", "pos"), "velocity": ("vel_meas", "vel"),
                  "commanded torque": ("tau_con", "tau")}

#: Score of each protocol, by its key in the community's block of a judgement.
PROTOCOLS = {"v1": "score_v1", "v2": "score_v2"}
#: Torque (N m) the passive joint may command (friction compensation, SPEC.md 9).
PASSIVE_ALLOWANCE = 0.5


def infer_robot(u: ArrayLike, source: str = "recording") -> tuple[str, str]:
    """The robot whose active joint is the one commanding more than the passive allowance.

    ``u`` (n, 2) are the commanded torques (N m); ``source`` names them in messages.
    Returns ``(robot, reason)``; raises :class:`OptionError` when both or neither joint
    exceed :data:`PASSIVE_ALLOWANCE` (then the robot must be given).
    """
    peak = np.max(np.abs(u), axis=0)
    active = np.flatnonzero(peak > PASSIVE_ALLOWANCE + 1e-9)
    if active.size != 1:
        which = "both joints command" if active.size == 2 else "neither joint commands"
        raise OptionError(f"{source}: cannot infer the robot: {which} more than the passive "
                          f"joint's {PASSIVE_ALLOWANCE:g} N m (peaks {peak[0]:.3g}, "
                          f"{peak[1]:.3g} N m); give --robot")
    j = int(active[0])
    robot = "pendubot" if j == 0 else "acrobot"
    return robot, (f"inferred: joint {j + 1} commands up to {peak[j]:.2f} N m, joint "
                   f"{2 - j} at most {peak[1 - j]:.2f} N m")


def load_scored_run(path: str | os.PathLike[str]
                    ) -> tuple[FloatArray, FloatArray, FloatArray, dict[str, str]]:
    """Read one recording: ``t`` (n,) s, ``x`` (n, 4), ``u`` (n, 2) N m, the prefixes used.

    Raises :class:`~pendulab.errors.DataFormatError` (one line naming the file) for an
    unreadable, binary or empty file, missing columns, non-finite values, fewer than two
    samples or a time that does not increase strictly.
    """
    columns = read_csv(path)
    picked = {what: pick_group(columns, prefixes, str(path), what)
              for what, prefixes in SCORED_COLUMNS.items()}
    t = columns["time"]
    check_time(t, str(path))
    x = np.hstack([picked["position"][0], picked["velocity"][0]])
    return t, x, picked["commanded torque"][0], {k: v[1] for k, v in picked.items()}


def score_recordings(paths: Sequence[str | os.PathLike[str]], protocol: str = "v2",
                     robot: str | None = None, params: str = "design_C.1/model_1.0",
                     t_planned: float = 10.0, normalisers: str = "real") -> dict[str, Any]:
    """Judge recordings and summarise them as a real-hardware board.

    Parameters
    ----------
    paths : list of path
        Recording CSV files (SPEC.md 11 layout).
    protocol : {"v1", "v2"}
        The score the board ranks by (the community's rule).
    robot : {"acrobot", "pendubot"}, optional
        Default: inferred per file (:func:`infer_robot`).
    params : str
        Parameter set of the link lengths (the "up" rule).
    t_planned : float
        Planned length of each run (s), for pendulab's strict verdict.
    normalisers : {"real", "simulation"}
        The v2 normalisers.

    Returns
    -------
    dict
        ``runs`` (per file: file, robot, how it was chosen, the column prefixes used, the
        judgement, ``score``),
        ``best`` (score and file), ``average``, ``successes`` (community rule) and settings.
    """
    if protocol not in PROTOCOLS:
        raise OptionError(f"unknown protocol {protocol!r}; use one of {sorted(PROTOCOLS)}")
    if not paths:
        raise OptionError("no recordings given")
    runs: list[dict[str, Any]] = []
    for path in paths:
        t, x, u, used = load_scored_run(path)
        name, reason = robot, "given"
        if name is None:
            name, reason = infer_robot(u, source=str(path))
        model = P.load(params, robot=name)
        verdict = judge_run(t, x, u, model, t_planned=t_planned, normalisers=normalisers)
        runs.append({"file": str(path), "name": Path(path).name, "robot": name,
                     "robot_source": reason, "columns": used, "judgement": verdict.to_dict(),
                     "score": verdict.community[PROTOCOLS[protocol]]})
    scores = np.array([r["score"] for r in runs])
    best = int(np.argmax(scores))
    return {"protocol": protocol, "normalisers": normalisers, "params": params,
            "t_planned": t_planned, "rule": "community", "runs": runs,
            "best": {"score": float(scores[best]), "file": runs[best]["file"]},
            "average": float(np.mean(scores)),
            "successes": int(sum(r["judgement"]["community"]["success"] for r in runs)),
            "count": len(runs)}
