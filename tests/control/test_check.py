"""check_controller passes every built-in controller and names what a broken one breaks."""

from __future__ import annotations

import re

import numba
import numpy as np
import pytest

from pendulab import params as P
from pendulab.cli.main import main
from pendulab.control import CompiledPolicy, Controller, check_controller
from pendulab.control.registry import controller_record, registered_names


@pytest.fixture(scope="module")
def acrobot():
    return P.load("M2.1", robot="acrobot")


@pytest.mark.parametrize("name", registered_names())
def test_every_builtin_controller_passes(name, acrobot):
    # the community's entries track their trajectory, made for the rig's model only
    made_for = controller_record(name).model
    model = P.load(made_for, robot="acrobot") if made_for else acrobot
    report = check_controller(name, model)
    assert report.ok, str(report)
    names = [c.name for c in report.checks]
    assert names == ["build", "robot", "reset", "call", "shape", "finite", "passive joint",
                     "torque limit", "determinism", "compiled"]


class _Zero(Controller):
    def __call__(self, t, x):
        return np.zeros(2)


class WrongShape(_Zero):
    def __call__(self, t, x):
        return np.zeros(3)


class NaNTorque(_Zero):
    def __call__(self, t, x):
        return np.array([0.0, np.nan]) if x[0] > 3.0 else np.zeros(2)


class Random(_Zero):
    def __init__(self):
        self.rng = np.random.default_rng()

    def __call__(self, t, x):
        return np.array([0.0, self.rng.normal()])


class PassiveTorque(_Zero):
    def __call__(self, t, x):
        return np.array([0.5, 0.0])


class Unsaturated(_Zero):
    def __call__(self, t, x):
        return np.array([0.0, 100.0])


@numba.njit
def _half(t, x, data):
    return (0.0, data[0] * x[1])


class CompiledDisagrees(_Zero):
    def __call__(self, t, x):
        return np.array([0.0, -x[1]])

    def compiled(self):
        return CompiledPolicy(_half, np.array([-0.5]))


class CompiledWrongType(_Zero):
    def compiled(self):
        return "fast"


class NoReset:
    def __call__(self, t, x):
        return np.zeros(2)


@pytest.mark.parametrize("controller,check,match", [
    (WrongShape(), "shape", r"output of shape \(3,\) at the hanging state, expected \(2,\)"),
    (NaNTorque(), "finite", r"non-finite torque \[ 0. nan\] at the upright state"),
    (Random(), "determinism", "after reset.. the output at the hanging state changed"),
    (PassiveTorque(), "passive joint", "u1 = 0.5 N m on the passive joint at the hanging"),
    (CompiledDisagrees(), "compiled", "the compiled form gives .* where the Python form gives"),
    (CompiledWrongType(), "compiled", "returned a str, not a CompiledPolicy"),
    (NoReset(), "reset", r"no reset\(\) method"),
])
def test_broken_controllers_fail_clearly(controller, check, match, acrobot):
    report = check_controller(controller, acrobot)
    assert not report.ok
    failed = {c.name: c.message for c in report.failures}
    assert list(failed) == [check], str(report)
    assert re.search(match, failed[check]), failed[check]


def test_unsaturated_is_reported_not_failed(acrobot):
    report = check_controller(Unsaturated(), acrobot)
    assert report.ok
    limit = next(c for c in report.checks if c.name == "torque limit")
    assert limit.message.startswith("unsaturated: up to 100 N m beyond the limits")


def test_a_controller_for_the_other_robot_fails(acrobot):
    report = check_controller("lqr", P.load("M2.1", robot="pendubot"))
    assert report.ok  # built for the pendubot: fine
    from pendulab.control import LQRController

    report = check_controller(LQRController(acrobot), P.load("M2.1", robot="pendubot"))
    assert [c.name for c in report.failures][:1] == ["robot"]


def test_check_controller_command(tmp_path, capsys):
    assert main(["check-controller", "lqr", "--robot", "pendubot"]) == 0
    out = capsys.readouterr().out
    assert "PASS  passive joint: u2 = 0" in out and out.rstrip().endswith("passes the "
                                                                           "controller contract")
    plugin = tmp_path / "bad.py"
    plugin.write_text("import numpy as np\n\ndef make(params):\n"
                      "    return lambda t, x: np.zeros(2)\n")
    assert main(["check-controller", f"{plugin}:make"]) == 1
    out = capsys.readouterr().out
    assert "FAIL  reset: no reset() method" in out
    assert "fails 1 check of the controller contract" in out
    assert main(["check-controller", "lqr", "--controller-options", '{"q": 1}']) == 1
    assert "FAIL  build: OptionError: controller 'lqr' takes no option 'q'" in \
        capsys.readouterr().out
    assert main(["check-controller", "nope"]) == 2
    assert "unknown controller 'nope'" in capsys.readouterr().err
