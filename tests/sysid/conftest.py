"""Shared sys-id fixtures: a designed excitation, the stored reference excitation and the
synthetic recording of the issue along it (4 minutes at 500 Hz of model M1, velocity noise
0.05 rad/s, torque noise 0.05 N m, AK80-6 V2 quantisation).

The fit tests use the reference (``data/reference_excitation.json``), not a fresh design:
the optimiser's local minimum depends on the CPU's floating point, and the fit tests
should test the fit. The design's own properties are tested on ``excitation``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pendulab import params as P
from pendulab import sysid

DURATION, FS, VEL_NOISE, TAU_NOISE = 240.0, 500.0, 0.05, 0.05
REFERENCE_FILE = Path(__file__).parent / "data" / "reference_excitation.json"


@pytest.fixture(scope="session")
def m1():
    return P.load("M1")


@pytest.fixture(scope="session")
def excitation(m1):
    return sysid.design_excitation(m1, period=10.0, harmonics=5, seed=0)


@pytest.fixture(scope="session")
def reference_design():
    """The stored design summary (``ExcitationDesign.to_dict`` of M1's default design)."""
    return json.loads(REFERENCE_FILE.read_text())


@pytest.fixture(scope="session")
def reference(reference_design):
    """The reference excitation, a :class:`FourierTrajectory` (period 10 s, 5 harmonics)."""
    return sysid.FourierTrajectory.from_dict(reference_design["trajectory"])


@pytest.fixture(scope="session")
def synthetic_recording(m1, reference):
    return sysid.synthetic_recording(m1, reference, DURATION, FS,
                                     vel_noise=VEL_NOISE, tau_noise=TAU_NOISE, seed=1)


@pytest.fixture(scope="session")
def synthetic_data(synthetic_recording):
    return sysid.preprocess(synthetic_recording)


@pytest.fixture(scope="session")
def synthetic_fit(synthetic_data, m1):
    return sysid.fit(synthetic_data, m1)


@pytest.fixture(scope="session")
def real_files(shared_data):
    """The six real sys-id recordings of ``../shared/data/sysid/design_A.0``."""
    files = sorted((shared_data / "sysid" / "design_A.0").glob("trajectory_*.csv"))
    if len(files) != 6:
        pytest.skip(f"the six sys-id recordings are not under {shared_data}/sysid/design_A.0 "
                    "(set PENDULAB_SHARED_DATA to the shared data directory)")
    return files
