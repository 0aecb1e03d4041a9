"""``--filter-options`` on the commands with ``--filter``, ``--filter ukf``, and
``--protocol file.yml``."""

import json
import subprocess
import sys

import pytest

from pendulab.benchmark import get_protocol
from pendulab.cli.main import main

SMALL = """\
name: small
success_rule: final
eps: [0.35, 0.35, 1.0, 1.0]
run: {t_final: 0.2, dt: 0.002}
criteria:
  - {name: delay, category: delay, kind: delay, values: [0, 0.01]}
  - {name: velocity_noise, category: noise, kind: meas_noise_vel, values: [0.1],
     variants: [none, lowpass]}
"""


def _fails(argv, message):
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", *argv],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0


def test_lqr_balance_with_the_ukf_succeeds(tmp_path):
    out = tmp_path / "ukf"
    assert main(["simulate", "--params", "M2.1", "--robot", "pendubot", "--t-final", "2",
                 "--noise-pos", "0.002", "--noise-vel", "0.05", "--filter", "ukf",
                 "--filter-options", '{"R_meas": [4e-6, 4e-6, 0.0025, 0.0025]}',
                 "--no-animation", "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["success"] and result["filter"] == "ukf" and not result["compiled"]
    assert result["filter_options"] == {"R_meas": [4e-6, 4e-6, 0.0025, 0.0025]}


@pytest.mark.parametrize("text", ['{"alpha": [1, 1, 0.5, 0.5]}', "alpha: [1, 1, 0.5, 0.5]",
                                  "{alpha: 5e-1}"])
def test_filter_options_as_json_or_yaml(tmp_path, text):
    out = tmp_path / "lp"
    assert main(["simulate", "--params", "M2.1", "--robot", "pendubot", "--t-final", "0.2",
                 "--filter", "lowpass", "--filter-options", text, "--no-animation",
                 "--out", str(out)]) == 0
    assert json.loads((out / "result.json").read_text())["filter_options"]["alpha"] in (
        [1, 1, 0.5, 0.5], 0.5)


@pytest.mark.parametrize("argv,message", [
    (["simulate", "--filter", "lowpass", "--filter-options", '{"alfa": 0.5}'],
     "unknown option(s) ['alfa'] of filter 'lowpass'; known: alpha"),
    (["simulate", "--filter-options", '{"alpha": 0.5}'], "of filter 'none'; it takes none"),
    (["simulate", "--filter", "kalman", "--filter-options", "[1, 2]"],
     "--filter-options must be a mapping of option names to values"),
    (["simulate", "--filter", "kalman", "--filter-options", "{R_meas: [1"],
     "--filter-options must be a JSON or YAML mapping"),
    (["swingup", "--filter", "ukf", "--filter-options", '{"Q": 1}'],
     "unknown option(s) ['Q'] of filter 'ukf'; known: R_meas, Q_proc"),
    (["rig", "run", "--interface", "virtual", "--filter", "butterworth", "--filter-options",
      '{"cutoff": "high"}'], "bad options {'cutoff': 'high'} of filter 'butterworth'"),
])
def test_bad_filter_options_are_one_line_errors(tmp_path, argv, message):
    _fails([*argv, "--out", str(tmp_path / "o")], message)


def test_benchmark_and_study_take_a_protocol_file(tmp_path):
    path = tmp_path / "small.yml"
    path.write_text(SMALL)
    out = tmp_path / "b"
    assert main(["benchmark", "--robot", "pendubot", "--params", "M2", "--controller", "lqr",
                 "--x0", "3.0 0.15 0 0", "--protocol", str(path), "--no-figures",
                 "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["protocol_version"].startswith("small-") and len(result["tasks"]) == 5
    shipped = tmp_path / "v1.yml"
    get_protocol("v1").to_yaml(shipped)
    from pendulab.benchmark.study import study_specs

    specs = study_specs(str(shipped), ["tvlqr"], ["acrobot"], ["M1"])
    assert specs[0].protocol.version == get_protocol("v1").version


@pytest.mark.parametrize("edit,message", [
    (("kind: delay,", "kind: dealy,"), "criteria[0]: criterion 'delay': unknown criterion kind "
                                       "'dealy'; known: model, meas_noise_vel"),
    (("variants: [none, lowpass]", "variants: [none, lowpas]"), "unknown variant(s) ['lowpas']"),
    (("run:", "runs:"), "unknown key(s) ['runs']"),
])
def test_a_bad_protocol_file_stops_the_benchmark_with_one_line(tmp_path, edit, message):
    path = tmp_path / "bad.yml"
    path.write_text(SMALL.replace(*edit))
    for command in (["benchmark", "--robot", "pendubot", "--controller", "lqr"], ["study"]):
        _fails([*command, "--protocol", str(path), "--out", str(tmp_path / "o")], message)
