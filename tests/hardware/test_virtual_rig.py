"""The virtual rig: the effects of a simulation step applied per control cycle (agreement
with simulate on a lockstep rig), centred readings (no bias at rest), and the CLI options."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pendulab.control import LQRController
from pendulab.hardware import LoopOptions, SafetyLimits, SimulatedRig, run
from pendulab.hardware.imperfect import ImperfectRig
from pendulab.sim import SimEffects, simulate

from .conftest import NEAR_TOP, RELAXED


@pytest.mark.parametrize("effects", [
    SimEffects(delay=0.004, torque_response=0.5),
    SimEffects(delay=0.006, delay_mode="vel", torque_response=0.8),
])
def test_lockstep_virtual_rig_agrees_with_simulate(plant, effects):
    ctrl = LQRController(plant)
    sim = simulate(plant, ctrl, NEAR_TOP, 0.6, 0.002, effects=effects)
    rig = ImperfectRig(SimulatedRig(plant, NEAR_TOP, dt=0.002), effects, 0.002,
                       plant.torque_limit)
    res = run(rig, ctrl, SafetyLimits.for_params(plant, **RELAXED),
              LoopOptions(rate=500, t_final=0.6, brake_time=0.0, pace=False), params=plant)
    x_rig = res.recording.columns()["x"]  # what the controller read: delayed like sim.x_meas
    n = min(len(x_rig), len(sim.t))
    assert np.abs(x_rig[:n] - sim.x_meas[:n]).max() < 2e-3
    assert np.abs(res.recording.columns()["tau_con"][:n] - sim.u_con[:n]).max() < 0.05
    assert res.metadata["rig"]["delay_cycles"] == int(effects.delay / 0.002 + 1e-9)


def test_noise_is_seeded_and_the_passive_joint_gets_no_torque(plant):
    effects = SimEffects(meas_noise=[0, 0, 0.05, 0.05], torque_noise=0.05)

    def reads(seed):
        inner = SimulatedRig(plant, NEAR_TOP, dt=0.002)
        rig = ImperfectRig(inner, effects, 0.002, plant.torque_limit, seed)
        rig.start()
        out = []
        for _ in range(400):
            rig.command(np.array([0.0, 1.0]))  # the pendubot's elbow is passive
            out.append(rig.read().x - inner.x)
        return np.array(out), inner

    a, inner = reads(1)
    b, _ = reads(1)
    np.testing.assert_array_equal(a, b)
    assert np.all(a[:, :2] == 0) and 0.04 < a[:, 2:].std() < 0.06
    assert inner._drive[4, 1] == 0.0  # no torque reached the passive motor


def test_readings_are_centred_at_rest(plant, motors):
    pytest.importorskip("can")
    from pendulab.hardware import emulated_rig

    hanging = np.zeros(4)
    with emulated_rig(plant, motors, x0=hanging) as (rig, _):
        state = rig.start()
        assert np.abs(state.x[2:]).max() < 1e-9  # truncation alone would read -0.019 rad/s
    with emulated_rig(plant, motors, x0=hanging, centre_readings=False) as (rig, _):
        assert rig.start().x[2] == pytest.approx(-0.0186, abs=1e-3)


def test_virtual_options_reach_the_record_and_need_the_virtual_interface(tmp_path, capsys):
    pytest.importorskip("can")
    from pendulab.cli.main import main

    argv = ["rig", "run", "--robot", "pendubot", "--controller", "lqr", "--x0", "3.09 0.05 0 0",
            "--t-final", "0.2", "--rate", "250", "--brake-time", "0.02", "--no-plot",
            "--noise-vel", "0.02", "--delay", "0.008", "--out", str(tmp_path)]
    assert main(argv) == 0
    summary = json.loads((tmp_path / "result.json").read_text())
    fx = summary["metadata"]["virtual_effects"]
    assert fx["meas_noise"] == [0.0, 0.0, 0.02, 0.02] and fx["delay"] == 0.008
    assert fx["torque_response"] == 0.8 and fx["torque_noise"] == [0.05, 0.05]  # defaults
    assert summary["metadata"]["rig"]["delay_cycles"] == 2
    assert main(argv[:-2] + ["--ideal", "--out", str(tmp_path / "i")]) == 0
    fx = json.loads((tmp_path / "i" / "result.json").read_text())["metadata"]["virtual_effects"]
    assert fx["torque_response"] == 1.0 and fx["torque_noise"] == [0.0, 0.0]
    assert fx["meas_noise"] == [0.0, 0.0, 0.02, 0.02]  # a given option still applies
    assert main(["rig", "run", "--interface", "socketcan", "--noise-vel", "0.1",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--noise-vel: the virtual rig's effects need --interface virtual" in \
        capsys.readouterr().err


def _lockstep_run(plant, motors, seed, faults=()):
    """A 1 s balance through the lockstep emulator seen through the default virtual rig's
    noise and lag, with the emulator and the effects seeded by ``seed``."""
    from pendulab.hardware import emulated_rig

    effects = SimEffects(meas_noise=[0, 0, 0.05, 0.05], torque_noise=0.05,
                         torque_response=0.8)
    emulator = {"step": 0.002, "seed": seed, "faults": faults}
    with emulated_rig(plant, motors, x0=NEAR_TOP, emulator=emulator) as (can_rig, emu):
        rig = ImperfectRig(can_rig, effects, 0.002, plant.torque_limit, seed=seed)
        res = run(rig, LQRController(plant), SafetyLimits.for_params(plant, **RELAXED),
                  LoopOptions(rate=500, t_final=1.0, brake_time=0.02, pace=False),
                  params=plant)
    return res, emu


def test_the_lockstep_emulator_repeats_a_seeded_run_bit_for_bit(plant, motors):
    pytest.importorskip("can")
    from pendulab.hardware import Fault

    # dropped and late replies at seeded random: the stale readings repeat too
    faults = (Fault("drop", start=0.2, stop=0.6, probability=0.2),
              Fault("late", motor_id=2, start=0.3, stop=0.5, probability=0.3, value=0.004))
    a, emu = _lockstep_run(plant, motors, 3, faults)
    b, _ = _lockstep_run(plant, motors, 3, faults)
    c, _ = _lockstep_run(plant, motors, 4, faults)
    ca, cb, cc = a.recording.columns(), b.recording.columns(), c.recording.columns()
    assert a.completed_safely and a.recording.n == 501
    assert emu.counts["dropped"] > 10 and emu.counts["late"] > 5  # the faults did act
    for key in ca:
        np.testing.assert_array_equal(ca[key], cb[key], err_msg=key)
    assert not np.array_equal(ca["x"], cc["x"])  # the seed matters
    assert a.metadata["rig"]["counts"]["missed"] == b.metadata["rig"]["counts"]["missed"]
