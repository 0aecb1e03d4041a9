"""Criterion kinds, protocol validation at build time, protocols from YAML, and which errors
fail a task and which stop the benchmark."""

import dataclasses

import numpy as np
import pytest

from pendulab.benchmark import (
    PROTOCOLS,
    BenchmarkSpec,
    ControllerSpec,
    Criterion,
    CriterionKind,
    Protocol,
    RunSettings,
    available_kinds,
    get_protocol,
    load_protocol,
    make_tasks,
    register_kind,
    run_benchmark,
)
from pendulab.benchmark import criteria as kinds
from pendulab.control import Controller
from pendulab.errors import OptionError, PendulabError

#: The shipped versions key the checkpoints of running benchmarks: they must not change.
#: ``v2`` became the community's protocol (perturbations through the actuation matrix); its
#: earlier definition (pulses on both joints, once ``v2-ef3fa88660a4``) is ``v2-push``, the
#: same specification under its own name (test below).
VERSIONS = {"paper": "paper-e4d629809442", "v1": "v1-d544d832d5b0", "v2": "v2-c66d46dd189b",
            "v2-push": "v2-push-8db7f60eb4f0"}
NEAR_TOP = (np.pi - 0.15, 0.15, 0.0, 0.0)


def _tiny(*criteria, **changes) -> Protocol:
    """0.2 s runs of a few criteria near the top, success: the final state (fast)."""
    changes = {"success_rule": "final", "eps": (0.35, 0.35, 1.0, 1.0)} | changes
    return get_protocol("paper").with_changes(criteria=tuple(criteria),
                                              run=RunSettings(0.2, 0.002), **changes)


def _spec(protocol, controller=None) -> BenchmarkSpec:
    controller = controller or ControllerSpec("lqr", {"Q": [10, 10, 1, 1], "R": 1.0},
                                              x0=NEAR_TOP)
    return BenchmarkSpec(protocol, "pendubot", "M2", controller, seed=1)


@pytest.fixture
def extra_kind():
    """Register a test kind and remove it afterwards."""
    added = []

    def add(kind):
        added.append(kind.name)
        return register_kind(kind)

    yield add
    for name in added:
        kinds._KINDS.pop(name, None)


def test_shipped_protocol_versions_are_unchanged():
    assert {n: p.version for n, p in PROTOCOLS.items()} == VERSIONS


def test_v2_push_is_the_earlier_v2_and_v2_differs_only_in_the_perturbed_joints():
    push, parity = PROTOCOLS["v2-push"], PROTOCOLS["v2"]
    assert push.with_changes(name="v2").version == "v2-ef3fa88660a4"  # the old v2, renamed
    assert push.perturbed_joints == "both" and parity.perturbed_joints == "actuated"
    assert parity.with_changes(name="v2-push", perturbed_joints="both") == push
    # the field is written only when not at its default, so older versions keep their hash
    assert "perturbed_joints" not in push.to_dict() and "perturbed_joints" in parity.to_dict()
    with pytest.raises(OptionError, match="perturbed_joints must be one of both, actuated"):
        parity.with_changes(perturbed_joints="passive")


def test_every_shipped_kind_is_registered_and_unknown_kinds_name_the_known_ones():
    assert set(available_kinds()) >= {"model", "meas_noise_vel", "torque_noise",
                                      "torque_response", "delay", "perturbation"}
    with pytest.raises(OptionError, match=r"unknown criterion kind 'delayy'; known: model, "
                                          r"meas_noise_vel, .*perturbation"):
        Criterion("d", "delay", "delayy", (0.0, 0.01))


@pytest.mark.parametrize("kwargs,message", [
    (dict(kind="model", values=(1.0,), quantity="mass", relative=True),
     "quantity 'mass' is not a model parameter; known: m1, m2"),
    (dict(kind="model", values=(1.0,)), "quantity '' is not a model parameter"),
    (dict(kind="delay", values=()), "kind 'delay' needs values"),
    (dict(kind="delay", values=(0.0, -0.01)), "must be finite >= 0, got -0.01"),
    (dict(kind="torque_response", values=(0.0, 1.0)), "must be finite > 0, got 0.0"),
    (dict(kind="meas_noise_vel", values=(float("nan"),)), "must be finite"),
    (dict(kind="delay", values=(0.01,), quantity="m2"), "quantity and relative apply to kind "
                                                        "'model' only"),
    (dict(kind="perturbation", values=(1.0,)), "kind 'perturbation' takes no values"),
    (dict(kind="delay", values=(0.0,), variants=("none", "lowpas")),
     r"unknown variant\(s\) \['lowpas'\]; known filters: none, lowpass"),
    (dict(kind="delay", values=(0.0,), variants=()), "variants must be distinct"),
    (dict(kind="delay", values=(0.0,), repetitions=0), "repetitions must be a positive"),
])
def test_a_bad_criterion_is_an_error_when_it_is_built(kwargs, message):
    with pytest.raises(OptionError, match=message):
        Criterion("c", "cat", **kwargs)


def test_protocol_checks_what_its_kinds_need():
    pert = Criterion("p", "p", "perturbation", repetitions=2)
    with pytest.raises(OptionError, match=r"unknown perturbation options \['n_per_jont'\]; "
                                          "known: n_per_joint"):
        _tiny(pert, perturbation={"n_per_jont": 2})
    with pytest.raises(OptionError, match="bad perturbation options"):
        _tiny(pert, perturbation={"s_range": "wide"})
    with pytest.raises(OptionError, match="'nominal' is the name of the unperturbed run"):
        _tiny(Criterion("nominal", "delay", "delay", (0.0,)))


def test_runs_and_tasks_come_from_the_kinds():
    proto = _tiny(Criterion("d", "delay", "delay", (0.0, 0.01, 0.02), repetitions=2,
                            variants=("none", "lowpass")),
                  Criterion("p", "perturbation", "perturbation", repetitions=4))
    assert [c.n_runs for c in proto.criteria] == [12, 4]
    tasks = make_tasks(proto)
    assert len(tasks) == 1 + 16
    assert all(np.isnan(t.value) for t in tasks if t.criterion == "p")


def test_a_new_kind_is_one_registered_object(extra_kind):
    class ProcessNoise(CriterionKind):
        name = "process_noise_vel"
        help = "std of the noise added to the velocities after each step"
        lower = 0.0

        def apply(self, crit, value, ctx):
            return ctx.nominal, {"process_noise": [0.0, 0.0, value, value]}

    extra_kind(ProcessNoise())
    with pytest.raises(OptionError, match="already registered"):
        register_kind(ProcessNoise())
    proto = _tiny(Criterion("pn", "process_noise", "process_noise_vel", (0.0, 0.01, 50.0)))
    result = run_benchmark(_spec(proto), progress=False)
    crit = result.criteria()["pn"]
    assert crit.successes["none"] == [1, 1, 0]  # 50 rad/s per step throws it off


def test_configuration_errors_raise_out_of_the_benchmark(extra_kind):
    class Broken(CriterionKind):
        name = "broken"

        def apply(self, crit, value, ctx):
            return ctx.nominal, {"delay_mode": "sideways"}  # SimEffects refuses it

    extra_kind(Broken())
    proto = _tiny(Criterion("b", "b", "broken", (1.0,)))
    with pytest.raises(OptionError, match="delay_mode"):
        run_benchmark(_spec(proto), progress=False)
    # pulses that cannot be placed in the run: an error of the protocol, not 50 failed runs
    crowded = _tiny(Criterion("p", "p", "perturbation", repetitions=2),
                    perturbation={"n_per_joint": 5, "min_dist": 1.0})
    with pytest.raises(OptionError, match="cannot place 5 pulses"):
        run_benchmark(_spec(crowded), progress=False)


class _FailsLater(Controller):
    """Raises during the run (a genuine run failure)."""

    def __call__(self, t, x):
        if t > 0.1:
            raise RuntimeError("lost track")
        return np.zeros(2)


def test_a_controller_error_during_the_run_is_a_failed_task(monkeypatch):
    from pendulab.benchmark import tasks

    monkeypatch.setattr(tasks, "make_controller", lambda name, params, **o: _FailsLater())
    proto = _tiny(Criterion("d", "delay", "delay", (0.0,)))
    spec = _spec(proto, ControllerSpec("fails-later", x0=NEAR_TOP))
    result = run_benchmark(spec, progress=False)
    assert [t.success for t in result.tasks] == [False, False]
    assert all("lost track" in t.error for t in result.tasks)


@pytest.mark.parametrize("name", sorted(PROTOCOLS))
def test_shipped_protocol_written_to_yaml_reads_back_with_the_same_version(tmp_path, name):
    path = tmp_path / f"{name}.yml"
    get_protocol(name).to_yaml(path)
    assert Protocol.from_yaml(path).version == VERSIONS[name]
    assert load_protocol(str(path)).version == VERSIONS[name]


def test_load_protocol_by_name_or_file(tmp_path):
    assert load_protocol("v2") is get_protocol("v2")
    with pytest.raises(OptionError, match="unknown protocol 'v9'; available: paper, v1, v2, "
                                          "v2-push, or a YAML file"):
        load_protocol("v9")
    with pytest.raises(OptionError, match="cannot read protocol file"):
        load_protocol(str(tmp_path / "missing.yml"))


EXAMPLE = """\
name: small
success_rule: final
eps: [0.35, 0.35, 1.0, 1.0]
run: {t_final: 0.2, dt: 0.002}
criteria:
  - {name: delay, category: delay, kind: delay, values: [0, 0.01]}
  - {name: kicks, category: perturbation, kind: perturbation, repetitions: 2}
perturbation: {n_per_joint: 1, min_dist: 0.05}
"""


def test_a_protocol_file_runs(tmp_path):
    path = tmp_path / "small.yml"
    path.write_text(EXAMPLE)
    proto = load_protocol(path)
    assert proto.criteria[0].values == (0.0, 0.01)  # YAML integers become the float fields
    assert proto.eps == (0.35, 0.35, 1.0, 1.0) and proto.run == RunSettings(0.2, 0.002)
    result = run_benchmark(_spec(proto), progress=False)
    assert len(result.tasks) == 1 + 2 + 2 and result.info["complete"]
    assert Protocol.from_yaml(path).version == proto.version  # a file has one version


@pytest.mark.parametrize("edit,message", [
    (("success_rule: final", "success_rule: final\nsucess: 1"),
     r"small.yml: unknown key\(s\) \['sucess'\]; known: name, criteria"),
    (("kind: delay,", "kind: delayy,"),
     r"small.yml: criteria\[0\]: criterion 'delay': unknown criterion kind 'delayy'; known:"),
    (("values: [0, 0.01]", "values: [0, fast]"),
     r"small.yml: criteria\[0\].values\[1\]: expected a number, got 'fast'"),
    (("values: [0, 0.01]", "values: [0, 0.01], reps: 3"),
     r"small.yml: criteria\[0\]: unknown key\(s\) \['reps'\]"),
    (("eps: [0.35, 0.35, 1.0, 1.0]", "eps: [0.35, 0.35]"), "small.yml: eps: expected 4 entries"),
    (("run: {t_final: 0.2, dt: 0.002}", "run: {t_final: 0.2}"),
     r"small.yml: run: missing key\(s\) \['dt'\]"),
    (("repetitions: 2", "repetitions: two"),
     r"criteria\[1\].repetitions: expected an integer, got 'two'"),
    (("name: small\n", ""), r"small.yml: missing key\(s\) \['name'\]"),
    (("success_rule: final", "success_rule: final\nintegrator: rk5"),
     "small.yml: protocol small: unknown integrator 'rk5'; known: euler, rk4"),
    (("success_rule: final", "success_rule: sometimes"), "unknown success rule 'sometimes'"),
    (("criteria:", "criteria: 3\nx:"), "small.yml: unknown key"),
    (("success_rule: final", "success_rule: final\nsuccess_rule: reached"),
     "found the key 'success_rule' twice"),
])
def test_a_bad_protocol_file_names_the_key(tmp_path, edit, message):
    path = tmp_path / "small.yml"
    path.write_text(EXAMPLE.replace(*edit))
    with pytest.raises(PendulabError, match=message):
        load_protocol(path)


def test_the_example_file_of_the_docs_loads():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "docs" / "examples" / "protocol.yml"
    proto = load_protocol(path)
    assert proto.n_runs == 63 and proto.criteria[1].variants == ("none", "lowpass", "kalman")


def test_a_protocol_file_that_is_not_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(OptionError, match="list.yaml: expected a mapping, got list"):
        load_protocol(path)


def test_a_changed_kind_changes_nothing_of_the_shipped_tasks():
    # the registry moved the per-kind code; the task list of the paper protocol is the same
    tasks = make_tasks(get_protocol("paper"))
    assert len(tasks) == 1 + 882
    v2 = make_tasks(get_protocol("v2"))
    assert sum(t.criterion == "perturbation" for t in v2) == 50
    assert dataclasses.asdict(tasks[-1]) == {"index": 882, "criterion": "delay",
                                             "value_index": 20, "value": 0.04,
                                             "variant": "none", "repetition": 0}
