"""Scoring recorded runs by the community's rules; ``pendulab score --recording``."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pendulab.benchmark.recordings import infer_robot, load_scored_run, score_recordings
from pendulab.cli.main import main
from pendulab.errors import DataFormatError, OptionError
from pendulab.io import read_csv, write_csv


@pytest.fixture(scope="module")
def real(shared_data):
    return shared_data / "experiments/acrobot_real_hardware_v2/experiment01.csv"


def _rewrite(src, dst, keep=None, edit=None):
    """Copy a CSV, keeping the columns ``keep(name)`` and editing the rows ``edit(rows)``."""
    lines = src.read_text().splitlines()
    header = lines[0].split(",")
    idx = [i for i, h in enumerate(header) if keep is None or keep(h)]
    rows = [[line.split(",")[i] for i in idx] for line in lines]
    if edit is not None:
        rows = [rows[0]] + edit(rows[1:])
    dst.write_text("\n".join(",".join(r) for r in rows) + "\n")
    return dst


def test_the_real_run_scores_as_published(real):
    """The community's published v2 score of this run (real-system normalisers) is 0.588."""
    board = score_recordings([real], protocol="v2")
    run = board["runs"][0]
    assert run["robot"] == "acrobot" and run["robot_source"].startswith("inferred")
    assert run["columns"] == {"position": "pos_meas", "velocity": "vel_meas",
                              "commanded torque": "tau_con"}
    j = run["judgement"]
    assert round(run["score"], 3) == 0.588 and run["score"] == j["community"]["score_v2"]
    assert j["community"]["success"] and j["community"]["swingup_time"] == pytest.approx(
        4.0299, abs=1e-4)
    c = j["criteria"]
    assert c["energy"] == pytest.approx(13.715, abs=1e-3)
    assert c["torque_cost"] == pytest.approx(3.766, abs=1e-3)
    assert c["torque_smoothness"] == pytest.approx(0.0886, abs=1e-4)
    assert c["velocity_cost"] == pytest.approx(109.696, abs=1e-3)
    assert c["max_torque"] == pytest.approx(2.989, abs=1e-3)
    # pendulab's strict rule agrees: within eps of the upright from 4.47 s, 10 s run
    assert j["success"] and j["balanced_from"] == pytest.approx(4.473, abs=1e-3)
    assert board["best"]["score"] == board["average"] == run["score"]
    assert round(score_recordings([real], protocol="v1")["runs"][0]["score"], 3) == 0.821


def test_pendulab_rig_layout_scores_the_same(real, tmp_path):
    """pendulab's experiment.csv holds the reading as pos/vel and tau_con: same score."""
    cols = read_csv(real)
    stack = lambda *names: np.column_stack([cols[n] for n in names])  # noqa: E731
    own = write_csv(tmp_path / "experiment.csv", {
        "time": cols["time"], "x": stack("pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2"),
        "u": stack("tau_con1", "tau_con2") * 0.9, "tau_con": stack("tau_con1", "tau_con2")})
    a, b = (score_recordings([p])["runs"][0] for p in (real, own))
    assert b["columns"] == {"position": "pos", "velocity": "vel", "commanded torque": "tau_con"}
    assert b["score"] == pytest.approx(a["score"], abs=1e-12)


def test_best_and_average_over_several_runs(real, tmp_path, capsys):
    short = _rewrite(real, tmp_path / "cut.csv", edit=lambda rows: rows[:1200])  # ~3 s: down
    out = tmp_path / "out"
    assert main(["score", "--recording", str(real), str(short), "--protocol", "v2",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "experiment01.csv: acrobot (inferred: joint 2 commands up to 2.99 N m" in text
    assert "v2 score 0.588 (real normalisers)" in text
    assert "cut.csv" in text and "no success (not up at the end)" in text
    assert f"best 0.588 ({real}), average 0.294, successes 1/2" in text
    board = json.loads((out / "result.json").read_text())
    assert [r["name"] for r in board["runs"]] == ["experiment01.csv", "cut.csv"]
    assert board["runs"][1]["score"] == 0.0 and board["successes"] == 1
    assert board["average"] == pytest.approx(board["runs"][0]["score"] / 2)
    assert board["best"]["file"] == str(real)


def test_robot_inference(real, tmp_path):
    swap = {"tau_con1": "tau_con2", "tau_con2": "tau_con1"}  # the pendubot: joint 1 active
    pend = tmp_path / "pendubot.csv"
    lines = real.read_text().splitlines()
    header = [swap.get(h, h) for h in lines[0].split(",")]
    pend.write_text("\n".join([",".join(header)] + lines[1:]) + "\n")
    board = score_recordings([pend])
    assert board["runs"][0]["robot"] == "pendubot"
    assert score_recordings([pend], robot="acrobot")["runs"][0]["robot_source"] == "given"
    with pytest.raises(OptionError, match="both joints command more than the passive"):
        infer_robot(np.full((3, 2), 2.0), "x.csv")
    with pytest.raises(OptionError, match="x.csv: cannot infer the robot: neither joint"):
        infer_robot(np.full((3, 2), 0.1), "x.csv")


def _missing(real, tmp_path):
    return _rewrite(real, tmp_path / "bad.csv", keep=lambda h: not h.startswith("tau_con")
                    and h not in ("tau1", "tau2"))


def _time(real, tmp_path):
    def swap(rows):
        rows[100], rows[101] = rows[101], rows[100]
        return rows
    return _rewrite(real, tmp_path / "bad.csv", edit=swap)


def _nan(real, tmp_path):
    def nan(rows):
        rows[200] = ["nan"] * len(rows[200])
        return rows
    return _rewrite(real, tmp_path / "bad.csv", edit=nan)


def _binary(real, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_bytes(real.read_bytes()[:300] + bytes(range(256)))
    return path


def _nul(real, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_bytes(real.read_bytes()[:300] + b"\x00\x00")
    return path


def _empty(real, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("")
    return path


@pytest.mark.parametrize("make,problem", [
    (_missing, r"no commanded torque columns \(tau_con1, tau_con2 or tau1, tau2\)"),
    (_time, "time is not strictly increasing at sample 101"),
    (_nan, "non-finite value in column 'time' at data row 201"),
    (_binary, r"not a text \(UTF-8\) CSV file"),
    (_nul, r"not a text CSV file \(binary data"),
    (_empty, "empty file"),
])
def test_bad_recordings_get_one_clear_error(real, tmp_path, capsys, make, problem):
    path = make(real, tmp_path)
    with pytest.raises(DataFormatError, match=problem):
        load_scored_run(path)
    assert main(["score", "--recording", str(real), str(path)]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"pendulab: error: {path}"), captured.err
    assert re.search(problem, err[0])


@pytest.mark.parametrize("argv,match", [
    (["--protocol", "v3"], "--protocol v3 does not apply to recordings"),
    (["--controller", "lqr"], "--controller does not apply with --recording"),
    (["--t-final", "0"], "--t-final must be a positive"),
])
def test_bad_recording_options(real, capsys, argv, match):
    assert main(["score", "--recording", str(real)] + argv) == 2
    assert match in capsys.readouterr().err


def test_simulated_task_options_stay_apart(capsys):
    assert main(["score", "--robot", "acrobot"]) == 2
    assert "score needs --recording FILE..., or --controller, --out" in capsys.readouterr().err
    assert main(["score", "--robot", "acrobot", "--controller", "lqr", "--out", "x",
                 "--normalisers", "real"]) == 2
    assert "--normalisers applies only with --recording" in capsys.readouterr().err
