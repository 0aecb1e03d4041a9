"""A policy (obs -> action) as a pendulab controller: the env's own observation mapping, an
LQR written as a policy balancing in closed loop, and the plug-in route through simulate,
benchmark, score and rig run (and a saved Stable-Baselines3 model through sb3_policy)."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from pendulab.cli.main import main  # noqa: E402
from pendulab.control import LQRController  # noqa: E402
from pendulab.dynamics.angles import UPRIGHT  # noqa: E402
from pendulab.errors import ControllerError, OptionError  # noqa: E402
from pendulab.gym import (  # noqa: E402
    DoublePendulumEnv,
    DoublePendulumVectorEnv,
    PolicyController,
)
from pendulab.params import load  # noqa: E402
from pendulab.sim import simulate  # noqa: E402

PENDUBOT = load("design_C.1/model_1.1").with_robot("pendubot", torque_limit=6.0)


def lqr_policy(params, normalized=False):
    """The LQR law of the active joint as a function of the ``wrapped`` observation."""
    lqr = LQRController(params, Q=[10, 10, 1, 1], R=1.0, torque_limit=6.0)
    k = lqr.K[params.active_joints[0]]
    scale = 6.0 if normalized else 1.0

    def policy(obs):
        return np.array([-k @ np.asarray(obs, dtype=np.float64)]) / scale

    return policy, lqr


@pytest.mark.parametrize("kind", ["sincos", "wrapped", "realaigym", "realaigym-sincos"])
def test_adapter_observes_like_the_env(kind):
    env = DoublePendulumEnv("pendubot", observation=kind, action="normalized")
    ctrl = PolicyController.from_env(lambda obs: np.zeros(1), env)
    assert ctrl.mapping == env.mapping
    for x in np.random.default_rng(1).uniform(-7, 7, (30, 4)):
        obs, _ = env.reset(options={"state": x})
        np.testing.assert_array_equal(ctrl.observe(x), obs)
    vec = DoublePendulumVectorEnv(3, "pendubot", observation=kind)
    assert PolicyController.from_env(lambda o: [0.0], vec).mapping == vec.mapping


@pytest.mark.parametrize("normalized", [False, True])
def test_lqr_as_a_policy_balances_and_matches_the_lqr(normalized):
    policy, lqr = lqr_policy(PENDUBOT, normalized)
    ctrl = PolicyController(policy, PENDUBOT, observation="wrapped",
                            action="normalized" if normalized else "torque")
    x0 = UPRIGHT + [0.08, -0.08, 0.0, 0.0]
    res = simulate(PENDUBOT, ctrl, x0, 3.0, 0.002)
    assert np.all(np.abs(res.x[-1] - UPRIGHT) < 1e-3)  # balanced
    ref = simulate(PENDUBOT, lqr, x0, 3.0, 0.002)
    np.testing.assert_allclose(res.u, ref.u, atol=1e-4)  # float32 observations
    zero = simulate(PENDUBOT, PolicyController(lambda o: [0.0], PENDUBOT), x0, 3.0, 0.002)
    assert np.max(np.abs(zero.x[-1, :2] - UPRIGHT[:2])) > 1.0  # it falls without the policy


def test_predict_objects_are_called_deterministically():
    calls = []

    class Model:
        def predict(self, obs, deterministic=False):
            calls.append(deterministic)
            return np.array([0.5]), None

    ctrl = PolicyController(Model(), PENDUBOT, action="normalized")
    np.testing.assert_array_equal(ctrl(0.0, np.zeros(4)), [3.0, 0.0])
    assert calls == [True]


def test_bad_policies_are_one_clear_error():
    with pytest.raises(OptionError, match="policy must be callable"):
        PolicyController(42, PENDUBOT)
    with pytest.raises(OptionError, match="action must have shape"):
        PolicyController(lambda obs: [1.0, 2.0], PENDUBOT)(0.0, np.zeros(4))

    def broken(obs):
        raise RuntimeError("no weights")

    with pytest.raises(ControllerError, match="the policy raised RuntimeError: no weights"):
        PolicyController(broken, PENDUBOT)(0.0, np.zeros(4))
    with pytest.raises(OptionError, match="not a pendulab environment"):
        PolicyController.from_env(lambda o: o, object())


PLUGIN = textwrap.dedent('''
    """An LQR written as an observation -> action policy, served as a plug-in."""
    import numpy as np
    from pendulab.control import ControllerRecord, LQRController, RunSettings
    from pendulab.gym import PolicyController


    def make(params, gain=1.0):
        k = LQRController(params, Q=[10, 10, 1, 1], R=1.0).K[params.active_joints[0]]
        return PolicyController(lambda obs: [-gain * k @ obs], params, observation="wrapped")


    RECORD = ControllerRecord("lqr-policy", make, x0=(3.06, 0.08, 0.0, 0.0),
                              timing=RunSettings(1.0, 0.002))
''')


@pytest.fixture
def plugin(tmp_path):
    path = tmp_path / "policy_plugin.py"
    path.write_text(PLUGIN)
    return path


def test_policy_plugin_in_simulate_score_check_and_rig_run(plugin, tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--robot", "pendubot", "--params", "design_C.1/model_1.1",
                 "--controller", f"{plugin}:RECORD", "--t-final", "2", "--dt", "0.002",
                 "--no-animation", "--out", str(out)]) == 0
    final = json.loads((out / "result.json").read_text())
    assert final["x0"] == [3.06, 0.08, 0.0, 0.0]
    x_end = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)[-1]
    assert np.all(np.abs(x_end[1:3] - [np.pi, 0.0]) < 1e-2)  # balanced (time, q1, q2, ...)
    assert main(["score", "--robot", "pendubot", "--controller", f"{plugin}:make",
                 "--out", str(tmp_path / "score")]) == 0
    assert "v2 score of" in capsys.readouterr().out  # an LQR cannot swing up: score 0
    assert main(["check-controller", f"{plugin}:make", "--robot", "pendubot"]) == 0
    assert "passes the controller contract" in capsys.readouterr().out
    pytest.importorskip("can")
    assert main(["rig", "run", "--robot", "pendubot", "--controller", f"{plugin}:make",
                 "--x0", "3.09 0.05 0 0", "--t-final", "0.3", "--rate", "250",
                 "--brake-time", "0.05", "--watchdog", "0.5", "--max-overruns", "1000",
                 "--no-plot", "--out", str(tmp_path / "rig")]) == 0
    assert "completed: t_final reached" in capsys.readouterr().out


def test_policy_plugin_in_benchmark(plugin, tmp_path, monkeypatch, capsys):
    from pendulab.cli import benchmark as benchmark_cli
    from tests.cli.test_plugins import tiny_protocol  # the paper protocol cut to 5 tasks

    monkeypatch.setattr(benchmark_cli, "load_protocol", lambda name: tiny_protocol())
    out = tmp_path / "bench"
    assert main(["benchmark", "--robot", "pendubot", "--controller", f"{plugin}:RECORD",
                 "--workers", "1", "--no-figures", "--out", str(out)]) == 0
    rows = [json.loads(line) for line in (out / "tasks.jsonl").read_text().splitlines()]
    tasks = [r for r in rows[1:] if "index" in r]
    assert len(tasks) == 5 and all(t["error"] is None for t in tasks)
    assert any(t["success"] for t in tasks)  # the nominal-model task balances


def test_sb3_model_through_the_module_spec(tmp_path):
    sb3 = pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")
    from pendulab.gym.sb3 import SB3VecEnv

    venv = SB3VecEnv(DoublePendulumVectorEnv(2, "pendubot", observation="realaigym-sincos",
                                             action="normalized"))
    model = sb3.SAC("MlpPolicy", venv, learning_starts=10, seed=0, device="cpu",
                    policy_kwargs={"net_arch": [8]})
    model.learn(40)
    path = tmp_path / "sac.zip"
    model.save(path)
    from pendulab.control import make_controller

    ctrl = make_controller("pendulab.gym.policy:sb3_policy", PENDUBOT, path=str(path),
                           observation="realaigym-sincos")
    x = np.array([0.4, -0.3, 1.0, 2.0])
    want = model.predict(ctrl.observe(x), deterministic=True)[0] * 6.0
    np.testing.assert_allclose(ctrl(0.0, x), [want[0], 0.0], rtol=1e-6)
    with pytest.raises(OptionError, match="path of a saved model"):
        make_controller("pendulab.gym.policy:sb3_policy", PENDUBOT, path="nope.zip")
