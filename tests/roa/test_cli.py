import json
import subprocess
import sys

import pytest

from pendulab.cli.main import main
from pendulab.roa import ROAEstimate


def test_roa_najafi_writes_result_and_slices(tmp_path, capsys):
    out = tmp_path / "roa"
    code = main(["roa", "--params", "M2.1", "--robot", "acrobot", "--method", "najafi",
                 "--n-samples", "20000", "--n-verify", "40", "--seed", "2", "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    assert result["rho"] > 0 and result["volume"] > 0 and result["status"] == "verified"
    assert result["estimate"]["verification"]["n_samples"] == 40
    assert ROAEstimate.from_dict(result["estimate"]).rho == result["rho"]
    assert (out / "slices.png").stat().st_size > 10_000
    assert "boundary runs converge" in capsys.readouterr().out


def test_roa_sos_reports_solver_and_verification(tmp_path):
    pytest.importorskip("pydrake")
    out = tmp_path / "sos"
    assert main(["roa", "--params", "M1.1", "--robot", "pendubot", "--method", "sos",
                 "--solver", "csdp", "--n-verify", "40", "--no-plot", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    est = result["estimate"]
    assert est["solver"] == "csdp" and est["info"]["form"] == "saturation"
    assert est["verification"]["fraction"] == 1.0 and result["status"] == "verified"
    assert not (out / "slices.png").exists()


@pytest.mark.parametrize("argv,message", [
    (["roa", "--method", "sos", "--n-samples", "5", "--out", "OUT"], "does not apply"),
    (["roa", "--params", "M1.1", "--robot", "full", "--t-final", "-1", "--out", "OUT"],
     "t_final must be positive (a finite number of seconds)"),
])
def test_bad_roa_options_give_one_line_errors(tmp_path, argv, message):
    argv = [a.replace("OUT", str(tmp_path / "o")) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
