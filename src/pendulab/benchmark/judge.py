"""One judge for every run: the task's verdict, the leaderboard criteria and scores.

Simulated runs, rig runs (real or virtual) and recorded files are all judged by
:func:`judge_run`, from the run's time ``t`` (n,) s, its measured state ``x`` (n, 4) and its
commanded torque ``u`` (n, 2) N m. Two success rules are reported, each under its own name:

- ``success`` (pendulab's strict rule): the state reached the upright within ``eps``
  (wrapped angles) and stayed there to the end, and the run lasted its planned length
  (at least 0.99 of it): a run stopped early is never a success.
- ``community["success"]`` (the community scorer's rule): the run ends "up" (SPEC.md 9
  height rule), i.e. the final contiguous up segment starts before the last sample,
  whatever the run's length (a run cut short by a safety stop while up counts).

The scores ``score_v1`` / ``score_v2`` follow SPEC.md 9 (success = up at the end and the
planned length run); ``community["score_v1"]`` / ``community["score_v2"]`` are what the
community's leaderboard code computes for the same run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

from ..dynamics.angles import UPRIGHT, state_error
from ..errors import OptionError
from ..params import ModelParams
from ..sim.result import DEFAULT_EPS
from .scores import V2_NORMALISERS, is_up, performance_criteria, score_v1, score_v2, score_v3

if TYPE_CHECKING:
    from .._typing import ArrayLike, FloatArray
    from ..hardware.result import RunResult

__all__ = ["Judgement", "judge_run", "rig_judge", "community_swingup", "V3_MIN_DURATION",
           "COMPLETE_FRACTION"]

#: Runs planned for at least this long (s) also get ``score_v3`` (uptime / planned length).
V3_MIN_DURATION = 60.0
#: A run "completed" when it lasted at least this fraction of its planned length (SPEC.md 9).
COMPLETE_FRACTION = 0.99


@dataclass(frozen=True)
class Judgement:
    """The verdict, criteria and scores of one run (times in s from the run's start).

    Attributes
    ----------
    robot : str
        The robot (``acrobot``, ``pendubot``).
    t_planned, duration : float
        The planned and the actual length of the run (s).
    completed : bool
        The run lasted at least :data:`COMPLETE_FRACTION` of its planned length.
    eps : list of float, length 4
        Tolerance of the strict verdict (rad, rad/s).
    success : bool
        Pendulab's strict rule (see the module docstring).
    reached : bool
        The state came within ``eps`` of the upright at some sample.
    balanced_from : float or None
        Start (s) of the final stretch within ``eps``, None if the run ends outside.
    final_error : list of float or None
        Wrapped error of the last state from the upright (4,); None if too short to judge.
    swingup_time : float or None
        The swing-up time (s) of :class:`~pendulab.benchmark.scores.Criteria`.
    criteria : dict or None
        :class:`~pendulab.benchmark.scores.Criteria` as a dict, or None for a run of fewer
        than two samples.
    score_v1, score_v2 : float
        The leaderboard scores (SPEC.md 9).
    normalisers : str
        The v2 normalisers used.
    score_v3 : float or None
        Uptime over the planned length, for runs of at least :data:`V3_MIN_DURATION`.
    community : dict
        The community scorer's ``success``, ``swingup_time``, ``score_v1`` and
        ``score_v2``.
    """

    robot: str
    t_planned: float
    duration: float
    completed: bool
    eps: list[float]
    success: bool
    reached: bool
    balanced_from: float | None
    final_error: list[float] | None
    swingup_time: float | None
    criteria: dict[str, Any] | None
    score_v1: float
    score_v2: float
    normalisers: str
    score_v3: float | None
    community: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-able dict."""
        return asdict(self)

    def describe(self, community: bool = True) -> str:
        """One line: the strict verdict, why, the swing-up time and the scores.

        With ``community``, the line also gives the community rule's verdict and v2 score.
        """
        if self.success:
            head = (f"success: within eps {self.eps} of the upright from "
                    f"{self.balanced_from:.2f} s to the end")
        elif not self.completed:
            head = (f"no success: the run stopped at {self.duration:.2f} s of the planned "
                    f"{self.t_planned:g} s")
        elif self.final_error is not None:
            err = ", ".join(f"{abs(e):.2f}" for e in self.final_error)
            head = (f"no success: ended off the upright (|error| {err}; eps {self.eps})"
                    if not self.reached else
                    f"no success: reached the upright but left it (final |error| {err})")
        else:
            head = "no success: too short to judge"
        swing = "none" if self.swingup_time is None else f"{self.swingup_time:.2f} s"
        v3 = "" if self.score_v3 is None else f", v3 {self.score_v3:.3f}"
        line = (f"{head}; swing-up {swing}; v1 {self.score_v1:.3f}, v2 {self.score_v2:.3f} "
                f"({self.normalisers} normalisers){v3}")
        if not community:
            return line
        comm = "success" if self.community["success"] else "no success"
        return f"{line}; the community's rule: {comm}, v2 {self.community['score_v2']:.3f}"


def community_swingup(t: npt.NDArray[np.float64], up: ArrayLike) -> tuple[float, bool]:
    """The community scorer's swing-up time (s) and success.

    From times ``t`` (n,) (s) and "up" flags ``up`` (n,). Their scan walks back from the
    second-to-last sample to the second one while the samples are up (the last sample
    itself is not examined); the swing-up time is the recording's own clock at the earliest
    such sample (``t[n - 1]`` if none is up), and the run is a success when that time is
    before ``t[-1]``.
    """
    inner = np.asarray(up, dtype=bool)[1:-1][::-1]  # samples n-2 ... 1
    run = inner.size if inner.all() else int(np.argmin(inner))
    index = t.size - 1 - run
    return float(t[index]), bool(t[index] < t[-1])


def _final_segment_start(mask: npt.NDArray[np.bool_]) -> int | None:
    """Index where the final contiguous True segment of ``mask`` starts, None if it ends False."""
    if not mask[-1]:
        return None
    off = np.flatnonzero(~mask)
    return 0 if off.size == 0 else int(off[-1] + 1)


def judge_run(t: ArrayLike, x: ArrayLike, u: ArrayLike, params: ModelParams,
              t_planned: float | None = None, eps: ArrayLike = DEFAULT_EPS,
              normalisers: str = "simulation") -> Judgement:
    """Judge one run.

    Parameters
    ----------
    t : array_like, shape (n,)
        Times (s), strictly increasing (steps may vary, as on a rig).
    x : array_like, shape (n, 4)
        Measured states ``q1, q2, dq1, dq2`` (rad, rad/s).
    u : array_like, shape (n, 2)
        Commanded torques (N m), the controller's output.
    params : ModelParams
        The robot (its name is reported) and the link lengths of the "up" rule.
    t_planned : float, optional
        Planned length of the run (s); default the run's own length.
    eps : array_like, shape (4,)
        Tolerance of the strict verdict on ``|wrapped x - [pi, 0, 0, 0]|``.
    normalisers : {"simulation", "real"}
        The v2 normalisers (SPEC.md 9).

    Returns
    -------
    Judgement

    Raises
    ------
    OptionError
        For unknown normalisers, a bad ``eps`` or a negative planned length.
    """
    if normalisers not in V2_NORMALISERS:
        raise OptionError(f"unknown normalisers {normalisers!r}; use 'simulation' or 'real'")
    eps = np.asarray(eps, dtype=np.float64)
    if eps.shape != (4,) or not np.all(eps > 0):
        raise OptionError(f"eps must be 4 positive numbers, got {eps.tolist()}")
    t = np.asarray(t, dtype=np.float64)
    duration = float(t[-1] - t[0]) if t.size else 0.0
    planned = duration if t_planned is None else float(t_planned)
    if not (np.isfinite(planned) and planned >= 0):
        raise OptionError(f"the planned length must be a number of seconds >= 0, got {planned}")
    long_run = planned >= V3_MIN_DURATION - 1e-9
    base = {"robot": params.robot, "t_planned": planned, "duration": duration,
            "completed": duration >= COMPLETE_FRACTION * planned - 1e-9, "eps": eps.tolist(),
            "normalisers": normalisers}
    if t.size < 2:
        return Judgement(**base, success=False, reached=False, balanced_from=None,
                         final_error=None, swingup_time=None, criteria=None, score_v1=0.0,
                         score_v2=0.0, score_v3=0.0 if long_run else None,
                         community={"success": False, "swingup_time": None,
                                    "score_v1": 0.0, "score_v2": 0.0})
    crit = performance_criteria(t, x, u, params.l1, params.l2, planned)
    x = np.asarray(x, dtype=np.float64)
    err = state_error(x, UPRIGHT)
    inside = np.all(np.abs(err) < eps, axis=-1)
    start = _final_segment_start(inside)
    c_time, c_success = community_swingup(t, is_up(x, params.l1, params.l2))
    community = dict(crit.to_dict(), success=c_success, swingup_time=c_time)
    return Judgement(
        **base,
        success=bool(start is not None and base["completed"]),
        reached=bool(inside.any()),
        balanced_from=None if start is None else float(t[start] - t[0]),
        final_error=err[-1].tolist(),
        swingup_time=crit.swingup_time,
        criteria=crit.to_dict(),
        score_v1=score_v1(crit),
        score_v2=score_v2(crit, normalisers),
        score_v3=score_v3(crit.uptime, planned) if long_run else None,
        community={"success": c_success, "swingup_time": c_time,
                   "score_v1": score_v1(community), "score_v2": score_v2(community, normalisers)},
    )


def rig_judge(params: ModelParams, t_planned: float, eps: ArrayLike = DEFAULT_EPS,
              normalisers: str = "real") -> Callable[[RunResult], Judgement]:
    """The ``judge`` of :func:`pendulab.hardware.run`: a rig run judged from its recording.

    The judge reads the time, the readings as the measured state and the controller's
    torque ``tau_con``: the same columns ``pendulab score --recording`` takes from its
    ``experiment.csv``. The arguments are those of :func:`judge_run`.
    """

    def judge(result: RunResult) -> Judgement:
        # only the optional tau_fric column may be None
        cols = cast("dict[str, FloatArray]", result.recording.columns())
        return judge_run(cols["time"], cols["x"], cols["tau_con"], params, t_planned=t_planned,
                         eps=eps, normalisers=normalisers)

    return judge
