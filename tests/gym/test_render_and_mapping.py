"""Render modes (check_env), the observation and action conventions against independent
formulas (the community's normalize_state / unscale_action written out in numpy), and the
plain environment's step against the integrator."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import pendulab.gym  # noqa: E402,F401  (registers the ids)
from pendulab.dynamics.integrators import step  # noqa: E402
from pendulab.errors import OptionError, ShapeError  # noqa: E402
from pendulab.gym import DoublePendulumEnv, EnvMapping  # noqa: E402
from pendulab.params import load  # noqa: E402

STATES = np.random.default_rng(5).uniform([-9, -9, -60, -60], [9, 9, 60, 60], (200, 4))


@pytest.mark.parametrize("mode", ["rgb_array", "human"])
def test_check_env_with_render_modes(mode):
    env = gym.make("pendulab/Pendubot-v0", render_mode=mode, render_size=(120, 100)).unwrapped
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(env)
    env.reset(seed=0)
    out = env.render()
    if mode == "rgb_array":
        assert out.shape == (100, 120, 3) and out.dtype == np.uint8
    else:
        assert out is None
    env.close()


def test_rgb_frames_follow_the_state():
    env = DoublePendulumEnv("acrobot", render_mode="rgb_array", render_size=(96, 96))
    env.reset(options={"state": [0.0, 0.0, 0.0, 0.0]})
    down = env.render()
    env.reset(options={"state": [np.pi, 0.0, 0.0, 0.0]})
    up = env.render()
    assert down.shape == up.shape == (96, 96, 3)
    # the links are coloured: the hanging picture has them in the lower half, the upright
    # in the upper half
    coloured = lambda f: np.abs(f.astype(int) - f.mean(axis=2, keepdims=True)).sum(axis=2) > 60  # noqa: E731
    assert coloured(down)[60:].sum() > 5 * coloured(down)[:36].sum()
    assert coloured(up)[:36].sum() > 5 * coloured(up)[60:].sum()


def _community(x, rep, vmax):
    """Their gym environment's normalize_state (representations 2 and 3), in numpy."""
    v = np.clip(x[..., 2:], -vmax, vmax) / vmax
    if rep == 2:
        ang = (np.mod(x[..., :2], 2 * np.pi) - np.pi) / np.pi
        return np.concatenate([ang, v], axis=-1)
    trig = np.stack([np.cos(x[..., 0]), np.sin(x[..., 0]), np.cos(x[..., 1]),
                     np.sin(x[..., 1])], axis=-1)
    return np.concatenate([trig, v], axis=-1)


@pytest.mark.parametrize("kind,reference", [
    ("realaigym", lambda x: _community(x, 2, 20.0)),
    ("realaigym-sincos", lambda x: _community(x, 3, 20.0)),
    ("sincos", lambda x: np.concatenate([np.stack([np.cos(x[..., 0]), np.sin(x[..., 0]),
                                                   np.cos(x[..., 1]), np.sin(x[..., 1])], -1),
                                         np.clip(x[..., 2:], -40, 40)], -1)),
    ("wrapped", lambda x: np.concatenate([np.angle(np.exp(1j * (x[..., :2] - [np.pi, 0]))),
                                          np.clip(x[..., 2:], -40, 40)], -1)),
])
def test_observations_match_independent_formulas_and_the_env(kind, reference):
    params = load("design_C.1/model_1.1").with_robot("pendubot", torque_limit=6.0)
    mapping = EnvMapping(params, kind)
    got = np.array([mapping.observe(x) for x in STATES])
    np.testing.assert_allclose(got, reference(STATES).astype(np.float32), atol=2e-6)
    env = DoublePendulumEnv("pendubot", observation=kind)
    for x in STATES[:20]:
        obs, _ = env.reset(options={"state": x})
        np.testing.assert_array_equal(obs, mapping.observe(x))
        assert env.observation_space.contains(obs)


def test_normalized_actions_are_the_community_scaling():
    env = DoublePendulumEnv("acrobot", action="normalized", torque_limit=5.0)
    assert env.action_space.high.tolist() == [1.0]
    np.testing.assert_array_equal(env.mapping.torque([0.3]), [0.0, 1.5])
    np.testing.assert_array_equal(env.mapping.torque([-2.0]), [0.0, -5.0])  # clipped
    x0 = [0.2, -0.1, 0.5, 0.3]
    env.reset(options={"state": x0})
    env.step(np.array([0.3], dtype=np.float32))
    torque_env = DoublePendulumEnv("acrobot", torque_limit=5.0)
    torque_env.reset(options={"state": x0})
    torque_env.step(np.array([float(np.float32(0.3)) * 5.0]))
    np.testing.assert_array_equal(env.state, torque_env.state)


def test_plain_step_is_the_rk4_integrator_bitwise():
    env = DoublePendulumEnv("full")
    x = np.array([0.3, -0.4, 1.0, -2.0])
    env.reset(options={"state": x})
    u = np.array([1.25, -0.5])
    env.step(u)
    np.testing.assert_array_equal(env.state, step("rk4", env.params.as_array(), x, u, env.dt))


def test_mapping_refuses_bad_input():
    params = load("design_C.1/model_1.1").with_robot("acrobot", torque_limit=6.0)
    m = EnvMapping(params)
    with pytest.raises(ShapeError, match="shape"):
        m.observe([0.0, 0.0, 0.0])
    with pytest.raises(OptionError, match="action must have shape"):
        m.torque([1.0, 2.0])
    with pytest.raises(OptionError, match="finite torque limits"):
        EnvMapping(params.with_robot("acrobot", torque_limit=0.0))
