"""The judge of every run: strict and community verdicts, criteria and scores."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.benchmark.judge import community_swingup, judge_run
from pendulab.benchmark.scores import performance_criteria, score_v2
from pendulab.errors import OptionError

ACROBOT = P.load("design_C.1/model_1.0", robot="acrobot")
UP = np.array([np.pi, 0.0, 0.0, 0.0])


def _run(t_end: float, t_up: float, dt: float = 0.01, final=UP):
    """Hanging until ``t_up``, then at ``final`` (a step), with a small torque."""
    t = np.arange(0.0, t_end + dt / 2, dt)
    x = np.where((t >= t_up)[:, None], final, 0.0)
    u = np.column_stack([np.zeros_like(t), 0.5 * np.sin(t)])
    return t, x, u


@pytest.mark.parametrize("up,index,success", [
    ([1, 1, 1, 1, 1], 1, True),  # their scan stops at the second sample
    ([0, 0, 1, 1, 1], 2, True),
    ([0, 1, 1, 1, 0], 1, True),  # the last sample is not examined
    ([1, 1, 1, 0, 0], 4, False),  # not up before the end: time = t[-1], no success
    ([0, 0, 0, 0, 1], 4, False),
])
def test_community_swingup_scan(up, index, success):
    t = np.array([0.5, 1.0, 1.5, 2.0, 2.5])  # the recording's own clock, not from 0
    assert community_swingup(t, np.array(up, bool)) == (t[index], success)


def test_a_balanced_run_is_a_success_by_both_rules():
    t, x, u = _run(10.0, 4.0)
    j = judge_run(t, x, u, ACROBOT, t_planned=10.0, normalisers="real")
    assert j.success and j.reached and j.completed and j.community["success"]
    assert j.balanced_from == pytest.approx(4.0) and j.swingup_time == pytest.approx(4.0)
    crit = performance_criteria(t, x, u, ACROBOT.l1, ACROBOT.l2, 10.0)
    assert j.criteria == crit.to_dict()
    assert j.score_v2 == pytest.approx(score_v2(crit, "real"))
    assert j.community["score_v2"] == pytest.approx(j.score_v2)  # the clock starts at 0
    assert j.score_v3 is None and j.normalisers == "real" and j.robot == "acrobot"
    assert j.describe().startswith("success: within eps [0.1, 0.1, 0.5, 0.5]")


def test_a_run_stopped_early_is_no_success_but_counts_for_the_community():
    t, x, u = _run(5.0, 4.0)  # a safety stop at 5 s of a planned 10 s, while up
    j = judge_run(t, x, u, ACROBOT, t_planned=10.0)
    assert not j.success and not j.completed and j.balanced_from == pytest.approx(4.0)
    assert j.score_v1 == 0.0 and j.score_v2 == 0.0  # SPEC.md 9: the planned length counts
    assert j.community["success"] and j.community["score_v2"] > 0.5
    assert "stopped at 5.00 s of the planned 10 s" in j.describe()
    assert judge_run(t, x, u, ACROBOT).success  # planned = its own length


def test_a_run_ending_up_but_off_the_upright_is_no_strict_success():
    off = np.array([np.pi - 0.3, 0.0, 0.0, 0.0])  # "up" by the height rule, 0.3 rad off
    t, x, u = _run(10.0, 4.0, final=off)
    j = judge_run(t, x, u, ACROBOT, t_planned=10.0)
    assert not j.success and not j.reached and j.completed
    assert j.final_error[0] == pytest.approx(-0.3)
    assert j.criteria["success"] and j.community["success"] and j.score_v2 > 0
    assert "ended off the upright (|error| 0.30, 0.00, 0.00, 0.00" in j.describe()


def test_a_run_that_never_swings_up_scores_zero():
    t, x, u = _run(10.0, 20.0)
    j = judge_run(t, x, u, ACROBOT, t_planned=10.0)
    assert not j.success and not j.community["success"] and j.swingup_time is None
    assert j.community["swingup_time"] == pytest.approx(10.0)
    assert j.score_v1 == j.score_v2 == j.community["score_v2"] == 0.0


def test_long_runs_get_the_uptime_score():
    t, x, u = _run(60.0, 15.0, dt=0.05)
    j = judge_run(t, x, u, ACROBOT, t_planned=60.0)
    assert j.score_v3 == pytest.approx(45.0 / 60.0, abs=1e-3)
    assert j.score_v3 == pytest.approx(j.criteria["uptime"] / 60.0)


def test_a_run_too_short_to_judge():
    j = judge_run(np.zeros(1), np.zeros((1, 4)), np.zeros((1, 2)), ACROBOT, t_planned=10.0)
    assert not j.success and j.criteria is None and j.score_v2 == 0.0
    assert "too short" in j.describe() or "stopped at 0.00 s" in j.describe()


def test_bad_options():
    t, x, u = _run(1.0, 0.5)
    with pytest.raises(OptionError, match="normalisers"):
        judge_run(t, x, u, ACROBOT, normalisers="lab")
    with pytest.raises(OptionError, match="eps must be 4 positive"):
        judge_run(t, x, u, ACROBOT, eps=[0.1, 0.1, 0.5])
    with pytest.raises(OptionError, match="planned length"):
        judge_run(t, x, u, ACROBOT, t_planned=float("nan"))
