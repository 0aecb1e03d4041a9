"""The real-time loop on the simulated rig (lockstep): endings, brake, disable, recording."""

from __future__ import annotations

import dataclasses
import os
import re
import signal

import numpy as np
import pytest

from pendulab import params as P
from pendulab.contracts import Controller
from pendulab.control import LQRController
from pendulab.errors import OptionError, SafetyError
from pendulab.hardware import LoopOptions, RigRanges, SafetyLimits, load_run, run
from pendulab.hardware.simulated import SimulatedRig
from pendulab.io import read_csv
from pendulab.sim import simulate

from .conftest import NEAR_TOP, RELAXED


class SpyRig:
    """A simulated rig that logs the protocol calls and can fail on command ``fail_at``."""

    def __init__(self, rig: SimulatedRig, fail_at: int | None = None) -> None:
        self.rig, self.fail_at, self.calls = rig, fail_at, []

    def start(self):
        self.calls.append("start")
        return self.rig.start()

    def read(self):
        return self.rig.read()

    def command(self, tau, kp=0.0, kd=0.0, q_des=0.0, dq_des=0.0):
        if self.fail_at is not None and len(self.calls) == self.fail_at:
            raise RuntimeError("bus exploded")
        self.calls.append(("command", float(np.max(kd))))
        self.rig.command(tau, kp, kd, q_des, dq_des)

    def stop(self):
        self.calls.append("stop")
        self.rig.stop()

    def ranges(self):
        return self.rig.ranges()

    def describe(self):
        return self.rig.describe()

    def kinds(self) -> list:
        """Calls with consecutive duplicates merged."""
        out = []
        for c in self.calls:
            if not out or out[-1] != c:
                out.append(c)
        return out


class Failing(Controller):
    """LQR that misbehaves from ``t_fail`` on: raises, returns NaN, or sends a signal."""

    def __init__(self, params, mode: str, t_fail: float = 0.1) -> None:
        self.lqr, self.mode, self.t_fail = LQRController(params), mode, t_fail
        self.robot = params.robot
        self.fail_cycle: int | None = None
        self.calls = 0

    def reset(self):  # the loop's warm-up call comes before the run
        if hasattr(self.lqr, "reset"):
            self.lqr.reset()
        self.fail_cycle, self.calls = None, 0

    def __call__(self, t, x):
        self.calls += 1
        if t >= self.t_fail:
            if self.fail_cycle is None:
                self.fail_cycle = self.calls - 1
            if self.mode == "raise":
                raise ZeroDivisionError("model blew up")
            if self.mode == "nan":
                return np.array([np.nan, 0.0])
            if self.mode == "shape":
                return np.zeros(3)
            if self.mode in ("SIGINT", "SIGTERM") and self.calls - 1 == self.fail_cycle:
                os.kill(os.getpid(), getattr(signal, self.mode))
        return self.lqr(t, x)


@pytest.fixture
def sim_rig(plant):
    return SpyRig(SimulatedRig(plant, NEAR_TOP, dt=0.002))


def test_completed_run_matches_the_simulator(plant, sim_rig, limits, fast_options):
    controller = LQRController(plant)
    result = run(sim_rig, controller, limits, fast_options, params=plant)
    assert result.ok and result.stop_reason == "completed"
    assert result.recording.n == 251 and result.brake.n == 25
    reference = simulate(plant, LQRController(plant), NEAR_TOP, 0.5, 0.002)
    np.testing.assert_allclose(result.recording.x, reference.x[:251], atol=2e-3)
    assert sim_rig.kinds() == ["start", ("command", 0.0), ("command", 1.0), "stop"]


def test_files_hold_every_cycle(plant, sim_rig, limits, fast_options, tmp_path):
    result = run(sim_rig, LQRController(plant), limits, fast_options, params=plant,
                 out=tmp_path, metadata={"note": "test"})
    summary, columns = load_run(tmp_path)
    assert summary["stop_reason"] == "completed" and summary["ok"]
    assert summary["metadata"]["params"]["name"] == "design_C.1/model_1.0"
    assert summary["metadata"]["controller"]["type"] == "LQRController"
    assert summary["metadata"]["note"] == "test"
    assert summary["timing"]["cycles"] == 251
    assert list(columns) == ["time", "pos1", "pos2", "vel1", "vel2", "tau1", "tau2",
                             "tau_con1", "tau_con2", "tau_meas1", "tau_meas2"]
    np.testing.assert_allclose(columns["time"], np.arange(251) * 0.002, atol=1e-12)
    np.testing.assert_allclose(columns["pos1"], result.recording.x[:, 0])
    assert len(read_csv(tmp_path / "brake.csv")["time"]) == 25
    assert (tmp_path / "timing.csv").read_text().count("\n") == 252


@pytest.mark.parametrize("mode,match", [("raise", "raised ZeroDivisionError: model blew up"),
                                        ("nan", "non-finite torque"),
                                        ("shape", "shape \\(3,\\)")])
def test_bad_controller_stops_with_brake_and_disable(plant, sim_rig, limits, fast_options,
                                                     tmp_path, mode, match):
    controller = Failing(plant, mode)
    result = run(sim_rig, controller, limits, fast_options, params=plant, out=tmp_path)
    assert result.stop_reason == "controller"
    assert result.fault["message"] == result.message
    assert pytest.approx(result.fault["time"]) == 0.1
    assert result.recording.n == controller.fail_cycle + 1 == 51
    assert result.disabled and result.brake.n == 25
    assert sim_rig.kinds() == ["start", ("command", 0.0), ("command", 1.0), "stop"]
    assert re.search(match, result.message)
    columns = read_csv(tmp_path / "experiment.csv")
    assert len(columns["time"]) == 51
    assert columns["tau1"][-1] == 0.0  # nothing was commanded in the fault cycle


def test_brake_is_a_damping_command(plant, limits, fast_options):
    rig = SimulatedRig(plant, [np.pi, 0.0, 3.0, -2.0], dt=0.002)
    result = run(rig, Failing(plant, "raise", t_fail=0.002), limits, fast_options, params=plant)
    brake = result.brake
    # the measured torque of each brake reading is the law kd (0 - dq) of the previous command
    np.testing.assert_allclose(brake.tau_meas[1:brake.n], -1.0 * brake.x[1:brake.n, 2:],
                               atol=1e-9)
    assert abs(brake.x[brake.n - 1, 2]) < abs(brake.x[0, 2])


@pytest.mark.parametrize("x0,changes,match", [
    ((np.pi - 0.05, 0.05, 2.0, 0.0), {"position": (np.pi + 0.3, 1.0)},
     "joint 1 position 3.4.. rad is beyond the limit"),
    (NEAR_TOP, {"velocity": (3.0, 20.0)}, "joint 1 velocity -3.0.. rad/s is beyond the limit"),
])
def test_limits_stop_the_run(plant, fast_options, x0, changes, match):
    rig = SpyRig(SimulatedRig(plant, x0, dt=0.002))
    passive = Failing(plant, "raise", t_fail=99.0)
    passive.lqr = lambda t, x: np.zeros(2)  # falls from the top
    limits = SafetyLimits.for_params(plant, **changes)
    result = run(rig, passive, limits, dataclasses.replace(fast_options, t_final=3.0),
                 params=plant)
    assert result.stop_reason == "safety"
    assert re.search(match, result.message), result.message
    assert result.disabled and rig.kinds()[-2:] == [("command", 1.0), "stop"]
    assert 0 < result.recording.n < 1500


def test_strict_torque_limit(plant, sim_rig, fast_options):
    greedy = Failing(plant, "raise", t_fail=99.0)
    greedy.lqr = lambda t, x: np.array([7.0, 0.0])
    limits = SafetyLimits.for_params(plant, clip_torque=False)
    result = run(sim_rig, greedy, limits, fast_options, params=plant)
    assert result.stop_reason == "safety" and "torque command 7.000 N m" in result.message
    clipped = run(SpyRig(SimulatedRig(plant, NEAR_TOP)), greedy,
                  SafetyLimits.for_params(plant), dataclasses.replace(fast_options, t_final=0.1),
                  params=plant)
    columns = clipped.recording.columns()
    assert clipped.ok and np.all(columns["u"][:, 0] == 6.0)
    assert np.all(columns["tau_con"][:, 0] == 7.0)
    assert clipped.metadata["torque_clipped_cycles"] == clipped.recording.n


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_signal_in_mid_run(plant, sim_rig, limits, fast_options, signame):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    controller = Failing(plant, signame)
    result = run(sim_rig, controller, limits, fast_options, params=plant)
    assert result.stop_reason == signame
    assert result.recording.n == controller.fail_cycle + 1
    assert result.disabled and result.brake.n == 25
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_unexpected_error_is_reraised_after_stop_and_writing(plant, limits, fast_options,
                                                             tmp_path):
    rig = SpyRig(SimulatedRig(plant, NEAR_TOP), fail_at=40)
    with pytest.raises(RuntimeError, match="bus exploded"):
        run(rig, LQRController(plant), limits, fast_options, params=plant, out=tmp_path)
    assert rig.calls[-1] == "stop"
    summary, columns = load_run(tmp_path)
    assert summary["stop_reason"] == "error" and "bus exploded" in summary["message"]
    assert len(columns["time"]) == 40
    assert summary["metadata"]["brake_error"] == "RuntimeError: bus exploded"


class Interrupting(SpyRig):
    """Ctrl-C without the loop's handlers: KeyboardInterrupt at the given command calls
    (counted over the run, the brake and the stop's own commands)."""

    def __init__(self, rig, at, stop_at=()):
        super().__init__(rig)
        self.at, self.stop_at, self.n, self.stops = set(at), set(stop_at), 0, 0

    def command(self, tau, kp=0.0, kd=0.0, q_des=0.0, dq_des=0.0):
        self.n += 1
        if self.n in self.at:
            raise KeyboardInterrupt
        super().command(tau, kp, kd, q_des, dq_des)

    def stop(self):
        self.stops += 1
        if self.stops in self.stop_at:
            raise KeyboardInterrupt
        super().stop()


@pytest.mark.parametrize("stop_at", [(), (1,)], ids=["in the brake", "also in the stop"])
def test_second_ctrl_c_still_disables_and_writes(plant, limits, fast_options, tmp_path,
                                                 stop_at):
    # one Ctrl-C in the run (an ending like any other), another in the brake (and one in
    # the disable): the motors are still disabled and the files written, then it re-raises
    rig = Interrupting(SimulatedRig(plant, NEAR_TOP, dt=0.002), at=(20, 25), stop_at=stop_at)
    options = dataclasses.replace(fast_options, handle_signals=False)
    with pytest.raises(KeyboardInterrupt):
        run(rig, LQRController(plant), limits, options, params=plant, out=tmp_path)
    assert rig.calls[-1] == "stop" and rig.stops == 1 + len(stop_at)
    summary, columns = load_run(tmp_path)
    assert summary["stop_reason"] == "SIGINT" and summary["disabled"]
    assert len(columns["time"]) == 20  # the cycle whose command was interrupted included
    assert summary["metadata"]["brake_error"] == "KeyboardInterrupt: "


def test_run_that_ends_before_its_first_cycle_can_be_read_back(plant, limits, fast_options,
                                                                tmp_path):
    class SilentAtEnable(SpyRig):
        def start(self):
            self.calls.append("start")
            raise SafetyError("no reply from the joint 2 motor at enable")

    rig = SilentAtEnable(SimulatedRig(plant, NEAR_TOP))
    result = run(rig, LQRController(plant), limits, fast_options, params=plant, out=tmp_path)
    assert result.stop_reason == "safety" and rig.calls == ["start", "stop"]
    summary, columns = load_run(tmp_path)
    assert summary["cycles"] == 0 and "at enable" in summary["message"]
    assert columns["time"].size == 0 and set(columns) >= {"time", "pos1", "tau1"}


def test_controller_is_warmed_up_before_the_motors_are_enabled(plant, limits, fast_options):
    # the first call compiles numba code (seconds on a cold cache): it must not fall into
    # the first control cycle; a controller failing that call is refused before start
    rig = SpyRig(SimulatedRig(plant, NEAR_TOP, dt=0.002))

    class Logged(LQRController):
        def __call__(self, t, x):
            rig.calls.append(("controller", t))
            return super().__call__(t, x)

    run(rig, Logged(plant), limits, fast_options, params=plant)
    assert rig.calls[0] == ("controller", 0.0) and rig.calls[1] == "start"
    broken = SpyRig(SimulatedRig(plant, NEAR_TOP, dt=0.002))
    with pytest.raises(OptionError, match="trial call at the hanging rest.*ZeroDivisionError"):
        run(broken, Failing(plant, "raise", t_fail=0.0), limits, fast_options, params=plant)
    assert broken.calls == []  # nothing was enabled


def test_wrong_robot_is_refused_before_start(plant, sim_rig, limits, fast_options):
    acrobot = LQRController(P.load("design_C.1/model_1.0", robot="acrobot"),
                            Q=(10, 10, 1, 1), R=1.0)
    with pytest.raises(OptionError, match="designed for the acrobot.*set up as pendubot"):
        run(sim_rig, acrobot, limits, fast_options, params=plant)
    assert sim_rig.calls == []


def test_limits_beyond_the_rig_range_are_refused_before_start(plant, limits, fast_options):
    rig = SpyRig(SimulatedRig(plant, NEAR_TOP, ranges=RigRanges((12.5, 12.5), (15, 15),
                                                                (12, 12))))
    with pytest.raises(OptionError, match="joint 1 velocity limit 20"):
        run(rig, LQRController(plant), limits, fast_options, params=plant)
    assert rig.calls == []


def test_loop_options_are_validated():
    for kwargs, match in [({"rate": 50}, "100..1000 Hz"), ({"rate": 2000}, "100..1000 Hz"),
                          ({"t_final": 0}, "t_final"), ({"brake_kd": 6}, "brake_kd"),
                          ({"brake_time": -1}, "brake_time"), ({"spin": 0.1}, "spin")]:
        with pytest.raises(OptionError, match=match):
            LoopOptions(**kwargs)


def test_the_loop_adds_and_records_the_friction_compensation(plant, fast_options, tmp_path):
    """The pendubot compensates its passive elbow (the paper's default): the elbow motor gets
    the compensation alone, at the velocity the controller saw (a filtered controller's
    estimate), within its bound; ``tau_fric`` is an experiment column."""
    from pendulab.control import Filtered
    from pendulab.dynamics.compensation import plan_compensation
    from pendulab.filters import make_filter

    design, comp = plan_compensation(plant)
    assert comp.joints == (1,) and design.cf1 == design.cf2 == 0.0
    limits = SafetyLimits.for_params(plant, torque=comp.motor_limits(plant.torque_limit),
                                     watchdog=0.5, max_overruns=1000)
    assert limits.torque == (plant.tl1, 0.5)
    filt = make_filter("lowpass", dt=0.002, params=design, alpha=[1, 1, 0.3, 0.3])
    controller = Filtered(LQRController(design), filt)
    estimates = []
    inner = controller.controller

    def spy(t, x):
        estimates.append(np.array(x))
        return inner(t, x)

    controller.controller = spy
    rig = SimulatedRig(plant, NEAR_TOP + [0, 0, 0.5, -1.0], dt=0.002, noise=[0, 0, 0.05, 0.05])
    result = run(rig, controller, limits, fast_options, params=plant, out=tmp_path,
                 friction_comp=comp)
    assert result.ok
    rec = result.recording
    seen = np.array(estimates[1:])  # the first is the loop's warm-up call
    np.testing.assert_allclose(rec.tau_fric[:rec.n], comp.torque(seen[:, 2:]), atol=1e-15)
    assert np.all(rec.tau_fric[:rec.n, 0] == 0.0)
    assert np.max(np.abs(rec.tau_fric[:rec.n, 1])) > 0.05
    np.testing.assert_allclose(rec.tau[:rec.n, 1], rec.tau_fric[:rec.n, 1], atol=1e-15)
    np.testing.assert_allclose(rec.tau[:rec.n, 0],
                               np.clip(rec.tau_con[:rec.n, 0], -plant.tl1, plant.tl1))
    summary, columns = load_run(tmp_path)
    np.testing.assert_array_equal(columns["tau_fric2"], rec.tau_fric[:rec.n, 1])
    assert summary["metadata"]["friction_comp"]["joints"] == ["elbow"]
    # the passive joint's safety limit of 0 N m cannot carry a compensation
    low = SafetyLimits.for_params(plant, **RELAXED)
    with pytest.raises(OptionError, match="joint 2 compensates friction up to 0.5 N m"):
        run(SpyRig(SimulatedRig(plant, NEAR_TOP, dt=0.002)), LQRController(design), low,
            fast_options, params=plant, friction_comp=comp)
