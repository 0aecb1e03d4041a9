import json

import numpy as np
import pytest

from pendulab.cli.main import main


def test_main_job_default_swingup(tmp_path):
    """The README's main job: `pendulab swingup --out DIR` with its defaults."""
    out = tmp_path / "swingup"
    assert main(["swingup", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["success"] is True
    assert 3.0 < r["swingup_time"] < 8.0
    assert np.all(np.abs(r["final_error"]) < np.array(r["eps"]))
    assert 0.0 < r["score_v2"] < 1.0 and 0.0 < r["score_v1"] < 1.0
    assert r["criteria"]["success"] is True
    for name in ("trajectory.csv", "timeseries.png", "animation.gif"):
        assert (out / name).stat().st_size > 1000
    # run again: everything is cached now, so no "first run: compiling" notice
    assert main(["swingup", "--out", str(out)]) == 0
    again = json.loads((out / "result.json").read_text())
    assert again["timing"]["cold_cache"] is False
    assert again["final_state"] == r["final_state"]


@pytest.mark.parametrize("robot,params", [("pendubot", "M1.1"), ("acrobot", "M1.1")])
def test_swingup_other_robot_and_model(tmp_path, robot, params):
    out = tmp_path / robot
    assert main(["swingup", "--robot", robot, "--params", params, "--no-animation",
                 "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["success"] is True and r["balanced_from"] < 8.0


def test_leaderboard_score_command(tmp_path):
    out = tmp_path / "score"
    assert main(["score", "--protocol", "v2", "--robot", "pendubot", "--controller", "tvlqr",
                 "--seed", "4", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["seed"] == 4 and r["controller_options"] == {}  # the entry says how it was made
    assert r["criteria"]["success"] is True
    assert r["score"] == pytest.approx(r["score_v2"]) and 0.2 < r["score"] < 1.0


def test_swingup_bad_options(tmp_path, capsys):
    assert main(["swingup", "--params", "M7", "--out", str(tmp_path)]) == 2
    assert "unknown parameter set 'M7'" in capsys.readouterr().err
    for option, value in (("--dt", "0"), ("--dt", "-0.001"), ("--t-final", "0")):
        assert main(["swingup", option, value, "--out", str(tmp_path)]) == 2
        assert f"{option} must be a positive number" in capsys.readouterr().err


def test_swingup_options_a_controller_would_ignore_are_refused():
    from pendulab import params as P
    from pendulab.control.swingup import make_swingup
    from pendulab.errors import OptionError

    design = P.load("M1", robot="pendubot", variant=1)
    with pytest.raises(OptionError, match="takes no option 'cut'"):
        make_swingup("ilqr-mpc", design, cut=5.0)
    with pytest.raises(OptionError, match="tracks no nominal trajectory"):
        make_swingup("ilqr-mpc-free", design, trajectory="nominal.csv")


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_swingups_on_the_identified_model_design_friction_free_and_compensate(tmp_path, robot):
    """design_C.1/model_1.0 (Coulomb friction 0.16 / 0.12 N m): the nominal and the gains are
    made on b = cf = 0 and the paper's motors compensate (issue 18 item 2); on the model
    itself the pendubot's iLQR misses the upright and the acrobot's TVLQR falls. PFL asks
    for both motors (its record) and runs its paper length, 20 s."""
    for controller in ("tvlqr", "ilqr-riccati", "pfl"):
        out = tmp_path / controller
        assert main(["swingup", "--robot", robot, "--params", "design_C.1/model_1.0",
                     "--controller", controller, "--no-animation", "--out", str(out)]) == 0
        r = json.loads((out / "result.json").read_text())
        assert r["success"] is True, (controller, r["final_error"])
        assert 3.0 < r["swingup_time"] < 10.0
        assert r["designed_on"] == "design_C.1/model_1.0 (b = cf = 0)"
        assert r["t_final"] == (20.0 if controller == "pfl" else 10.0)
        both = robot == "acrobot" or controller == "pfl"
        assert r["friction_comp"]["joints"] == (["shoulder", "elbow"] if both else ["elbow"])


def test_pfl_swings_up_the_identified_m1_acrobot_with_its_identified_gains(tmp_path):
    """Issue 18: on M1 (rotor inertia, Coulomb friction) PFL is designed on b = cf = 0 with
    the rotor inertia kept, where the paper's gains (kp ~ 0.01, tuned on Ir = 0) never swing
    up; the model's identified gains do, and the paper's model keeps the paper's gains."""
    from pendulab import params as P
    from pendulab.control.pfl import pfl_preset
    from pendulab.control.registry import make_controller

    out = tmp_path / "pfl"
    assert main(["swingup", "--robot", "acrobot", "--params", "M1", "--controller", "pfl",
                 "--no-animation", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["success"] is True and r["swingup_time"] < 10.0, r["final_error"]
    assert r["designed_on"] == "M1 (b = cf = 0)"
    assert r["friction_comp"]["joints"] == ["shoulder", "elbow"]
    identified = pfl_preset("acrobot", "M1", identified=True)
    paper = pfl_preset("acrobot", "M1")
    assert identified["source"] == "identified" and paper["source"] == "paper"
    assert pfl_preset("acrobot", "M2", identified=True) == pfl_preset("acrobot", "M2")
    for name, preset in (("M1", identified), ("M1.1", paper)):
        pfl = make_controller("pfl", P.load(name, robot="acrobot", variant=1 if "." in name
                                            else 0)).primary
        assert pfl.gains == (preset["kp"], preset["kd"], preset["ke"])


def test_free_mpc_on_an_identified_model_swings_up_and_hands_over_to_lqr(tmp_path):
    """Issue 18: under friction compensation the free iLQR-MPC (both motors compensating)
    swings up and hands over to the balancing LQR in the success box; without the handover
    (the paper's free MPC alone, as the study runs it) it does not stay up: the mismatch the
    compensation leaves sends its 2-iteration plans off the upright."""
    from pendulab.control.swingup import FREE_MPC_HANDOVER

    runs = {}
    for label, extra in (("handover", []), ("alone", ["--controller-options",
                                                      '{"handover": null}'])):
        out = tmp_path / label
        assert main(["swingup", "--robot", "pendubot", "--params", "M1", "--controller",
                     "ilqr-mpc-free", "--t-final", "5", "--no-animation", "--out", str(out),
                     *extra]) == 0
        runs[label] = json.loads((out / "result.json").read_text())
    r = runs["handover"]
    assert r["success"] is True and r["swingup_time"] < 4.5, r["final_error"]
    assert r["designed_on"] == "M1 (b = cf = 0)"
    assert r["friction_comp"]["joints"] == ["shoulder", "elbow"]
    assert r["compensated_options"] == {"handover": list(FREE_MPC_HANDOVER)}
    assert runs["alone"]["success"] is False and runs["alone"]["compensated_options"] == {}


RESTING = '''
import numpy as np
from pendulab.control import ControllerRecord, RunSettings


def make(params):
    return lambda t, x: np.zeros(2)


# hanging, both joints just moving; a 5 ms controller, as the MPC records
RECORD = ControllerRecord("resting", make, "no torque", x0=(0.0, 0.0, 0.02, 0.02),
                          timing=RunSettings(3.0, 0.005), dt=0.005)
'''


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_swingup_integrates_the_plant_finer_than_a_5ms_controller(tmp_path, robot):
    """A 5 ms controller (the MPC records') holds its torque over whole plant sub-steps of at
    most 2 ms: integrated at 5 ms, RK4 is unstable on the Coulomb term's steep part
    (``100 cf`` over the inertia exceeds its bound 556 1/s) and a joint at rest chatters at
    about 0.01 rad/s; finer, friction brings it to rest (the run at 0.5 ms: 1e-4 rad/s)."""
    plugin = tmp_path / "resting.py"
    plugin.write_text(RESTING)
    out = tmp_path / "rest"
    assert main(["swingup", "--robot", robot, "--params", "design_C.1/model_1.0",
                 "--controller", f"{plugin}:RECORD", "--friction-comp", "none",
                 "--t-final", "3", "--no-animation", "--out", str(out)]) == 0
    data = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    last = data["time"] >= 2.0
    for name in ("vel1", "vel2"):
        assert np.abs(data[name][last]).max() < 1e-4, name
    r = json.loads((out / "result.json").read_text())
    assert r["dt"] == 0.005 and r["plant_dt"] == pytest.approx(0.005 / 3)
    assert last.sum() == 601  # the plant's samples
