import json
import subprocess
import sys

import pytest

from pendulab.cli.main import main


def test_simulate_writes_results(tmp_path):
    out = tmp_path / "run"
    code = main(["simulate", "--params", "M2.1", "--robot", "pendubot", "--t-final", "2",
                 "--noise-vel", "0.01", "--seed", "3", "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    assert result["success"] is True and len(result["final_error"]) == 4
    for name in ("trajectory.csv", "timeseries.png", "animation.gif"):
        assert (out / name).stat().st_size > 1000
    # a rerun without the animation leaves no animation of the earlier run behind
    assert main(["simulate", "--params", "M2.1", "--robot", "pendubot", "--t-final", "1",
                 "--no-animation", "--out", str(out)]) == 0
    assert not (out / "animation.gif").exists()
    assert "animation" not in json.loads((out / "result.json").read_text())["files"]


def test_simulate_compensates_the_identified_models_friction(tmp_path):
    """The default --friction-comp auto: the acrobot's two motors compensate, the LQR is
    designed on b = cf = 0 and balances the identified model; none designs on the model
    (whose Coulomb slope, 100 cf, the LQR takes for damping) and falls."""
    from pendulab.io import read_csv

    base = ["simulate", "--params", "design_C.1/model_1.0", "--robot", "acrobot",
            "--controller", "lqr", "--t-final", "3", "--no-animation"]
    assert main([*base, "--out", str(tmp_path / "auto")]) == 0
    r = json.loads((tmp_path / "auto" / "result.json").read_text())
    assert r["designed_on"] == "design_C.1/model_1.0 (b = cf = 0)" and r["success"] is True
    assert r["friction_comp"]["joints"] == ["shoulder", "elbow"]
    assert r["friction_comp"]["limit"] == [0.5, None]
    cols = read_csv(tmp_path / "auto" / "trajectory.csv")
    assert max(abs(cols["tau_fric2"])) > 0.0
    assert main([*base, "--friction-comp", "none", "--out", str(tmp_path / "none")]) == 0
    r = json.loads((tmp_path / "none" / "result.json").read_text())
    assert r["designed_on"] == "design_C.1/model_1.0" and r["friction_comp"]["joints"] == []
    assert r["success"] is False  # the LQR of the model with friction falls, uncompensated
    assert "tau_fric1" not in read_csv(tmp_path / "none" / "trajectory.csv")


def test_params_show(capsys):
    assert main(["params", "show", "M1", "--robot", "acrobot"]) == 0
    text = capsys.readouterr().out
    assert "tl1 = 0" in text and "design" not in text.split("\n")[0] or "M1" in text


def test_params_show_yaml_reads_back_exactly_with_any_yaml_reader(capsys):
    import yaml

    from pendulab import params as P

    assert main(["params", "show", "M2", "--yaml"]) == 0
    data = yaml.safe_load(capsys.readouterr().out)  # PyYAML: YAML 1.1 floats
    model = P.load("M2")
    assert data.pop("actuation") == model.robot
    assert data == {k: getattr(model, k) for k in P.FILE_KEYS}
    assert all(type(v) is float for v in data.values())


@pytest.mark.parametrize("argv,message", [
    (["simulate", "--dt", "0", "--out", "OUT"], "dt must be a positive"),
    (["simulate", "--params", "M9", "--out", "OUT"], "unknown parameter set 'M9'"),
    (["simulate", "--control-dt", "0.0015", "--out", "OUT"], "whole multiple of dt"),
    (["simulate", "--controller", "magic", "--out", "OUT"], "unknown controller 'magic'"),
    (["simulate", "--friction-comp-limit", "-1", "--out", "OUT"],
     "--friction-comp-limit must be a finite torque >= 0 N m, got -1"),
    (["params", "show", "nope.yml"], "does not exist"),
    (["simulate", "--out", "FILE/sub"], "cannot create the directory"),
    (["tune", "--out", "FILE"], "exists and is not a directory"),  # before any simulation
    (["tune", "--t-final", "0", "--out", "OUT"], "--t-final must be positive"),
    (["benchmark", "--robot", "pendubot", "--controller", "lqr", "--protocol", "v1",
      "--params", "M2", "--out", "OUT"], "--params does not apply to --protocol v1"),
    (["benchmark", "--robot", "pendubot", "--controller", "tvlqr", "--workers", "2",
      "--scheduler", "tcp://127.0.0.1:1", "--out", "OUT"], "--workers does not apply"),
    (["roa", "--solver", "scs", "--out", "OUT"], "--solver applies to --method sos only"),
])
def test_bad_input_gives_one_line_error_and_nonzero_exit(tmp_path, argv, message):
    (tmp_path / "file").write_text("not a directory")
    argv = [a.replace("OUT", str(tmp_path / "o")).replace("FILE", str(tmp_path / "file"))
            for a in argv]
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0


def test_bad_x0_is_an_argparse_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", "simulate", "--x0", "1 2",
                           "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "expected 4 numbers" in proc.stderr


def test_python_dash_m_pendulab_is_the_command():
    """``python -m pendulab`` runs the same command line (exit codes included)."""
    ok = subprocess.run([sys.executable, "-m", "pendulab", "--help"], capture_output=True,
                        text=True)
    assert ok.returncode == 0 and "leaderboard" in ok.stdout
    bad = subprocess.run([sys.executable, "-m", "pendulab", "benchmark", "--robot", "nobot"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
