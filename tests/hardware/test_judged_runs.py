"""Rig runs are judged: the verdict in RunResult and result.json, the one-line summary."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pendulab.benchmark.judge import rig_judge
from pendulab.benchmark.recordings import score_recordings
from pendulab.control import LQRController
from pendulab.control.builtin import ZeroTorque
from pendulab.hardware import SimulatedRig, run

from .conftest import NEAR_TOP
from .test_loop import Failing

#: Near the top, falling without torque: about 0.2 rad off after 1 s.
FALLING = np.array([3.09, 0.0, 0.0, 0.0])


def test_a_balanced_run_is_judged_a_success(plant, limits, fast_options, tmp_path):
    rig = SimulatedRig(plant, NEAR_TOP, dt=0.002)
    result = run(rig, LQRController(plant), limits, fast_options, params=plant, out=tmp_path,
                 judge=rig_judge(plant, fast_options.t_final))
    v = result.verdict
    assert result.ok and v.success and v.community["success"] and v.normalisers == "real"
    assert v.balanced_from == 0.0 and v.score_v2 > 0.99
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["success"] is True and summary["ok"] is True
    assert summary["criteria"] == pytest.approx(v.criteria)
    assert summary["score_v2"] == pytest.approx(v.score_v2) and summary["score_v3"] is None
    # scoring the written experiment.csv reads the same columns and gives the same numbers
    again = score_recordings([tmp_path / "experiment.csv"], robot="pendubot",
                             t_planned=fast_options.t_final)["runs"][0]["judgement"]
    assert again["community"] == pytest.approx(v.community)
    assert again["score_v2"] == pytest.approx(v.score_v2) and again["success"]


def test_a_completed_run_that_falls_is_no_success_and_not_ok(plant, limits, fast_options):
    rig = SimulatedRig(plant, FALLING, dt=0.002)
    options = dataclasses.replace(fast_options, t_final=1.0)
    result = run(rig, ZeroTorque(), limits, options, params=plant,
                 judge=rig_judge(plant, options.t_final))
    v = result.verdict
    assert result.completed_safely and not result.ok and result.stop_reason == "completed"
    assert not v.success and v.reached and v.completed
    assert np.max(np.abs(v.final_error[:2])) > 0.1
    assert v.criteria["success"] and v.score_v2 > 0.9  # still "up" by the height rule
    assert v.describe().startswith("no success: reached the upright but left it")


def test_a_run_stopped_early_while_up_is_no_success(plant, limits, fast_options):
    rig = SimulatedRig(plant, NEAR_TOP, dt=0.002)
    result = run(rig, Failing(plant, "raise", t_fail=0.2), limits, fast_options,
                 params=plant, judge=rig_judge(plant, fast_options.t_final))
    v = result.verdict
    assert result.stop_reason == "controller" and not v.completed
    assert not v.success and v.score_v2 == 0.0
    assert v.community["success"] and v.community["score_v2"] > 0.9  # their rule counts it
    assert v.describe().startswith("no success: the run stopped at 0.20 s of the planned")


def test_a_failing_judge_leaves_the_files(plant, limits, fast_options, tmp_path):
    def judge(result):
        raise ValueError("judge broke")

    rig = SimulatedRig(plant, NEAR_TOP, dt=0.002)
    result = run(rig, LQRController(plant), limits, fast_options, params=plant, out=tmp_path,
                 judge=judge)
    assert result.verdict is None and result.metadata["judge_error"] == "ValueError: judge broke"
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["ok"] and "success" not in summary
    assert (tmp_path / "experiment.csv").is_file()


def test_rig_run_command_prints_and_writes_the_verdict(tmp_path, capsys):
    pytest.importorskip("can")
    from pendulab.cli.main import main

    argv = ["rig", "run", "--robot", "pendubot", "--controller", "zero", "--x0",
            "3.09 0 0 0", "--brake-time", "0.05", "--watchdog", "0.5", "--max-overruns",
            "1000", "--t-final", "1.0", "--rate", "200", "--no-plot", "--out", str(tmp_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "completed: t_final reached\n  judged: no success: " in out
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["ok"] is False and summary["completed_safely"] is True  # off the upright
    assert summary["success"] is False
    assert summary["normalisers"] == "real" and summary["t_planned"] == 1.0
    assert set(summary["community"]) == {"success", "swingup_time", "score_v1", "score_v2"}
