"""Controller records: option validation for every controller, plug-ins from files, modules
and entry points, their errors, and the one success definition."""

from __future__ import annotations

import importlib.metadata
import textwrap

import numpy as np
import pytest

from pendulab import params as P
from pendulab.control import registry
from pendulab.control.registry import (
    DEFAULT_TIMING,
    ControllerRecord,
    RunSettings,
    available_controllers,
    controller_record,
    make_controller,
    registered_names,
)
from pendulab.errors import ControllerError, OptionError
from pendulab.sim import run_success

PLUGIN = textwrap.dedent('''
    """A plug-in controller: damping on the active joint."""
    import numpy as np
    from pendulab.control import ControllerRecord, RunSettings


    class Damper:
        def __init__(self, params, kd):
            self.robot, self.kd, self.sel = params.robot, kd, params.selection

        def reset(self):
            pass

        def __call__(self, t, x):
            return -self.kd * np.asarray(x)[2:] * self.sel


    def make(params, kd=0.5):
        """Damping u = -kd dq on the active joint."""
        return Damper(params, kd)


    def broken(params):
        raise RuntimeError("no motor model")


    def wrong(params):
        return 42


    def loose(params, **options):
        return Damper(params, 0.1)


    RECORD = ControllerRecord("damper", make, x0=(0.3, 0.0, 0.0, 0.0),
                              timing=RunSettings(0.5, 0.005), dt=0.005)
    NOT_A_FACTORY = 3
''')


@pytest.fixture
def plugin(tmp_path):
    path = tmp_path / "my_damper.py"
    path.write_text(PLUGIN)
    return path


@pytest.fixture(scope="module")
def acrobot():
    return P.load("M2.1", robot="acrobot")


@pytest.mark.parametrize("name", registered_names())
def test_unknown_option_keys_are_refused_by_every_controller(name, acrobot):
    record = controller_record(name)
    with pytest.raises(OptionError, match=rf"controller '{name}' takes no option 'bogus'; "
                       "its options: ") as info:
        make_controller(name, acrobot, bogus=1.0)
    assert all(option in str(info.value) for option in record.options)


@pytest.mark.parametrize("name,typo", [("tvlqr", "q"), ("ilqr-mpc", "q"), ("ilqr-mpc-free", "n"),
                                       ("zero", "kd"), ("lqr", "q"), ("pfl", "kP")])
def test_the_issue_typos_are_refused(name, typo, acrobot):
    with pytest.raises(OptionError, match=f"takes no option '{typo}'"):
        make_controller(name, acrobot, **{typo: 1.0})


def test_records_of_the_paper_controllers():
    timing = {n: controller_record(n).timing for n in
              ("tvlqr", "ilqr-riccati", "ilqr-mpc", "ilqr-mpc-free", "pfl", "pfl-tuned")}
    assert timing == {"tvlqr": RunSettings(6.0, 0.001), "ilqr-riccati": RunSettings(6.0, 0.001),
                      "ilqr-mpc": RunSettings(10.0, 0.005),
                      "ilqr-mpc-free": RunSettings(10.0, 0.005),
                      "pfl": RunSettings(20.0, 0.002), "pfl-tuned": RunSettings(20.0, 0.002)}
    assert controller_record("pfl").x0 == (0.1, 0.0, 0.0, 0.0)
    assert controller_record("ilqr-mpc-free").x0 == (0.0, 0.0, 0.0, 0.0)
    assert [n for n in registered_names() if controller_record(n).nominal] == \
        ["ilqr-mpc", "ilqr-riccati", "tvlqr"]
    assert controller_record("ilqr-mpc").dt == 0.005 and controller_record("tvlqr").dt == 0.002
    assert controller_record("lqr").options == ("Q", "R", "torque_limit")  # from the signature


def test_a_factory_taking_any_options_must_declare_them():
    def loose(params, **options):
        return None

    with pytest.raises(OptionError, match=r"takes \*\*options; declare"):
        ControllerRecord("loose", loose)
    assert ControllerRecord("loose", loose, options=("a",)).options == ("a",)
    with pytest.raises(OptionError, match="not callable"):
        ControllerRecord("bad", 3)


def test_plugin_file_factory_gets_the_default_record(plugin, acrobot):
    spec = f"{plugin}:make"
    record = controller_record(spec)
    assert record.name == spec and record.options == ("kd",)
    assert record.x0 == (0.0, 0.0, 0.0, 0.0) and record.timing == DEFAULT_TIMING
    assert record.help == "Damping u = -kd dq on the active joint."
    ctrl = make_controller(spec, acrobot, kd=2.0)
    np.testing.assert_allclose(ctrl(0.0, np.array([0.0, 0.0, 1.0, 1.0])), [0.0, -2.0])
    with pytest.raises(OptionError, match="takes no option 'KD'; its options: kd"):
        make_controller(spec, acrobot, KD=2.0)


def test_plugin_file_declaring_its_record(plugin):
    record = controller_record(f"{plugin}:RECORD")
    assert record.name == f"{plugin}:RECORD"  # known by the spec it was given as
    assert record.x0 == (0.3, 0.0, 0.0, 0.0) and record.timing == RunSettings(0.5, 0.005)


def test_plugin_module_spec(plugin, monkeypatch, acrobot):
    monkeypatch.syspath_prepend(str(plugin.parent))
    ctrl = make_controller("my_damper:make", acrobot)
    assert type(ctrl).__name__ == "Damper"


@pytest.mark.parametrize("attr,error,match", [
    ("broken", ControllerError, r"the factory raised RuntimeError: no motor model"),
    ("wrong", ControllerError, r"the factory returned a int, not a controller"),
    ("missing", OptionError, r"has no attribute 'missing'"),
    ("NOT_A_FACTORY", OptionError, r"int 3 is neither a ControllerRecord nor a factory"),
    ("loose", OptionError, r"takes \*\*options; declare the accepted names"),
])
def test_plugin_errors_are_one_line(plugin, acrobot, attr, error, match):
    with pytest.raises(error, match=match) as info:
        make_controller(f"{plugin}:{attr}", acrobot)
    assert "\n" not in str(info.value)


def test_plugin_spec_errors(tmp_path, acrobot):
    with pytest.raises(OptionError, match="file .*nope.py does not exist"):
        controller_record(f"{tmp_path}/nope.py:make")
    with pytest.raises(OptionError, match="no module 'no_such_pendulab_plugin'"):
        controller_record("no_such_pendulab_plugin:make")
    (tmp_path / "bad.py").write_text("def make(params):\n    return (\n")
    with pytest.raises(OptionError, match="importing .*bad.py failed: SyntaxError"):
        controller_record(f"{tmp_path}/bad.py:make")
    with pytest.raises(OptionError, match="unknown controller 'tvlqrr'; available: .*tvlqr.*"
                       "or a plug-in 'package.module:factory'"):
        controller_record("tvlqrr")


def test_entry_point_plugins(plugin, monkeypatch, acrobot):
    monkeypatch.syspath_prepend(str(plugin.parent))
    eps = [importlib.metadata.EntryPoint("damper", "my_damper:RECORD", registry.ENTRY_POINT_GROUP),
           importlib.metadata.EntryPoint("plain", "my_damper:make", registry.ENTRY_POINT_GROUP),
           importlib.metadata.EntryPoint("gone", "my_damper:nothing", registry.ENTRY_POINT_GROUP)]
    asked = []

    def entry_points(group=None):
        asked.append(group)
        return eps

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.setattr(registry, "_ENTRY_POINTS", None)
    monkeypatch.setattr(registry, "_PLUGINS", {})
    assert {"damper", "plain", "gone", "tvlqr"} <= set(available_controllers())
    assert asked == [registry.ENTRY_POINT_GROUP]
    assert controller_record("damper").x0 == (0.3, 0.0, 0.0, 0.0)
    assert controller_record("damper").name == "damper"
    assert type(make_controller("plain", acrobot, kd=1.0)).__name__ == "Damper"
    with pytest.raises(OptionError, match=r"controller 'gone' \(entry point pendulab.controllers "
                       r"gone = my_damper:nothing\) cannot be loaded"):
        controller_record("gone")


def test_run_success_rules():
    inside = np.array([False, True, False])
    assert run_success(inside, "reached") and not run_success(inside, "final")
    assert run_success([False, True], "final") and not run_success([], "reached")
    with pytest.raises(OptionError, match="unknown success rule 'any'; expected one of reached"):
        run_success(inside, "any")


def test_a_record_names_its_friction_compensation():
    assert controller_record("pfl").friction_comp == "both"
    assert controller_record("tvlqr").friction_comp == "auto"
    with pytest.raises(OptionError, match="friction_comp must be one of auto, none"):
        ControllerRecord("x", lambda params: None, friction_comp="wrist")


def test_a_record_adds_its_compensated_options_only_to_compensated_runs():
    free = controller_record("ilqr-mpc-free")
    assert free.friction_comp == "both"
    added = free.compensated_options(True)
    assert set(added) == {"handover"} and free.compensated_options(False) == {}
    assert free.compensated_options(True, {"handover": None}) == {}  # the user's win
    assert controller_record("tvlqr").compensated_options(True) == {}
    with pytest.raises(OptionError, match="compensated options name unknown option"):
        ControllerRecord("x", lambda params, a=1: None, compensated={"b": 2})
    # the handover is the record's LQR switch; without it the paper's free MPC alone
    design = P.load("M1", robot="pendubot", variant=1)
    assert type(free.build(design, initial_guess=None)).__name__ == "ILQRMPCController"
    switch = free.build(design, initial_guess=None, **added)
    assert type(switch.fallback).__name__ == "LQRController"
