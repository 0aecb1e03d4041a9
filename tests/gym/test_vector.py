"""The vector environment against N plain environments in Gymnasium's SyncVectorEnv:
step-by-step agreement, NEXT_STEP autoreset, seeding, bad options."""

from __future__ import annotations

import os
import subprocess
import sys

import numba
import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

import pendulab.gym  # noqa: E402,F401
from pendulab.errors import OptionError  # noqa: E402
from pendulab.gym import DoublePendulumEnv, DoublePendulumVectorEnv  # noqa: E402


def _pair(n, parallel_from=256, num_threads=None, **kw):
    vec = DoublePendulumVectorEnv(n, parallel_from=parallel_from, num_threads=num_threads, **kw)
    sync = SyncVectorEnv([lambda: DoublePendulumEnv(**kw) for _ in range(n)],
                         autoreset_mode=AutoresetMode.NEXT_STEP)
    return vec, sync


@pytest.mark.parametrize("parallel_from,num_threads", [(1, None), (1, 2), (256, None)])
@pytest.mark.parametrize("kw", [
    {"robot": "pendubot"},
    {"robot": "acrobot", "observation": "realaigym", "action": "normalized"},
    {"robot": "full", "observation": "wrapped", "Q": np.eye(4) + 0.1},
])
def test_vector_agrees_with_sync_vector_env_across_autoresets(kw, parallel_from, num_threads):
    n, steps = 5, 40  # threaded: blocks of 2 and 3 copies
    kw = {**kw, "t_final": 0.03}  # 15 steps: two autoresets inside the run
    vec, sync = _pair(n, parallel_from, num_threads, **kw)
    assert vec.num_threads == (1 if parallel_from > n else num_threads or numba.get_num_threads())
    assert vec.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    ov, iv = vec.reset(seed=7)
    os_, is_ = sync.reset(seed=7)
    np.testing.assert_array_equal(ov, os_)
    np.testing.assert_array_equal(iv["state"], is_["state"])
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(steps):
        a = rng.uniform(-1.5, 1.5, vec.action_space.shape).astype(np.float32)
        out_v, out_s = vec.step(a), sync.step(a)
        for x, y in zip(out_v[:4], out_s[:4]):
            np.testing.assert_array_equal(x, y)
        for key in ("state", "time", "up"):
            np.testing.assert_array_equal(out_v[4][key], out_s[4][key])
        resets += int(np.sum(out_v[4]["time"] == 0.0))
    assert resets == 2 * n  # every copy was autoreset twice, in step with the plain envs


@pytest.mark.parametrize("parallel_from", [1, 256])
def test_a_state_set_by_the_caller_is_stepped_as_set(parallel_from):
    """The kernel reuses the last observation's sines only while the angles are unchanged
    (a state written through ``states``, even 0.0 turned -0.0, is stepped from itself)."""
    start = np.array([[0.0, 0.0, 0.0, 0.0], [0.3, -0.2, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    new = np.array([[-0.0, 0.0, 0.0, 0.0], [0.3, -0.2 + 1e-9, 1.0, 0.0], [0.0, -0.0, 0.0, 0.0]])
    a = np.array([[0.0], [2.0], [0.0]])
    vec = DoublePendulumVectorEnv(3, "pendubot", parallel_from=parallel_from)
    vec.reset(seed=0, options={"state": start})
    vec.states[:] = new
    fresh = DoublePendulumVectorEnv(3, "pendubot", parallel_from=parallel_from)
    fresh.reset(seed=0, options={"state": new})
    for x, y in zip(vec.step(a)[:2] + (vec.states,), fresh.step(a)[:2] + (fresh.states,)):
        assert x.tobytes() == y.tobytes()  # bit for bit, signs of zero included


def test_threaded_step_is_the_serial_step_under_the_workqueue_layer(tmp_path):
    """numba's own thread pool (no OpenMP, no TBB) and its cache give the serial results."""
    code = ("import numpy as np, numba; from pendulab.gym import DoublePendulumVectorEnv as V\n"
            "out = []\n"
            "for pf in (1, 10**6):\n"
            "    v = V(300, 'pendubot', parallel_from=pf); v.reset(seed=1)\n"
            "    a = np.random.default_rng(0).uniform(-6, 6, (30, 300, 1))\n"
            "    out.append(b''.join(v.step(x)[0].tobytes() for x in a))\n"
            "assert numba.threading_layer() == 'workqueue', numba.threading_layer()\n"
            "assert out[0] == out[1]\n")
    env = dict(os.environ, NUMBA_THREADING_LAYER="workqueue", NUMBA_NUM_THREADS="2")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr[-2000:]


def test_bad_num_threads_is_one_clear_error():
    for bad in (0, numba.config.NUMBA_NUM_THREADS + 1, 1.5, True):
        with pytest.raises(OptionError, match="num_threads must be an integer from 1"):
            DoublePendulumVectorEnv(2, num_threads=bad)
    assert DoublePendulumVectorEnv(300, parallel_from=1, num_threads=1).num_threads == 1


def test_autoreset_step_ignores_the_action_and_gives_zero_reward():
    vec = DoublePendulumVectorEnv(2, "pendubot", t_final=0.004)  # 2 steps
    vec.reset(seed=0)
    vec.step(np.zeros((2, 1)))
    _, _, term, trunc, _ = vec.step(np.zeros((2, 1)))
    assert trunc.all() and not term.any()
    obs, rew, term, trunc, info = vec.step(np.full((2, 1), 6.0))  # the reset step
    assert np.all(rew == 0) and not trunc.any() and np.all(info["time"] == 0)
    assert np.all(np.abs(info["state"]) <= 0.01)  # a new start, not a driven state
    fresh = DoublePendulumVectorEnv(2, "pendubot").reset(seed=0)[0]
    assert not np.array_equal(obs, fresh)  # drawn from the continued generators


def test_seeding_is_reproducible_and_per_copy():
    a = DoublePendulumVectorEnv(3, "acrobot").reset(seed=11)[1]["state"]
    b = DoublePendulumVectorEnv(3, "acrobot").reset(seed=11)[1]["state"]
    c = DoublePendulumVectorEnv(3, "acrobot").reset(seed=[11, 12, 13])[1]["state"]
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)  # int seed s means s + i for copy i
    assert len({tuple(r) for r in a}) == 3
    single = DoublePendulumEnv("acrobot").reset(seed=12)[1]["state"]
    np.testing.assert_array_equal(a[1], single)


def test_reset_mask_and_start_state_options():
    vec = DoublePendulumVectorEnv(3, "pendubot")
    vec.reset(seed=0)
    vec.step(np.ones((3, 1)))
    before = vec.states.copy()
    obs, info = vec.reset(options={"reset_mask": np.array([False, True, False]),
                                   "state": [np.pi, 0, 0, 0]})
    np.testing.assert_array_equal(info["state"][[0, 2]], before[[0, 2]])
    np.testing.assert_array_equal(info["state"][1], [np.pi, 0, 0, 0])
    assert info["time"].tolist() == [0.002, 0.0, 0.002]


def test_make_vec_uses_the_compiled_vector_env():
    env = gym.make_vec("pendulab/Pendubot-v0", num_envs=3,
                       vectorization_mode="vector_entry_point")
    assert isinstance(env.unwrapped, DoublePendulumVectorEnv) and env.num_envs == 3
    assert env.unwrapped.params.robot == "pendubot"


@pytest.mark.parametrize("kwargs,match", [
    ({"num_envs": 0}, "num_envs must be an integer >= 1"),
    ({"num_envs": 2.5}, "num_envs must be an integer >= 1"),
    ({"num_envs": 2, "render_mode": "human"}, "render_mode"),
    ({"num_envs": 2, "observation": "pixels"}, "unknown observation"),
    ({"num_envs": 2, "action": "torques"}, "unknown action convention"),
    ({"num_envs": 2, "reward": 3}, "unexpected keyword"),
])
def test_bad_options_are_one_clear_error(kwargs, match):
    with pytest.raises(OptionError, match=match):
        DoublePendulumVectorEnv(**kwargs)


def test_bad_actions_and_step_before_reset_are_refused():
    vec = DoublePendulumVectorEnv(2)
    with pytest.raises(OptionError, match="reset"):
        vec.step(np.zeros((2, 1)))
    vec.reset(seed=0)
    before = vec.states.copy()
    with pytest.raises(OptionError, match="shape"):
        vec.step(np.zeros((3, 1)))
    with pytest.raises(OptionError, match="finite"):
        vec.step(np.array([[0.0], [np.nan]]))
    np.testing.assert_array_equal(vec.states, before)
    with pytest.raises(OptionError, match="seeds for 2 copies"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(OptionError, match=r"shape \(4,\) or \(2, 4\), got shape \(3,\)"):
        vec.reset(options={"state": [0.0, 0.0, 0.0]})
    with pytest.raises(OptionError, match="'state' and 'reset_mask'"):
        vec.reset(options={"start": 1})


def test_rgb_array_renders_every_copy():
    vec = DoublePendulumVectorEnv(2, "pendubot", render_mode="rgb_array", render_size=(64, 48))
    vec.reset(seed=0)
    vec.step(np.array([[6.0], [-6.0]]))
    frames = vec.render()
    assert len(frames) == 2 and frames[0].shape == (48, 64, 3) and frames[0].dtype == np.uint8
    assert not np.array_equal(frames[0], frames[1])  # each copy its own picture
    vec.close()
