"""BlendedHandover: the smooth step between two controllers, compiled as in Python."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from pendulab.control.blend import BlendedHandover, blend_weight
from pendulab.control.lqr import LQRController
from pendulab.errors import OptionError
from pendulab.params import load
from pendulab.sim import simulate


def test_weight_is_a_smooth_step_over_the_window():
    t = np.linspace(0.9, 2.1, 1201)
    s = np.array([blend_weight(v, 1.0, 1.0) for v in t])
    assert np.all(s[t <= 1.0] == 0.0) and np.all(s[t >= 2.0] == 1.0)
    assert blend_weight(1.5, 1.0, 1.0) == pytest.approx(0.5)
    assert np.all(np.diff(s) >= 0)
    rate = np.diff(s) / np.diff(t)  # 6 r (1 - r): zero at both ends, 1.5 at the middle
    assert rate.max() == pytest.approx(1.5, abs=1e-3) and rate[0] < 1e-2 and rate[-1] < 1e-2


def test_blends_the_two_torques_and_its_compiled_form_matches():
    plant = load("design_C.1/model_1.1", robot="pendubot", torque_limit=6.0)
    soft, stiff = LQRController(plant, R=10.0), LQRController(plant, R=0.1)
    ctrl = BlendedHandover(soft, stiff, 0.05, 0.1)
    x = np.array([np.pi - 0.05, 0.05, 0.0, 0.0])
    np.testing.assert_allclose(ctrl(0.0, x), soft(0.0, x))
    np.testing.assert_allclose(ctrl(0.1, x), 0.5 * soft(0.1, x) + 0.5 * stiff(0.1, x))
    np.testing.assert_allclose(ctrl(0.2, x), stiff(0.2, x))
    fast = simulate(plant, ctrl, x, 0.3, 0.002)
    slow = simulate(plant, ctrl, x, 0.3, 0.002, compiled=False)
    np.testing.assert_allclose(fast.u, slow.u, atol=1e-12)
    assert ctrl.switch_time == pytest.approx(0.15)
    with pytest.raises(OptionError, match="window > 0 s"):
        BlendedHandover(soft, stiff, 0.0, 0.0)


BUILD = '''
import json
import numpy as np
from pendulab.control.blend import BlendedHandover, _blend
from pendulab.control.combinators import call_policy
from pendulab.control.firstclass import typed_kernel
from pendulab.control.lqr import LQRController
from pendulab.dynamics.kernels import POLICY_TYPE
from pendulab.params import load

plant = load("design_C.1/model_1.1", robot="pendubot", torque_limit=6.0)
ctrl = BlendedHandover(LQRController(plant, R=10.0), LQRController(plant, R=0.1), 0.05, 0.1)
policy = ctrl.compiled()
x = np.array([np.pi - 0.05, 0.05, 0.1, -0.2])
err = max(float(np.max(np.abs(call_policy(policy.fn, t, x, policy.data) - ctrl(t, x))))
          for t in np.linspace(0.0, 0.2, 41))
stats = typed_kernel(_blend, (POLICY_TYPE, POLICY_TYPE)).stats
print(json.dumps({"hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()), "err": err}))
'''


def test_compiled_blend_is_cached_on_disk_and_the_next_process_loads_it(tmp_path):
    """The blend is compiled over first-class policies once: the first process writes it to
    numba's disk cache, a second loads it (no compile of its own but the parts' binding)."""
    env = os.environ | {"NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    runs = []
    for _ in range(2):
        done = subprocess.run([sys.executable, "-c", BUILD], env=env, capture_output=True,
                              text=True, timeout=600, check=True)
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    first, second = runs
    assert (first["hits"], first["misses"]) == (0, 1)
    assert (second["hits"], second["misses"]) == (1, 0)
    assert list((tmp_path / "numba").rglob("blend._blend-*.nbi"))
    assert first["err"] < 1e-12 and second["err"] < 1e-12
