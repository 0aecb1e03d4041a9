"""Shared fixtures: the community's real data and common parameter sets."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

_CANDIDATES = [
    *([Path(os.environ["PENDULAB_SHARED_DATA"])] if os.environ.get("PENDULAB_SHARED_DATA") else []),
    Path(__file__).resolve().parents[2] / "shared" / "data",
    Path(__file__).resolve().parents[1] / "shared" / "data",
]


def _shared_data() -> Path | None:
    for path in _CANDIDATES:
        if (path / "README.md").is_file() and (path / "sysid").is_dir():
            return path
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """``../shared/data`` (real recordings and trajectories from the community's rig)."""
    path = _shared_data()
    if path is None:
        if os.environ.get("CI"):  # in CI the data is beside the clone: never skip silently
            pytest.fail("../shared/data not found beside the repository in CI")
        pytest.skip("../shared/data not found (set PENDULAB_SHARED_DATA)")
    return path


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
