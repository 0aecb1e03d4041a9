"""The by-value caches: bounded, least recently used evicted, safe with parallel workers."""

from __future__ import annotations

import multiprocessing
import os
from pathlib import Path

import numpy as np
import pytest

from pendulab.errors import OptionError
from pendulab.io.cache import (
    DEFAULT_MAX_MB,
    MAX_MB_VARIABLE,
    STALE_TMP_S,
    cache_limit,
    cached_value,
    evict,
)


def _files(folder: Path, n: int, size: int = 100) -> list[Path]:
    """``n`` files of ``size`` bytes, each used a minute after the previous."""
    paths = []
    for i in range(n):
        path = folder / f"v{i}.txt"
        path.write_bytes(b"x" * size)
        os.utime(path, (1e9 + 60 * i, 1e9 + 60 * i))
        paths.append(path)
    return paths


def _read(path: Path) -> str:
    return path.read_text()


def _write(value: str, path: Path) -> None:
    path.write_text(value)


def test_eviction_keeps_the_newest_within_the_bound(tmp_path):
    paths = _files(tmp_path, 10)
    deleted = evict(tmp_path, 350)
    assert deleted == paths[:7]  # oldest first, until 300 bytes <= 350 are left
    assert sorted(tmp_path.iterdir()) == paths[7:]
    assert evict(tmp_path, 350) == []  # within the bound: nothing
    assert evict(tmp_path, 0, keep=paths[8]) == [paths[7], paths[9]]  # never the kept one
    assert list(tmp_path.iterdir()) == [paths[8]]


def test_a_read_is_a_use_and_writes_respect_the_bound(tmp_path, monkeypatch):
    monkeypatch.setenv(MAX_MB_VARIABLE, str(350e-6))  # 350 bytes
    paths = _files(tmp_path, 3)
    computed = []

    def value(name: str) -> str:
        def compute() -> str:
            computed.append(name)
            return "y" * 100
        return cached_value(tmp_path / name, compute, _read, _write)

    assert value("v0.txt") == "x" * 100 and computed == []  # read: v0 is now the newest
    value("new.txt")  # 400 bytes: the least recently used, v1, goes
    assert computed == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.txt", "v0.txt", "v2.txt"]
    assert sum(p.stat().st_size for p in tmp_path.iterdir()) <= 350
    assert value("v1.txt") == "y" * 100 and computed == ["new.txt", "v1.txt"]  # recomputed
    assert not paths[2].exists()  # then the oldest left


def test_temporary_files_of_writers_in_progress_are_left_and_stale_ones_go(tmp_path):
    (old, new) = _files(tmp_path, 2)
    busy = tmp_path / "v2.123-4.tmp.txt"
    busy.write_bytes(b"x" * 1000)  # just written: another worker's, not counted
    stale = tmp_path / "v3.99-1.tmp.txt"
    stale.write_bytes(b"x" * 100)
    ancient = os.path.getmtime(busy) - STALE_TMP_S - 10
    os.utime(stale, (ancient, ancient))
    assert evict(tmp_path, 200) == [stale]  # garbage: whatever the bound
    assert evict(tmp_path, 100) == [old]
    assert busy.exists() and new.exists()


def test_a_file_gone_before_its_read_or_unreadable_is_computed_again(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")

    def evicted_meanwhile(p: Path) -> str:
        p.unlink()  # another worker's eviction between the lookup and the open
        return p.read_text()

    assert cached_value(path, lambda: "new", evicted_meanwhile, _write) == "new"
    assert path.read_text() == "new"
    path.write_text("garbage")

    def bad(p: Path) -> int:
        return int(p.read_text())

    assert cached_value(path, lambda: 7, bad, lambda v, p: p.write_text(str(v)),
                        unreadable=(ValueError,)) == 7
    assert path.read_text() == "7"
    assert cached_value(None, lambda: 3, bad, _write) == 3  # no cache


def test_the_bound_is_configurable(monkeypatch):
    monkeypatch.delenv(MAX_MB_VARIABLE, raising=False)
    assert cache_limit() == int(DEFAULT_MAX_MB * 1e6) == 500_000_000
    monkeypatch.setenv(MAX_MB_VARIABLE, "1.5")
    assert cache_limit() == 1_500_000
    for bad in ("-1", "lots", "inf", "nan"):
        monkeypatch.setenv(MAX_MB_VARIABLE, bad)
        with pytest.raises(OptionError, match=MAX_MB_VARIABLE):
            cache_limit()
    with pytest.raises(OptionError, match=MAX_MB_VARIABLE):  # before the work
        cached_value(Path("unused.txt"), lambda: pytest.fail("computed"), _read, _write)


def _trajectory(key: int):
    """A small trajectory whose every state entry is ``key``."""
    from pendulab.trajopt import Trajectory

    t = np.linspace(0.0, 1.0, 201)
    return Trajectory(t=t, X=np.full((201, 4), float(key)), U=np.zeros((201, 2)))


def _worker(folder: str, seed: int, n: int) -> int:
    """Read or solve random trajectories through the real cache; return how many solved."""
    from pendulab.control.swingup import cached_trajectory

    rng = np.random.default_rng(seed)
    solved = 0
    for _ in range(n):
        key = int(rng.integers(8))

        def solve(key: int = key):
            nonlocal solved
            solved += 1
            return _trajectory(key)

        traj = cached_trajectory(Path(folder) / f"traj-{key}.csv", solve)
        assert traj.X.shape == (201, 4) and np.all(traj.X == key)  # whole, and its own
    return solved


def test_parallel_workers_reading_files_others_evict_never_fail(tmp_path, monkeypatch):
    """Four processes share a cache bounded to about two of its eight files: the files each
    reads are evicted all the time by the others' writes; every read is whole or solved."""
    from pendulab.control.swingup import cached_trajectory

    probe = tmp_path / "probe"
    cached_trajectory(probe / "traj-1.csv", lambda: _trajectory(1))
    file_bytes = (probe / "traj-1.csv").stat().st_size  # the real size of one file
    shared = tmp_path / "shared"
    monkeypatch.setenv(MAX_MB_VARIABLE, str(2.5 * file_bytes / 1e6))
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(4) as pool:
        solved = pool.starmap(_worker, [(str(shared), seed, 60) for seed in range(4)])
    # Each worker alone sees 8 keys through a cache of 2: it solves far more than 8 even
    # when the others never run alongside it (without eviction all four together solve 8).
    assert min(solved) > 8 and sum(solved) > 4 * 8
    assert sum(p.stat().st_size for p in shared.iterdir()) <= 3.5 * file_bytes
    assert not list(shared.glob("*.tmp*"))
