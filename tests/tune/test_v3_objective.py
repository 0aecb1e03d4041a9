"""The v3 objective of ``pendulab tune``: library-rti's lookup and catch settings searched on
minus the v3 board's mean score. The v3 run itself is monkeypatched here (a real one is a
minute): a score computed from the options the controller was built with checks the wiring."""

from __future__ import annotations

import inspect
import json
import pickle
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import pendulab.tune.v3 as v3
from pendulab.cli.main import main
from pendulab.control.registry import controller_record
from pendulab.errors import OptionError
from pendulab.sim import SimulationError
from pendulab.tune.v3 import V3_BOUNDS, V3_NAMES, V3Loss, rti_preset, tune_library_rti

#: The optimum of the fake score (decades of the five settings).
TARGET = np.array([0.8, 0.5, 0.9, 0.3, 0.2])


def _fake_score(options: dict, seed: int) -> float:
    """A smooth score of the options the controller was built with, a little seed noise."""
    z = np.log10([options["time_weight"], options["rho"], options["rho_out"] / options["rho"],
                  options["catch"] / options["rho"], options["catch_torque"]])
    return float(1.0 - 0.1 * np.sum((z - TARGET) ** 2) - 0.001 * seed)


@pytest.fixture
def fake_v3(monkeypatch):
    """``task_controller`` and ``run_v3`` of the loss replaced by cheap fakes; the builds."""
    built: list[dict] = []

    def build(name, robot, options, protocol):
        if options.get("rho", 1.0) > 15.0:
            raise OptionError("no such entry")
        built.append({"name": name, "robot": robot, "protocol": protocol, **options})
        return SimpleNamespace(options=dict(options))

    def run(ctrl, robot, seed, protocol):
        if ctrl.options["rho"] < 0.35:
            raise SimulationError("diverged")
        return {"score": _fake_score(ctrl.options, seed)}

    monkeypatch.setattr(v3, "task_controller", build)
    monkeypatch.setattr(v3, "run_v3", run)
    return built


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_encode_decode_round_trip_within_the_bounds(robot):
    loss = V3Loss(robot)
    preset = rti_preset(robot)
    z = loss.encode({})
    assert z.shape == (len(V3_NAMES),)
    assert np.all(V3_BOUNDS[0] <= z) and np.all(z <= V3_BOUNDS[1])  # the start is searchable
    decoded = loss.decode(z)
    for key, value in decoded.items():
        assert value == pytest.approx(float(preset[key]), rel=1e-12)
    np.testing.assert_allclose(loss.encode(decoded), z, atol=1e-12)
    # every key is a keyword of library-rti's factory: the options reach the controller
    keywords = inspect.signature(controller_record("library-rti").factory).parameters
    assert set(decoded) <= set(keywords)
    assert pickle.loads(pickle.dumps(loss)) == loss  # for the workers' processes


def test_decode_keeps_rho_out_and_catch_above_rho():
    loss = V3Loss("pendubot")
    rng = np.random.default_rng(3)
    lo, hi = V3_BOUNDS
    for z in rng.uniform(lo - 1.0, hi + 1.0, size=(200, lo.size)):
        o = loss.decode(z)
        assert o["rho_out"] >= o["rho"] and o["catch"] >= o["rho"]
    o = loss.decode([0.0, 0.3, -0.5, -2.0, 0.0])  # negative ratios: clipped to 1
    assert o["rho_out"] == o["rho"] == o["catch"]
    with pytest.raises(OptionError, match="5 entries"):
        loss.decode([0.0, 1.0])
    with pytest.raises(OptionError, match="must be >= rho"):
        loss.encode({"rho": 5.0, "rho_out": 4.0})
    with pytest.raises(OptionError, match="acrobot or the pendubot"):
        V3Loss("double")
    with pytest.raises(OptionError, match="at least one seed"):
        V3Loss("pendubot", seeds=())


def test_loss_is_minus_the_mean_v3_score_of_the_decoded_options(fake_v3):
    loss = V3Loss("pendubot", seeds=(1, 2, 3))
    z = loss.encode({}) + [0.1, -0.1, 0.2, 0.0, -0.2]
    options = loss.decode(z)
    assert loss(z) == pytest.approx(-np.mean([_fake_score(options, s) for s in (1, 2, 3)]))
    assert len(fake_v3) == 1  # one build for the seeds
    assert fake_v3[0] == {"name": "library-rti", "robot": "pendubot", "protocol": "v3",
                          **options}
    # a candidate that cannot be built, or whose run fails, gets the worst loss
    assert loss(np.r_[0.0, 1.25, 0.0, 0.0, 0.0]) == 0.0  # rho 17.8: the build raises
    assert loss(np.r_[0.0, -0.5, 0.0, 0.0, 0.0]) == 0.0  # rho 0.32: the run raises


def test_cmaes_on_the_v3_loss_improves_and_checks_held_back_seeds(fake_v3):
    loss = V3Loss("acrobot", seeds=(1, 2))
    result, best, check = tune_library_rti(loss, sigma0=0.3, budget=60, seed=1,
                                           held_back=(0, 4), progress=False)
    assert result.loss_best < result.loss0 - 0.02
    assert result.names == V3_NAMES and result.evaluations == 60
    assert best == loss.decode(result.z_best)
    assert check["tuning_mean"] == pytest.approx(-result.loss_best)
    assert check["held_back_mean"] == pytest.approx(
        np.mean([_fake_score(best, s) for s in (0, 4)]))
    again = tune_library_rti(loss, sigma0=0.3, budget=60, seed=1, held_back=(0, 4),
                             progress=False)[0]
    np.testing.assert_array_equal(again.z_best, result.z_best)  # seeded


def test_v3_objective_cli_writes_a_preset_snippet(fake_v3, tmp_path, capsys):
    out = tmp_path / "tune"
    code = main(["tune", "--controller", "library-rti", "--objective", "v3", "--robot",
                 "pendubot", "--seeds", "1", "2", "--budget", "8", "--held-back", "5",
                 "--quiet", "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    assert result["seeds"] == [1, 2] and result["check"]["held_back_seeds"] == [5]
    assert result["controller"] == "library-rti" and result["score_best"] >= result["score_start"]
    text = (out / "tuned.yml").read_text()
    assert text.startswith("# pendulab tune --controller library-rti --objective v3")
    entry = yaml.safe_load(text)["pendubot"]
    assert {"N", "max_iter", "plan_R", "horizons"} <= set(entry)  # the preset's shape
    assert {k: entry[k] for k in result["best"]} == result["best"]
    keywords = inspect.signature(controller_record("library-rti").factory).parameters
    assert set(entry) <= set(keywords)
    assert "held-back seeds 5" in capsys.readouterr().out


@pytest.mark.parametrize(("argv", "message"), [
    (["--controller", "fast-tvlqr", "--objective", "v3"], "its objectives are sim-v2"),
    (["--controller", "library-rti", "--objective", "sim-v2"], "its objectives are v3"),
    (["--controller", "library-rti"], "needs one (e.g. --objective v3)"),
    (["--controller", "pfl", "--objective", "v3"], "--objective applies to --controller"),
    (["--controller", "fast-tvlqr", "--objective", "sim-v2", "--seeds", "1"],
     "--seeds applies to --objective v3"),
    (["--controller", "library-rti", "--objective", "v3", "--floor", "0.5"],
     "apply to --objective robustness-v2"),
    (["--controller", "library-rti", "--objective", "v3", "--start", "1 2"],
     "--start needs 5 values"),
    (["--controller", "library-rti", "--objective", "v3", "--robot", "full"],
     "acrobot or the pendubot"),
])
def test_v3_option_errors_before_any_work(fake_v3, tmp_path, capsys, argv, message):
    argv = ["tune", *argv] + ([] if "--robot" in argv else ["--robot", "pendubot"])
    assert main([*argv, "--out", str(tmp_path / "x")]) == 2
    assert message in capsys.readouterr().err
    assert fake_v3 == []  # nothing built
    assert not (tmp_path / "x").exists()
