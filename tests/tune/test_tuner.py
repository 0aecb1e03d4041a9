"""CMA-ES tuning: improvement on a tiny budget, seeded reproducibility, losses, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from pendulab.cli.main import main
from pendulab.control.combinators import load_preset
from pendulab.control.pfl import pfl_preset
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate
from pendulab.tune import SPACES, SimulationLoss, cmaes, swingup_loss, tune_controller


def rosenbrock(z) -> float:
    """A picklable test loss (minimum 0 at [1, 1])."""
    return float(100.0 * (z[1] - z[0] ** 2) ** 2 + (1.0 - z[0]) ** 2)


def test_cmaes_improves_and_is_seeded():
    a = cmaes(rosenbrock, [-1.0, 1.5], 0.5, budget=60, seed=4, progress=False)
    b = cmaes(rosenbrock, [-1.0, 1.5], 0.5, budget=60, seed=4, progress=False)
    c = cmaes(rosenbrock, [-1.0, 1.5], 0.5, budget=60, seed=5, progress=False)
    assert a.loss_best < 0.5 * a.loss0 and a.evaluations == 60
    assert np.array_equal(a.z_best, b.z_best) and a.history == b.history
    assert not np.array_equal(a.z_best, c.z_best)
    assert all(x >= y for x, y in zip(a.history, a.history[1:], strict=False))


def test_cmaes_parallel_equals_serial():
    serial = cmaes(rosenbrock, [0.0, 0.0], 0.3, budget=12, seed=1, progress=False)
    pooled = cmaes(rosenbrock, [0.0, 0.0], 0.3, budget=12, seed=1, workers=2, progress=False)
    assert np.array_equal(serial.z_best, pooled.z_best)
    assert serial.history == pooled.history


def test_cmaes_bad_options():
    with pytest.raises(OptionError, match="budget"):
        cmaes(rosenbrock, [0.0, 0.0], budget=0)
    with pytest.raises(OptionError, match="sigma0"):
        cmaes(rosenbrock, [0.0, 0.0], sigma0=0.0)


def _pfl_loss(**kw) -> SimulationLoss:
    plant = load("M2", robot="acrobot", variant=1, torque_limit=5.0)
    fixed = {k: load_preset("pfl", "acrobot")[k] for k in ("Q", "R")}
    return SimulationLoss("pfl", plant, fixed=fixed, **({"t_final": 10.0} | kw))


def test_tuning_pfl_improves_the_swingup_time():
    loss = _pfl_loss()
    preset = pfl_preset("acrobot", "M2")
    start = {k: preset[k] for k in SPACES["pfl"].names}
    result = tune_controller(loss, start, budget=8, seed=2, progress=False)
    assert result.loss0 == pytest.approx(loss(SPACES["pfl"].encode(start)))
    assert result.loss_best < result.loss0 < 1.0  # the preset succeeds; tuning is faster
    assert set(result.values) == {"kp", "kd", "ke", "cut"}
    again = tune_controller(loss, start, budget=8, seed=2, progress=False)
    assert again.values == result.values


def test_perturbed_loss_is_seeded():
    a = _pfl_loss(perturbations=2, seed=3, t_final=6.0)
    z = SPACES["pfl"].encode({"kp": 1.0, "kd": 1.0, "ke": 1.0, "cut": 15.0})
    assert a(z) == a(z)
    assert a._effects()[1].perturbation is not None
    b = _pfl_loss(perturbations=2, seed=4, t_final=6.0)
    assert not np.array_equal(a._effects()[1].perturbation.t0, b._effects()[1].perturbation.t0)


def test_run_scores():
    plant = load("M2", robot="acrobot", variant=1, torque_limit=5.0)
    p = pfl_preset("acrobot", "M2")
    from pendulab.control.pfl import pfl_with_lqr

    run = simulate(plant, pfl_with_lqr(plant, p["kp"], p["kd"], p["ke"], p["cut"], Q=p["Q"],
                                       R=p["R"]), [0.1, 0, 0, 0], 10.0, 0.002)
    assert swingup_loss(run) == pytest.approx(run.stays_from() / 10.0)
    assert swingup_loss(run, "closest") < 1e-3
    assert swingup_loss(run, "final") < 1e-3
    hanging = simulate(plant, lambda t, x: np.zeros(2), [0.1, 0, 0, 0], 2.0, 0.002)
    assert swingup_loss(hanging) > 1.0 and swingup_loss(hanging, "closest") > 1.0
    with pytest.raises(OptionError, match="unknown loss"):
        swingup_loss(run, "fastest")
    with pytest.raises(OptionError, match="unknown controller family"):
        SimulationLoss("mpc", plant)


def test_cli_tune_lqr(tmp_path):
    out = tmp_path / "tuned"
    code = main(["tune", "--controller", "lqr", "--robot", "pendubot", "--params", "M1",
                 "--budget", "6", "--t-final", "2", "--seed", "1", "--quiet",
                 "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "result.json").read_text())
    assert summary["loss_best"] <= summary["loss_start"]
    assert summary["evaluations"] == 6 and set(summary["best"]) == set(SPACES["lqr"].names)
    preset = yaml.safe_load((out / "tuned.yml").read_text())
    assert len(preset["pendubot"]["Q"]) == 4
    assert main(["tune", "--controller", "lqr", "--start", "1 2", "--out", str(out)]) == 2
