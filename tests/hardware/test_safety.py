"""Safety limits: validation against the rig's ranges and every check of the monitor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pendulab.errors import OptionError, SafetyError
from pendulab.hardware import RigRanges, RigState, SafetyLimits, SafetyMonitor


def _state(x=(0, 0, 0, 0), tau=(0, 0), t=0.0, age=(0, 0), error=(0, 0)) -> RigState:
    stamp = np.full(2, float(t))
    return RigState(np.array(x, float), np.array(tau, float), stamp, stamp.copy(),
                    np.array(age, float), error)


def test_defaults_and_params(plant):
    limits = SafetyLimits.for_params(plant)
    assert limits.torque == (6.0, 0.0)  # the pendubot's elbow is passive
    assert limits.position == (2 * math.pi, 2 * math.pi)


@pytest.mark.parametrize("kwargs,match", [
    ({"position": (-1, 1)}, "position must be non-negative"),
    ({"velocity": (np.inf, 1)}, "velocity must be non-negative and finite"),
    ({"torque": (1, 2, 3)}, "torque must be a number or a pair"),
    ({"watchdog": 0}, "watchdog must be positive"),
    ({"max_overruns": 0}, "max_overruns"),
    ({"torque_margin": -1}, "torque_margin"),
])
def test_bad_limits_are_refused(kwargs, match):
    with pytest.raises(OptionError, match=match):
        SafetyLimits(**kwargs)


@pytest.mark.parametrize("field,value,unit", [("position", (12.6, 1), "rad"),
                                              ("velocity", (1, 80), "rad/s"),
                                              ("torque", (13, 1), "N m")])
def test_limits_beyond_the_motor_range_are_refused(field, value, unit):
    ranges = RigRanges((12.5, 12.5), (76, 76), (12, 12))
    with pytest.raises(OptionError, match=f"{field} limit .* {unit} is beyond the motor's range"):
        SafetyLimits(**{field: value}).check_ranges(ranges)
    SafetyLimits(position=(12.5, 12.5), velocity=(75.9, 75.9), torque=(12, 12),
                 torque_margin=None).check_ranges(ranges)


@pytest.mark.parametrize("changes,match", [
    ({"velocity": (76, 20)}, "joint 1 velocity limit 76 rad/s reaches"),
    ({"torque": (6, 11.5)}, "joint 2 torque limit plus torque_margin 12.5 N m reaches"),
    ({"torque": (12, 6), "torque_margin": 0.0}, "joint 1 torque limit plus torque_margin 12")])
def test_checks_on_saturating_readings_must_lie_inside_the_range(changes, match):
    # a reading at the edge of its range is saturated: a check there could never trip
    with pytest.raises(OptionError, match=match):
        SafetyLimits(**changes).check_ranges(RigRanges((12.5, 12.5), (76, 76), (12, 12)))


def test_infinite_position_limit_needs_an_unbounded_rig():
    free_elbow = SafetyLimits(position=(6.0, np.inf))
    free_elbow.check_ranges(RigRanges())
    with pytest.raises(OptionError, match="joint 2 position limit inf"):
        free_elbow.check_ranges(RigRanges((12.5, 12.5), (76, 76), (12, 12)))


@pytest.mark.parametrize("state,match", [
    (_state(x=(6.5, 0, 0, 0)), "joint 1 position 6.500 rad is beyond the limit"),
    (_state(x=(0, -7, 0, 0)), "joint 2 position -7.000 rad"),
    (_state(x=(0, 0, 0, 21)), "joint 2 velocity 21.000 rad/s"),
    (_state(error=(0, 2)), "joint 2 motor reports error 2 \\(over-current\\)"),
    (_state(age=(0.06, 0)), "no reply from the joint 1 motor for 60.0 ms"),
    (_state(tau=(7.5, 0)), "joint 1 measured torque 7.500 N m"),
    (_state(x=(0, 0, np.nan, 0)), "non-finite reading"),
    (_state(tau=(0, np.nan)), "non-finite reading"),
])
def test_each_state_check(state, match):
    monitor = SafetyMonitor(SafetyLimits())
    with pytest.raises(SafetyError, match=match):
        monitor.check_state(state)


def test_position_jump_is_caught_but_motion_is_not():
    monitor = SafetyMonitor(SafetyLimits(velocity=(20, 20), jump=0.2))
    monitor.check_state(_state(x=(0, 0, 0, 0), t=0.0))
    monitor.check_state(_state(x=(0.35, 0, 0, 0), t=0.01))  # 0.35 < 20 * 0.01 + 0.2
    with pytest.raises(SafetyError, match="joint 2 position jumped by \\+0.500 rad"):
        monitor.check_state(_state(x=(0.36, 0.5, 0, 0), t=0.011))


def test_torque_is_clipped_or_refused():
    monitor = SafetyMonitor(SafetyLimits(torque=(6, 0)))
    assert monitor.limit_torque(np.array([8.0, 0.3])).tolist() == [6.0, 0.0]
    assert monitor.clipped == 1
    strict = SafetyMonitor(SafetyLimits(torque=(6, 0), clip_torque=False))
    with pytest.raises(SafetyError, match="joint 1 torque command -6.500 N m"):
        strict.limit_torque(np.array([-6.5, 0.0]))


def test_overruns_in_a_row():
    monitor = SafetyMonitor(SafetyLimits(max_overruns=3))
    for flag in (True, True, False, True, True):
        monitor.note_cycle(flag)
    with pytest.raises(SafetyError, match="3 control cycles in a row"):
        monitor.note_cycle(True)
