"""Bit-for-bit regression of the ``ilqr-mpc-community`` entry: its inputs, iterations and
predictions over 300 closed-loop MPC steps of both robots hash to the values the entry gave
when it first reproduced the community's published sim-v2 criteria (0.345 / 0.353).

A speed-up of the community solver or its MPC step must leave these hashes unchanged
(``benchmarks/mpc.py --part community --compare`` checks the same on benchmark tasks)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control.registry import controller_record
from pendulab.dynamics.integrators import step

#: sha256 of (u, iterations, status, prediction) over the 300 steps, all recorded on the code
#: before the speed-up (integ d2cdd18).
#: Keyed by robot and torque limit (N m): at 6 N m the solutions stay inside the limits, at
#: the lower limits the inputs clip in the dynamics (the solver's clipped-knot path).
HASHES = {
    ("acrobot", 6.0): "c060df3ed3e590a73d3e6d03a8800051a3158dee7c90e6e2f6655e1d8603c894",
    ("pendubot", 6.0): "5ce49b995111e3dcc7dbd81bbb40b6dc5e4b362629a9c3ef0afb40b444b5f5ec",
    ("acrobot", 0.5): "ff6668fea83f4c0daaa3fe59eba6178065763666b29ee12d3534e6d743e07816",
    ("pendubot", 0.3): "69c34d7da66e0d47f80ace22b8108dfcf48c215f6a65a92eeadbc6535d454f79",
}


def mpc_digest(robot: str, torque_limit: float = 6.0, steps: int = 300) -> str:
    """The hash of the entry's run: from rest on a plant 5 % heavier in its second link,
    so the MPC corrects a model error with its inputs at the torque limit at times."""
    record = controller_record("ilqr-mpc-community")
    model = P.load("design_C.1/model_1.1", robot=robot, torque_limit=torque_limit)
    plant = model.replace(m2=1.05 * model.m2)
    ctrl = record.build(model)
    mpc = ctrl.primary
    dt = record.timing.dt
    pv = plant.as_array()
    ctrl.reset()
    h = hashlib.sha256()
    x = np.zeros(4)
    for i in range(steps):
        u = ctrl(i * dt, x)
        h.update(np.asarray(u, dtype=np.float64).tobytes())
        h.update(np.array([mpc.last_iterations], dtype=np.float64).tobytes())
        h.update(mpc.last_status.encode())
        h.update(mpc.prediction.tobytes())
        x = np.asarray(step("rk4", pv, x, u, dt))
    return h.hexdigest()


@pytest.mark.parametrize("robot,torque_limit", sorted(HASHES))
def test_community_mpc_is_bit_for_bit_unchanged(robot, torque_limit):
    assert mpc_digest(robot, torque_limit) == HASHES[robot, torque_limit]
