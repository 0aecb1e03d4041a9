import numpy as np
import pytest

from pendulab import sysid
from pendulab.errors import DataFormatError, OptionError

SPEEDS = [0.5, -0.5, 1.0, -1.0, 2.0, -2.0, 4.0, -4.0]


def test_velocity_steps_kinematics():
    ref = sysid.VelocitySteps(SPEEDS, joint=1, hold=2.0, ramp=0.5)
    assert ref.duration == pytest.approx(8 * 2.5 + 0.5)
    t = np.linspace(0, ref.duration, 40001)
    q, dq, ddq = ref.evaluate(t)
    np.testing.assert_allclose(np.gradient(q[:, 1], t)[1:-1], dq[1:-1, 1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(dq[:, 1], t)[1:-1], ddq[1:-1, 1], atol=2e-2)
    assert np.all(q[:, 0] == 0) and dq[-1, 1] == 0
    np.testing.assert_allclose(ref.evaluate([0.5 + 1.0])[1][0, 1], 0.5)  # on the first plateau
    with pytest.raises(OptionError):
        sysid.VelocitySteps([], joint=1)
    with pytest.raises(OptionError):
        sysid.VelocitySteps([1.0], joint=2)


@pytest.mark.parametrize("joint", [0, 1])
def test_friction_is_recovered_from_constant_velocity_runs(m1, joint):
    true = m1.replace(b1=0.01, b2=0.008)
    ref = sysid.VelocitySteps(SPEEDS, joint=joint, hold=3.0, ramp=1.0)
    rec = sysid.synthetic_recording(true, ref, ref.duration, 500.0, seed=2)
    fr = sysid.identify_friction(sysid.preprocess(rec), true, joints=[joint])
    b, cf = (true.b1, true.cf1) if joint == 0 else (true.b2, true.cf2)
    assert fr.b[joint] == pytest.approx(b, abs=0.001)
    assert fr.cf[joint] == pytest.approx(cf, rel=0.03)
    assert fr.velocity[joint].size == len(SPEEDS)
    assert np.isnan(fr.b[1 - joint])
    assert set(fr.values()) == {f"b{joint + 1}", f"cf{joint + 1}"}
    np.testing.assert_allclose(np.sort(np.abs(fr.velocity[joint])),
                               np.sort(np.abs(SPEEDS)), atol=0.03)


def test_segments():
    fs = 100.0
    dq = np.r_[np.zeros(50), np.ones(100), -np.ones(30), 2 * np.ones(100)]
    segs = sysid.constant_velocity_segments(dq, np.zeros_like(dq), fs, min_duration=0.5)
    assert [(s.start, s.stop) for s in segs] == [(50, 150), (180, 280)]
    split = sysid.constant_velocity_segments(dq, np.zeros_like(dq), fs,
                                             boundaries=np.r_[np.zeros(100), np.ones(180)])
    assert [(s.start, s.stop) for s in split] == [(50, 100), (100, 150), (180, 280)]


def test_too_few_segments(synthetic_data, m1):
    with pytest.raises(DataFormatError, match="joint 2: friction fit needs at least 3"):
        sysid.identify_friction(synthetic_data, m1, joints=[1], min_duration=5.0)
    with pytest.raises(OptionError):
        sysid.identify_friction(synthetic_data, m1, joints=[2])
