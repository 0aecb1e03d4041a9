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


def test_params_show(capsys):
    assert main(["params", "show", "M1", "--robot", "acrobot"]) == 0
    text = capsys.readouterr().out
    assert "tl1 = 0" in text and "design" not in text.split("\n")[0] or "M1" in text


@pytest.mark.parametrize("argv,message", [
    (["simulate", "--dt", "0", "--out", "OUT"], "dt must be a positive"),
    (["simulate", "--params", "M9", "--out", "OUT"], "unknown parameter set 'M9'"),
    (["simulate", "--control-dt", "0.0015", "--out", "OUT"], "whole multiple of dt"),
    (["simulate", "--controller", "magic", "--out", "OUT"], "unknown controller 'magic'"),
    (["params", "show", "nope.yml"], "does not exist"),
])
def test_bad_input_gives_one_line_error_and_nonzero_exit(tmp_path, argv, message):
    argv = [a.replace("OUT", str(tmp_path / "o")) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0


def test_bad_x0_is_an_argparse_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", "simulate", "--x0", "1 2",
                           "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "expected 4 numbers" in proc.stderr
