"""The Gymnasium environments: conformance (check_env), seeding, task settings, reward."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import pendulab.gym  # noqa: E402,F401  (registers the ids)
from pendulab.control import LQRController  # noqa: E402
from pendulab.dynamics.angles import UPRIGHT  # noqa: E402
from pendulab.errors import OptionError, PendulabError  # noqa: E402
from pendulab.gym import ENV_IDS, DoublePendulumEnv  # noqa: E402


@pytest.mark.parametrize("observation", ["sincos", "wrapped", "realaigym", "realaigym-sincos"])
@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_passes(env_id, observation):
    env = gym.make(env_id, observation=observation)
    with warnings.catch_warnings():
        # gymnasium recommends normalised actions; ours are torques in N m (documented)
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(env.unwrapped, skip_render_check=True)


def test_task_settings_and_seeded_reset():
    env = gym.make("pendulab/Acrobot-v0").unwrapped
    assert env.dt == 0.002 and env.n_steps == 5000 and env.t_final == 10.0
    assert env.action_space.shape == (1,) and env.action_space.high[0] == np.float32(6.0)
    assert env.params.robot == "acrobot" and env.params.tl1 == 0.0
    o1, i1 = env.reset(seed=3)
    o2, i2 = env.reset(seed=3)
    o3, _ = env.reset(seed=4)
    assert np.array_equal(o1, o2) and not np.array_equal(o1, o3)
    assert np.all(np.abs(i1["state"]) <= 0.01)


def test_episode_is_truncated_at_t_final():
    env = DoublePendulumEnv("pendubot", t_final=0.02)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1))[2:4] for _ in range(10)]
    assert flags[-1] == (False, True) and not any(f[1] for f in flags[:-1])
    assert env.step(np.array([100.0]))[4]["time"] == pytest.approx(0.022)  # clipped action


def test_reward_and_lqr_balances_through_the_env():
    env = DoublePendulumEnv("pendubot", observation="wrapped", t_final=2.0)
    lqr = LQRController(env.params, Q=[10, 10, 1, 1], R=1.0, torque_limit=6.0)
    obs, info = env.reset(options={"state": UPRIGHT + [0.05, -0.05, 0.0, 0.0]})
    np.testing.assert_allclose(obs, [0.05, -0.05, 0, 0], atol=1e-6)
    total, done = 0.0, False
    while not done:
        action = lqr(info["time"], info["state"])[:1]
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    assert info["up"] and np.all(np.abs(obs) < 1e-2)
    assert total == pytest.approx(env.up_bonus * 2.0, rel=0.01)  # near the bonus rate
    env.reset(options={"state": UPRIGHT})
    assert env.step(np.zeros(1))[1] == pytest.approx(env.dt * env.up_bonus, abs=1e-9)


def test_make_by_module_path_and_bad_options():
    env = gym.make("pendulab.gym:pendulab/Pendubot-v0")
    assert env.unwrapped.params.robot == "pendubot"
    with pytest.raises(OptionError, match="observation"):
        DoublePendulumEnv(observation="pixels")
    with pytest.raises(OptionError, match="unknown render_mode 'pixels'"):
        DoublePendulumEnv(render_mode="pixels")
    with pytest.raises(OptionError, match="unknown action convention"):
        DoublePendulumEnv(action="scaled")
    with pytest.raises(OptionError, match="max_velocity"):
        DoublePendulumEnv(max_velocity=0.0)
    env = DoublePendulumEnv("full")
    assert env.action_space.shape == (2,)
    with pytest.raises(OptionError, match="action must have shape"):
        env.step(np.zeros(3))


@pytest.mark.parametrize("kwargs,match", [
    ({"Q": np.eye(4) * -1.0}, "positive semi-definite"),
    ({"Q": np.ones(3)}, "Q must be a scalar"),
    ({"R": -0.1}, "R >= 0"),
    ({"torque_limit": 0.0}, "torque_limit > 0"),
    ({"t_final": np.inf}, "finite t_final"),
])
def test_bad_weights_and_limits_are_refused(kwargs, match):
    with pytest.raises(PendulabError, match=match):
        DoublePendulumEnv(**kwargs)


def test_weights_as_matrix_or_scalar_give_the_diagonal_reward():
    rewards = []
    for Q in ((2.0, 2.0, 2.0, 2.0), 2.0 * np.eye(4), 2.0):
        env = DoublePendulumEnv(Q=Q)
        env.reset(options={"state": [0.3, -0.2, 0.1, 0.4]})
        rewards.append(env.step(np.array([0.5]))[1])
    assert rewards[0] == rewards[1] == rewards[2] and rewards[0] < 0


def test_non_finite_start_state_or_action_is_refused():
    env = DoublePendulumEnv()
    with pytest.raises(OptionError, match="4 finite numbers"):
        env.reset(options={"state": [np.nan, 0, 0, 0]})
    with pytest.raises(OptionError, match="4 finite numbers"):
        env.reset(options={"state": [0, 0, 0]})
    env.reset(seed=0)
    before = env.state.copy()
    with pytest.raises(OptionError, match="finite"):
        env.step(np.array([np.nan]))
    np.testing.assert_array_equal(env.state, before)  # the refused step changed nothing
