import dataclasses

import numpy as np
import pytest

from pendulab import params as P
from pendulab.errors import DataFormatError, ParameterError


def test_shipped_sets_match_spec_table():
    m1 = P.load("M1")
    assert (m1.l1, m1.l2, m1.r2, m1.Ir, m1.cf1) == (0.3, 0.2, 0.18377686083653508,
                                                    7.659297952841183e-05, 0.093)
    m2 = P.load("M2")
    assert m2.I2 == 0.053878129629650884 and m2.gr == 6.0 and m2.g == 9.81
    c1 = P.load("design_C.1/model_1.0")
    assert c1.cf1 == 0.16 and c1.cf2 == 0.12 and c1.m2 == 0.6255677234174437
    assert P.load("M1") == P.load("design_A.0/model_2.0")


@pytest.mark.parametrize("name", ["M1.1", "design_A.0/model_2.1", "design_C.1/model_1.1"])
def test_variant_1_is_ideal(name):
    p = P.load(name)
    assert p.Ir == p.b1 == p.b2 == p.cf1 == p.cf2 == 0.0
    assert p.m1 > 0


def test_variant_2_keeps_viscous_friction():
    p = P.load("M2.2")
    assert p.Ir == p.cf1 == p.cf2 == 0.0 and p.b1 == 0.001
    assert P.load("M2", variant=2) == p


@pytest.mark.parametrize("robot,active,passive", [("acrobot", 1, 0), ("pendubot", 0, 1)])
def test_robot_sets_actuation_and_passive_limit(robot, active, passive):
    p = P.load("M1", robot=robot, torque_limit=5.0)
    assert p.robot == robot
    assert p.torque_limit[passive] == 0.0 and p.torque_limit[active] == 5.0
    assert p.selection[active] == 1.0 and p.selection[passive] == 0.0
    assert p.active_joints == (active,)


def test_actuation_is_not_inferred_from_zero_limit(tmp_path):
    f = tmp_path / "p.yml"
    P.load("M1").replace(tl1=0.0).to_yaml(f)
    text = f.read_text().replace("actuation: full\n", "")
    f.write_text(text)
    assert P.load(f).robot == "full"


@pytest.mark.parametrize("changes", [{}, {"Ir": 1e-5, "b1": -6e-05, "cf2": 2e-7}])
def test_yaml_round_trip(tmp_path, changes):
    # values Python writes without a decimal point (6e-05) must still read as numbers
    p = P.load("M2", robot="pendubot").replace(**changes)
    path = p.to_yaml(tmp_path / "m.yml")
    q = P.load(path)
    assert dataclasses.astuple(q)[:-1] == dataclasses.astuple(p)[:-1]


def test_community_style_exponents_read_as_numbers(tmp_path):
    text = P.load("M1").to_yaml(tmp_path / "a.yml").read_text()
    path = tmp_path / "b.yml"
    path.write_text(text.replace("Ir: ", "Ir: 7e-05 #"))
    assert P.load(path).Ir == 7e-05


def test_community_parameter_files_load_unchanged(shared_data):
    for f in sorted((shared_data / "trajectories").glob("*/model_parameters.yml")):
        p = P.load(f, robot="acrobot" if "acrobot" in f.parent.name else "pendubot")
        assert p.Ir == 0.0 and p.m1 > 0


def test_goal_energy():
    p = P.load("M1")
    assert p.goal_energy == pytest.approx(p.m1 * p.g * p.r1 + p.m2 * p.g * (p.l1 + p.r2))


@pytest.mark.parametrize("change,match", [
    ({"m1": -1.0}, "m1 must be positive"),
    ({"l2": 0.0}, "l2 must be positive"),
    ({"I1": -0.1}, "I1 must be non-negative"),
    ({"g": float("nan")}, "g must be finite"),
    ({"Ir": float("inf")}, "Ir must be finite"),
    ({"I1": 0.0, "I2": 0.0}, "not positive definite"),
    ({"m2": "heavy"}, "m2 must be a real number"),
])
def test_invalid_parameters_are_rejected(change, match):
    with pytest.raises(ParameterError, match=match):
        P.load("M1").replace(**change)


def test_negative_friction_and_r2_beyond_l2_allowed():
    p = P.load("M1").replace(b1=-0.1, cf2=-0.2, r2=0.25)
    assert p.b1 == -0.1 and p.r2 > p.l2


def test_unknown_names_are_refused(tmp_path):
    with pytest.raises(ParameterError, match="unknown parameter set 'M3'"):
        P.load("M3")
    with pytest.raises(ParameterError, match="unknown robot"):
        P.load("M1", robot="quadrotor")
    with pytest.raises(ParameterError, match="does not exist"):
        P.load(tmp_path / "missing.yml")


@pytest.mark.parametrize("content,error,match", [
    ("m1: [1, 2\nm2: 3\n", DataFormatError, "not valid YAML"),
    ("- 1\n- 2\n", DataFormatError, "expected a mapping"),
    ("m1: 0.5\nm2: 0.5\nl1: 0.3\n", ParameterError, "missing keys"),
    (lambda good: good + "m1: 5.0\n", DataFormatError, "found the key 'm1' twice"),
    ("? [1, 2]\n: 3\n", DataFormatError, "unhashable key"),
    (b"\xff\xfem1: 1\n", DataFormatError, "not UTF-8"),
    (lambda good: good + "mm1: 3\n", ParameterError, "unknown keys \\['mm1'\\]"),
], ids=["syntax", "list", "missing", "twice", "list key", "binary", "typo"])
def test_bad_parameter_files_are_refused(tmp_path, content, error, match):
    # content: the file's text or bytes, or a function of a valid file's text (M1)
    path = tmp_path / "bad.yml"
    if callable(content):
        content = content(P.load("M1").to_yaml(tmp_path / "ok.yml").read_text())
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    with pytest.raises(error, match=match):
        P.load(path)


def test_variant_argument_overrides_the_names_variant():
    # load(name, variant=v) reads the .0 set and applies v, whatever the name's suffix
    assert P.load("M1.1", variant=2) == P.load("M1.2")
    assert P.load("M1.2", variant=0) == P.load("M1.0")
    assert P.load("design_C.1/model_1.1", variant=0) == P.load("design_C.1/model_1.0")
    assert P.load("M1", variant=1) == P.load("M1.1")  # the name says which variant


def test_parameter_vector_layout():
    p = P.load("M1", robot="acrobot")
    pv = p.as_array()
    assert pv.shape == (len(P.PARAM_VECTOR_KEYS),)
    assert dict(zip(P.PARAM_VECTOR_KEYS, pv))["d1"] == 0.0
    assert np.isclose(dict(zip(P.PARAM_VECTOR_KEYS, pv))["r2"], p.r2)


def test_design_model():
    p = P.design_model(0.25, 0.2, robot="pendubot")
    assert p.r1 == p.l1 == 0.25 and p.I2 == pytest.approx(0.6 * 0.2 ** 2)
    assert p.tl1 == 6.0 and p.tl2 == 0.0


def test_strict_yaml_keeps_merge_keys():
    from pendulab.params.yaml_format import parse_yaml

    data = parse_yaml("b: &b {y: 1}\nc: {<<: *b, x: 2}\nd: {<<: *b, y: 5}\n", "test")
    assert data == {"b": {"y": 1}, "c": {"y": 1, "x": 2}, "d": {"y": 5}}
