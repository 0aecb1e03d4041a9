"""Pre-flight: a controller's nominal is checked against the limits before anything is
enabled; a refusal sends no enable frame; the shipped swing-ups pass the rig's defaults."""

from __future__ import annotations

import numpy as np
import pytest

from pendulab import params as P
from pendulab.contracts import RigRanges
from pendulab.control import Filtered
from pendulab.control.combinators import AfterTime, Nominal, SwitchingController
from pendulab.control.registry import make_controller
from pendulab.errors import OptionError
from pendulab.filters import make_filter
from pendulab.hardware import LoopOptions, SafetyLimits, emulated_rig, run
from pendulab.hardware.safety import RIG_VELOCITY_LIMIT, nominal_of

V2 = RigRanges((12.5, 12.5), (76.0, 76.0), (12.0, 12.0))


class Tracker:
    """Zero torque, with a nominal whose elbow reaches ``peak`` rad/s."""

    robot = "pendubot"

    def __init__(self, peak: float) -> None:
        t = np.linspace(0.0, 1.0, 11)
        X = np.zeros((11, 4))
        X[5, 3] = peak
        self.nominal = Nominal.of(t, X, np.zeros((11, 2)))

    def reset(self):
        pass

    def __call__(self, t, x):
        return np.zeros(2)


def test_nominal_is_found_through_switching_and_filtered_controllers(plant):
    inner = Tracker(5.0)
    wrapped = Filtered(SwitchingController(inner, Tracker(1.0), AfterTime(1.0)),
                       make_filter("lowpass", dt=0.002, params=plant))
    X, U = nominal_of(wrapped)
    assert X[5, 3] == 5.0 and U.shape == (11, 2)
    assert nominal_of(make_controller("lqr", plant)) is None


@pytest.mark.parametrize("peak, limit, match", [
    (25.0, 20.0, r"joint 2 \(velocity; 27.5 rad/s with the 10% margin\), beyond the "
                 r"velocity limit 20 rad/s; raise --velocity-limit"),
    (70.0, 75.0, r"beyond the motor's range \+-76 rad/s"),
])
def test_check_nominal_names_the_limit_and_the_option(peak, limit, match):
    limits = SafetyLimits(velocity=(limit, limit))
    with pytest.raises(OptionError, match=match):
        limits.check_nominal(nominal_of(Tracker(peak)), V2)
    assert limits.replace(preflight_margin=0.0).check_nominal(
        nominal_of(Tracker(min(peak, limit))), V2)["velocity"][1] == min(peak, limit)


def test_a_refusal_enables_nothing_on_the_bus(plant, motors):
    limits = SafetyLimits.for_params(plant, velocity=(20.0, 20.0), watchdog=0.5)
    options = LoopOptions(rate=200, t_final=0.05, brake_time=0.0)
    with emulated_rig(plant, motors) as (rig, emu):
        with pytest.raises(OptionError, match="pre-flight.*nothing was enabled"):
            run(rig, Tracker(25.0), limits, options, params=plant)
        assert emu.events == [] and emu.counts["commands"] == 0
        assert not rig.enabled


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_shipped_community_nominal_passes_the_rig_defaults(robot):
    design = P.load("design_C.1/model_1.0", robot=robot, torque_limit=6.0)
    limits = SafetyLimits.for_params(design, velocity=RIG_VELOCITY_LIMIT)
    report = limits.check_nominal(nominal_of(make_controller("tvlqr-community", design)), V2)
    assert report["nominal"] and max(report["velocity"]) < RIG_VELOCITY_LIMIT / 1.1
