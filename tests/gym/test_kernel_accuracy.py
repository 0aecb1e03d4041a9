"""The gym kernel's RK4 (stage sines by angle-sum identities and a short series) against the
library's RK4 (libm sines of every stage), and the series against libm."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from pendulab.dynamics.angles import SHIFT_SERIES_MAX, shifted_sincos  # noqa: E402
from pendulab.dynamics.integrators import rk4  # noqa: E402
from pendulab.gym import DoublePendulumVectorEnv  # noqa: E402


def test_shifted_sincos_is_libm_to_a_few_ulps_on_both_sides_of_the_series_bound():
    rng = np.random.default_rng(3)
    q = rng.uniform(-20.0, 20.0, 2000)
    b = SHIFT_SERIES_MAX
    d = np.concatenate([rng.uniform(-b, b, 1000), [b, -b, 0.0, np.nextafter(b, 1.0)],
                        rng.uniform(-3.0, 3.0, 996)])
    for qi, di in zip(q, d):
        c, s = shifted_sincos(np.cos(qi), np.sin(qi), qi, di)
        assert abs(c - np.cos(qi + di)) <= 3e-15 and abs(s - np.sin(qi + di)) <= 3e-15
    assert shifted_sincos(0.5, 0.25, 1.0, 0.2) == (np.cos(1.2), np.sin(1.2))  # beyond: libm


@pytest.mark.parametrize("robot", ["pendubot", "acrobot", "full"])
def test_kernel_step_is_the_reference_rk4_to_1e_12_over_random_states(robot):
    """Random states (velocities up to 100 rad/s: some stages beyond the series) and torques:
    one step of the vector environment against ``integrators.rk4`` of the same model."""
    n = 500
    rng = np.random.default_rng(5)
    x0 = np.column_stack([rng.uniform(-np.pi, 3 * np.pi, (n, 2)), rng.uniform(-100, 100, (n, 2))])
    vec = DoublePendulumVectorEnv(n, robot, parallel_from=10**6)
    vec.reset(seed=0, options={"state": x0})
    a = rng.uniform(-6.0, 6.0, vec.action_space.shape)
    vec.step(a)
    u = np.zeros((n, 2))
    u[:, vec.task.active] = a
    pv = vec.task.pv
    for i in range(n):
        ref = rk4(pv, tuple(x0[i]), tuple(u[i]), vec.task.dt)
        np.testing.assert_allclose(vec.states[i], ref, rtol=0, atol=1e-12)
    assert np.max(np.abs(x0[:, 2:])) * vec.task.dt > SHIFT_SERIES_MAX  # both paths were used
