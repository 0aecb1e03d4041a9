"""``pendulab rig run`` / ``rig check`` against the emulator, bad options, Ctrl-C in a
subprocess."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time

import pytest

from pendulab.cli.main import main
from pendulab.io import read_csv

pytest.importorskip("can")

RUN = ["rig", "run", "--robot", "pendubot", "--controller", "lqr", "--x0", "3.09 0.05 0 0",
       "--brake-time", "0.05", "--watchdog", "0.5", "--max-overruns", "1000"]


def test_rig_check_reports_both_motors(capsys):
    assert main(["rig", "check", "--x0", "0.2 -0.1 0 0"]) == 0
    out = capsys.readouterr().out
    assert "joint 1: motor 1 (AK80-6-V2, sign +1): q = " in out
    q = [float(v) for v in re.findall(r"\bq = ([+-][0-9.]+) rad", out)]
    assert q == pytest.approx([0.2, -0.1], abs=0.01)  # the emulator's pose, falling slowly
    assert "joint 2: motor 2" in out and "error 0 (none)" in out
    assert "disable confirmed: [True, True]" in out


def test_rig_run_writes_the_experiment(tmp_path, capsys):
    assert main(RUN + ["--t-final", "0.3", "--rate", "250", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("running lqr at 250 Hz") and "completed: t_final reached" in out
    assert "motors disabled" in out
    for name in ("experiment.csv", "brake.csv", "timing.csv", "result.json",
                 "timeseries.png"):
        assert (tmp_path / name).is_file(), name
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["completed_safely"] and summary["metadata"]["command"] == "rig run"
    assert summary["metadata"]["rig"]["motors"][1]["firmware"] == "AK80-6-V2"
    assert len(read_csv(tmp_path / "experiment.csv")["time"]) == summary["cycles"]


def test_rig_run_filters_the_readings(tmp_path, capsys):
    assert main(RUN + ["--t-final", "0.3", "--rate", "250", "--filter", "kalman", "--no-plot",
                       "--out", str(tmp_path)]) == 0
    assert "completed: t_final reached" in capsys.readouterr().out
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["completed_safely"] and summary["metadata"]["filter"] == "kalman"
    assert summary["metadata"]["controller"]["type"] == "Filtered"
    assert summary["metadata"]["controller"]["details"]["filter"] == "kalman"


def test_rig_run_estimates_the_balance(tmp_path, capsys):
    # lqr's record has no rig estimator: --estimator kalman asks for one
    assert main(RUN + ["--t-final", "0.3", "--rate", "250", "--estimator", "kalman",
                       "--no-plot", "--out", str(tmp_path)]) == 0
    meta = json.loads((tmp_path / "result.json").read_text())["metadata"]
    assert meta["estimator"] == "kalman" and meta["controller"]["type"] == "UprightEstimator"
    details = meta["controller"]["details"]
    assert details["dt"] == pytest.approx(0.004) and details["switch_time"] == 0.0
    assert meta["rig_settings"] == {"estimator": "none", "options": {}, "estimator_options": {}}
    capsys.readouterr()
    assert main(RUN + ["--t-final", "0.2", "--estimator", "kalman", "--filter", "lowpass",
                       "--out", str(tmp_path / "x")]) == 2
    assert "--estimator kalman and --filter lowpass both filter" in capsys.readouterr().err


def test_rig_run_applies_the_controller_rig_settings(tmp_path):
    from pendulab.control.registry import controller_record

    rig = controller_record("pfl").rig
    assert main(["rig", "run", "--robot", "pendubot", "--controller", "pfl", "--t-final", "0.2",
                 "--brake-time", "0.02", "--no-plot", "--controller-options", '{"kp": 50}',
                 "--out", str(tmp_path)]) == 0
    meta = json.loads((tmp_path / "result.json").read_text())["metadata"]
    assert meta["estimator"] == "kalman" and meta["controller"]["type"] == "UprightEstimator"
    assert meta["controller"]["details"]["Q_proc"] == list(
        rig.estimator_options_for("pendubot")["Q_proc"])
    assert meta["rig_options"] == rig.options_for("pendubot")  # under the user's options:
    assert meta["controller_options"] == {"kp": 50}
    assert main(["rig", "run", "--robot", "pendubot", "--controller", "pfl", "--t-final", "0.1",
                 "--brake-time", "0.02", "--no-plot", "--filter", "lowpass",
                 "--out", str(tmp_path / "f")]) == 0  # a filter replaces the estimate
    meta = json.loads((tmp_path / "f" / "result.json").read_text())["metadata"]
    assert meta["estimator"] == "none" and meta["controller"]["type"] == "Filtered"


@pytest.mark.parametrize("extra,match", [
    (["--motor-ids", "1", "1"], "different CAN ids, got 1 twice"),
    (["--firmware", "AK80-9"], "unknown motor firmware 'AK80-9'"),
    (["--position-limit", "13", "1"], "joint 1 position limit 13 rad is beyond the motor's"),
    (["--zero-offset", "0", "12", "--position-limit", "1", "1"],
     "joint 2 position limit 1 rad is beyond the motor's range \\+-0.5 rad"),
    (["--rate", "2000"], "100..1000 Hz"),
    (["--controller", "nope"], "unknown controller 'nope'"),
])
def test_bad_configuration_is_refused(tmp_path, capsys, extra, match):
    assert main(RUN + ["--t-final", "0.2", "--out", str(tmp_path)] + extra) == 2
    err = capsys.readouterr().err
    assert re.search(match, err), err
    assert not (tmp_path / "experiment.csv").exists()


def test_a_fully_actuated_controller_needs_the_passive_motor(tmp_path, capsys):
    # tvlqr-community's acrobot rig settings design with both joints driven (their [0.5, 5])
    assert main(["rig", "run", "--robot", "acrobot", "--controller", "tvlqr-community",
                 "--friction-comp", "elbow", "--t-final", "0.2", "--out", str(tmp_path)]) == 2
    assert "joint 1, passive on the acrobot, is not compensated" in capsys.readouterr().err
    assert not (tmp_path / "experiment.csv").exists()


REAL_RUN = "experiments/acrobot_real_hardware_v2/experiment01.csv"


@pytest.mark.slow
def test_the_virtual_rig_rehearses_the_real_acrobot_run(shared_data, tmp_path, capsys):
    """Issue 18 item 7: the default virtual rig with tvlqr-community's rig settings gives
    the real run's swing-up time within 0.3 s, its v2 score within 0.05, the balance within
    0.1 rad and the balancing torque's std within 3x; the shoulder motor carries the
    controller's torque within 0.5 N m."""
    assert main(["rig", "run", "--robot", "acrobot", "--controller", "tvlqr-community",
                 "--no-plot", "--compare", str(shared_data / REAL_RUN),
                 "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    comparison = json.loads((tmp_path / "comparison.json").read_text())
    run, real = comparison["run"], comparison["recording"]
    assert abs(run["swingup_time"] - real["swingup_time"]) < 0.3
    assert abs(run["score_v2"] - real["score_v2"]) < 0.05
    assert run["final_error_last_2s"] < 0.1
    assert run["torque_std_balancing"] < 3 * real["torque_std_balancing"]
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["success"] and summary["metadata"]["drives_passive_joint"]
    tau = read_csv(tmp_path / "experiment.csv")
    assert 0.1 < max(abs(tau["tau1"])) <= 0.5 + 1e-12


@pytest.mark.parametrize("signame,code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_signal_stops_the_command_cleanly(tmp_path, signame, code):
    proc = subprocess.Popen([sys.executable, "-m", "pendulab.cli.main"] + RUN +
                            ["--t-final", "60", "--no-plot", "--out", str(tmp_path)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()  # printed once the motors are enabled
        assert line.startswith("running lqr"), line + proc.stderr.read()
        time.sleep(0.3)
        proc.send_signal(getattr(signal, signame))
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, out + err
    assert f"{signame}: interrupted by {signame}" in out
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["stop_reason"] == signame and summary["disabled"]
    assert summary["brake_cycles"] > 0
    rows = read_csv(tmp_path / "experiment.csv")["time"]
    assert len(rows) == summary["cycles"] > 10 and rows[-1] < 30


def test_library_rti_swings_up_on_the_virtual_rig(tmp_path):
    """library-rti's rig settings (issue 20): from the noisy hanging reading it flies
    fast-tvlqr's nominal and balances behind the estimate (with the simulation's rest
    tolerance the first reading looked up a library plan and hit the velocity stop at
    0.48 s). A small library keeps the build short; the rest plan is the shipped one."""
    from pendulab.control.registry import controller_record

    small = '{"grid": 3, "stride": 3, "min_left": 0.0, "upright_speeds": []}'
    assert main(["rig", "run", "--interface", "virtual", "--robot", "pendubot",
                 "--controller", "library-rti", "--controller-options", small,
                 "--t-final", "2.0", "--brake-time", "0.02", "--no-plot",
                 "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "result.json").read_text())
    meta = summary["metadata"]
    assert meta["estimator"] == "kalman" and meta["controller"]["type"] == "UprightEstimator"
    tolerance = controller_record("library-rti").rig.options_for("pendubot")["rest_tolerance"]
    assert meta["rig_options"] == {"rest_tolerance": list(tolerance)}
    assert summary["success"] and summary["swingup_time"] < 1.5
