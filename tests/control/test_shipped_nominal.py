"""The shipped nominal of the main job: the solution itself, found only for its problem."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab.cli.swingup import default_design
from pendulab.control import swingup as sw
from pendulab.trajopt.packed import read_packed

_FIELDS = ("t", "X", "U", "K", "k")


def test_the_shipped_nominal_is_the_solution_of_the_default_problem():
    """Solving the main job's default nominal again gives the shipped file, bit for bit
    (else: ``python tools/ship_nominal.py``)."""
    design = default_design()
    seed = sw.shipped_nominal(sw.nominal_path(design))
    assert seed is not None, "no shipped nominal for the main job's default problem"
    assert sorted(p.name for p in sw.SHIPPED_NOMINALS.glob("*.npz")) == [seed.name]
    assert seed.stat().st_size < 300_000
    shipped, solved = read_packed(seed), sw.nominal_trajectory(design, cache=False)
    for name in _FIELDS:
        a, b = getattr(shipped, name), getattr(solved, name)
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name


def test_the_seed_fills_the_cache_and_other_problems_still_solve(tmp_path, monkeypatch):
    monkeypatch.setenv("PENDULAB_CACHE", str(tmp_path))
    design = default_design()
    calls: list[object] = []
    monkeypatch.setattr(sw, "ilqr", lambda *a, **k: calls.append(a) or pytest.fail("solved"))
    assert not sw.nominal_path(design).is_file()
    traj = sw.nominal_trajectory(design)
    assert sw.nominal_path(design).is_file() and not calls  # seeded, written to the cache
    again = sw.nominal_trajectory(design)  # now read from the cache, as before seeds
    for name in _FIELDS:
        assert getattr(traj, name).tobytes() == getattr(again, name).tobytes()
    for other in (design.replace(m2=design.m2 * 1.01), design.with_robot("pendubot", 6.0)):
        assert sw.shipped_nominal(sw.nominal_path(other)) is None  # another problem: solved


def test_packed_files_round_trip_bit_for_bit(tmp_path):
    from pendulab.trajopt import Trajectory
    from pendulab.trajopt.packed import write_packed

    rng = np.random.default_rng(0)
    t = np.arange(50) * 0.01
    traj = Trajectory(t=t, X=np.cumsum(rng.normal(size=(50, 4)), axis=0),
                      U=np.r_[rng.normal(size=(49, 2)) * 1e300, [[-0.0, 5e-324]]])
    back = read_packed(write_packed(traj, tmp_path / "a.npz"))
    for name in ("t", "X", "U"):
        assert getattr(back, name).tobytes() == getattr(traj, name).tobytes()
    assert back.K is None and back.k is None
