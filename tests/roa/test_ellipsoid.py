import math

import numpy as np
import pytest

from pendulab.errors import OptionError, ShapeError
from pendulab.roa import (
    ellipsoid_volume,
    level_in_box,
    quadratic_form,
    sample_ellipsoid,
    semi_axes,
    slice_ellipse,
    unit_ball_volume,
)


def test_unit_ball_volumes():
    assert unit_ball_volume(1) == pytest.approx(2.0)
    assert unit_ball_volume(2) == pytest.approx(math.pi)
    assert unit_ball_volume(3) == pytest.approx(4.0 * math.pi / 3.0)
    assert unit_ball_volume(4) == pytest.approx(math.pi ** 2 / 2.0)


def test_volume_of_known_ellipsoid_is_exact():
    a = np.array([4.0, 0.25, 9.0, 1.0])  # semi-axes sqrt(rho / a_i)
    rho = 2.0
    axes = np.sqrt(rho / a)
    expected = math.pi ** 2 / 2.0 * np.prod(axes)
    assert ellipsoid_volume(np.diag(a), rho) == pytest.approx(expected, rel=1e-13)
    # rotation does not change the volume
    Q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(4, 4)))
    assert ellipsoid_volume(Q @ np.diag(a) @ Q.T, rho) == pytest.approx(expected, rel=1e-12)
    assert ellipsoid_volume(np.diag(a), 0.0) == 0.0


def test_volume_matches_monte_carlo(rng):
    S = np.array([[2.0, 0.5], [0.5, 1.0]])
    rho = 0.7
    box = semi_axes(S, rho)
    pts = rng.uniform(-1, 1, (200_000, 2)) * box
    frac = np.mean(quadratic_form(S, pts) <= rho)
    assert frac * np.prod(2 * box) == pytest.approx(ellipsoid_volume(S, rho), rel=0.01)


def test_samples_fill_the_shell_uniformly_in_volume(rng):
    S = np.diag([3.0, 1.0, 0.5, 10.0])
    E = sample_ellipsoid(S, 2.0, 40_000, rng)
    r2 = quadratic_form(S, E) / 2.0
    assert np.all(r2 <= 1.0 + 1e-12)
    # uniform in a 4-ball: P(|z| <= 1/2) = (1/2)^4
    assert np.mean(r2 <= 0.25) == pytest.approx(1 / 16, abs=0.005)
    on = sample_ellipsoid(S, 2.0, 100, rng, shell=(1.0, 1.0))
    np.testing.assert_allclose(quadratic_form(S, on), 2.0, rtol=1e-12)
    inner = sample_ellipsoid(S, 2.0, 1000, rng, shell=(0.9, 1.0))
    assert np.all((quadratic_form(S, inner) >= 1.8 - 1e-12) & (quadratic_form(S, inner) <= 2.0))


def test_level_in_box_touches_the_binding_face():
    S = np.array([[4.0, 1.0], [1.0, 1.0]])
    rho = level_in_box(S, [0.5, 10.0])
    np.testing.assert_allclose(semi_axes(S, rho)[0], 0.5)
    assert semi_axes(S, rho)[1] < 10.0
    curve = slice_ellipse(S, rho, (0, 1))
    np.testing.assert_allclose(quadratic_form(S, curve), rho, rtol=1e-12)
    assert np.max(np.abs(curve[:, 0])) == pytest.approx(0.5, rel=1e-3)


def test_bad_inputs_are_rejected(rng):
    with pytest.raises(OptionError, match="positive definite"):
        ellipsoid_volume(np.diag([1.0, -1.0]), 1.0)
    with pytest.raises(ShapeError, match="square"):
        ellipsoid_volume(np.ones((2, 3)), 1.0)
    with pytest.raises(OptionError, match="shell"):
        sample_ellipsoid(np.eye(2), 1.0, 3, rng, shell=(0.5, 1.2))
    with pytest.raises(OptionError, match="box"):
        level_in_box(np.eye(2), [1.0, 0.0])
