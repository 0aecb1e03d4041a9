"""The leaderboard protocols computed the community's way, and pendulab's own variants beside
them: perturbations through the actuation matrix, the v3 reset PID with gravity
compensation, the two success rules, the performance protocols as versioned data."""

import numpy as np
import pytest

from pendulab import params as P
from pendulab.benchmark import PROTOCOLS, RunContext, get_kind
from pendulab.benchmark.performance import (
    PERFORMANCE_PROTOCOLS,
    PerformanceProtocol,
    ResetPID,
    get_performance_protocol,
    judge_performance,
    load_performance_protocol,
    run_v3,
)
from pendulab.cli.main import main
from pendulab.contracts import Controller
from pendulab.control.builtin import ZeroTorque
from pendulab.dynamics.angles import wrap_to_pi
from pendulab.errors import OptionError
from pendulab.sim import SimEffects, simulate
from pendulab.sim.perturbation import GaussianPulses

#: Pinned versions of the shipped performance protocols (results record them).
PERFORMANCE_VERSIONS = {"v1": "v1-ddd385a6ceee", "v2": "v2-b817c62124e5", "v3": "v3-414d4ef92c35",
                        "v1-strict": "v1-strict-08a1beb73580",
                        "v2-strict": "v2-strict-a10c23154d56", "v3-pd": "v3-pd-a17f52f46450"}
PASSIVE = {"acrobot": 0, "pendubot": 1}


def _nominal(robot):
    return P.load("design_C.1/model_1.0", robot=robot, variant=1, torque_limit=6.0)


def _profile(protocol, robot, seed=3):
    crit = next(c for c in protocol.criteria if c.kind == "perturbation")
    ctx = RunContext(protocol, _nominal(robot), np.random.default_rng(seed), 10.0)
    return get_kind("perturbation").apply(crit, float("nan"), ctx)[1]["perturbation"]


@pytest.mark.parametrize("robot", ["acrobot", "pendubot"])
def test_v2_perturbs_through_the_actuation_matrix_and_v2_push_both_joints(robot):
    passive, active = PASSIVE[robot], 1 - PASSIVE[robot]
    parity, push = _profile(PROTOCOLS["v2"], robot), _profile(PROTOCOLS["v2-push"], robot)
    t = np.arange(0.0, 10.0, 0.002)
    assert np.all(parity(t)[:, passive] == 0.0)  # the passive joint is never perturbed
    np.testing.assert_array_equal(parity(t)[:, active], push(t)[:, active])  # same draws
    assert np.abs(push(t)[:, passive]).max() > 0.4  # |a| >= 0.5 N m on both joints
    assert np.abs(parity(t)[:, active]).max() > 0.4


def test_a_profile_through_b_simulates_as_the_active_joints_pulses_alone():
    """Two constructions of the same run: B times the profile, and only the pulses of the
    active joint; both leave the simulator's passive-joint perturbation at zero."""
    plant = _nominal("acrobot")
    pulses = GaussianPulses.random(np.random.default_rng(5), 3.0, n_per_joint=2, min_dist=0.5)
    only_active = pulses.joint == 1
    alone = GaussianPulses(pulses.joint[only_active], pulses.t0[only_active],
                           pulses.s[only_active], pulses.a[only_active])
    runs = [simulate(plant, ZeroTorque(), np.zeros(4), 3.0, 0.002,
                     effects=SimEffects(perturbation=p)) for p in (pulses.through(plant.selection),
                                                                    alone, pulses)]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    assert np.all(runs[0].u_pert[:, 0] == 0.0) and np.abs(runs[0].u_pert[:, 1]).max() > 0.4
    assert not np.allclose(runs[2].x, runs[0].x)  # a push on the passive joint moves it too
    with pytest.raises(Exception, match="selection must have 2 entries"):
        pulses.through([1.0])


def test_reset_pid_with_gravity_compensation_reaches_its_target():
    plant = _nominal("acrobot").replace(actuation="full", tl1=6.0, tl2=6.0)
    for target in ((1.0, -2.0), (-2.5, 0.7), (3.0, 3.0)):
        pid = ResetPID(target, (10.0, 0.1, 1.0), plant, 0.002, 6.0)
        res = simulate(plant, pid, np.zeros(4), 4.0, 0.002)
        assert np.all(np.abs(wrap_to_pi(res.x[-1, :2] - target)) < 0.02), target
        assert np.all(np.abs(res.x[-1, 2:]) < 0.05)
        assert np.abs(res.u).max() <= 6.0
    # without the gravity term the same PID sags: the compensation is what holds it
    sagging = ResetPID((1.0, -2.0), (10.0, 0.1, 1.0), plant.replace(g=0.0), 0.002, 6.0)
    res = simulate(plant, sagging, np.zeros(4), 4.0, 0.002)
    assert np.abs(wrap_to_pi(res.x[-1, :2] - (1.0, -2.0))).max() > 0.05


class _Constant(Controller):
    """1 N m on both joints, whatever the state (it ignores its own limits)."""

    def __call__(self, t, x):
        return np.ones(2)


def test_v3_resets_by_the_pid_and_the_tested_controller_keeps_its_limits():
    runs = {name: run_v3(_Constant(), "acrobot", seed=2, protocol=name, t_final=4.0,
                         n_resets=5) for name in ("v3", "v3-pd")}
    for name, entry in runs.items():
        run, starts = entry["result"], entry["reset_times"]
        resetting = np.zeros(run.t.size, bool)
        for s in starts:
            resetting |= (run.t > s - 1e-9) & (run.t < s + 0.2 - 1e-9)
        passive_outside = run.u[~resetting, 0]
        # v3: the passive joint gets nothing from the tested controller; v3-pd: 0.5 N m
        assert np.all(passive_outside == (0.0 if name == "v3" else 0.5)), name
        assert np.abs(run.u[resetting, 0]).max() > 0.5  # the resets drive the passive joint
        assert entry["score"] == pytest.approx(entry["criteria"]["uptime"] / 4.0)
    np.testing.assert_array_equal(runs["v3"]["reset_times"], runs["v3-pd"]["reset_times"])


def _constructed_run(t_end, up_from, down_at_end=False):
    """A run of the design model: hanging, then upright from ``up_from`` s to ``t_end``."""
    t = np.arange(0.0, t_end + 1e-9, 0.002)
    x = np.zeros((t.size, 4))
    x[t >= up_from, 0] = np.pi
    if down_at_end:
        x[-5:, 0] = 0.0
    u = np.zeros((t.size, 2))
    u[:, 1] = 0.5
    return t, x, u


@pytest.mark.parametrize("score", ["v1", "v2"])
def test_success_rules_of_a_run_that_ended_early(score):
    p = _nominal("acrobot")
    parity, strict = get_performance_protocol(score), get_performance_protocol(f"{score}-strict")
    t, x, u = _constructed_run(6.0, 3.0)  # stopped at 6 s of the planned 10, while up
    c = judge_performance(t, x, u, p.l1, p.l2, parity, t_planned=10.0)
    s = judge_performance(t, x, u, p.l1, p.l2, strict, t_planned=10.0)
    assert c.success and c.swingup_time == pytest.approx(3.0)
    assert not s.success
    # the full length run: both rules agree
    t, x, u = _constructed_run(10.0, 3.0)
    assert judge_performance(t, x, u, p.l1, p.l2, parity, 10.0).success
    assert judge_performance(t, x, u, p.l1, p.l2, strict, 10.0).success
    # ended down: neither
    t, x, u = _constructed_run(10.0, 3.0, down_at_end=True)
    assert not judge_performance(t, x, u, p.l1, p.l2, parity, 10.0).success
    assert not judge_performance(t, x, u, p.l1, p.l2, strict, 10.0).success


def test_performance_protocols_round_trip_through_yaml_with_their_versions(tmp_path):
    for name, proto in PERFORMANCE_PROTOCOLS.items():
        assert proto.version == PERFORMANCE_VERSIONS[name]
        path = tmp_path / f"{name}.yml"
        proto.to_yaml(path)
        back = load_performance_protocol(str(path))
        assert back == proto and back.version == proto.version
    versions = {p.version for p in PERFORMANCE_PROTOCOLS.values()}
    assert len(versions) == len(PERFORMANCE_PROTOCOLS)
    v3 = PERFORMANCE_PROTOCOLS["v3"]
    assert v3.with_changes(reset_gains=(10.0, 0.1, 2.0)).version != v3.version
    assert (v3.reset_controller, v3.reset_gains, v3.resets, v3.passive_limit) == \
        ("pid-gravity", (10.0, 0.1, 1.0), 15, 0.0)


def test_misspelt_protocol_names_and_keys_are_errors(tmp_path, capsys):
    with pytest.raises(OptionError, match="unknown performance protocol 'v2-stric'; available: "
                                          "v1, v2, v3, v1-strict, v2-strict, v3-pd"):
        get_performance_protocol("v2-stric")
    with pytest.raises(OptionError, match="unknown success_rule 'comunity'; known: community"):
        PerformanceProtocol("x", "v2", "comunity")
    with pytest.raises(OptionError, match="resets .* belong to the v3 score only"):
        PerformanceProtocol("x", "v2", "community", resets=3)
    with pytest.raises(OptionError, match="pd takes 2 finite gains"):
        PerformanceProtocol("x", "v3", "community", resets=3, reset_controller="pd")
    path = tmp_path / "p.yml"
    path.write_text("name: p\nscore: v2\nsuccess_rule: community\nreset_gain: [1, 2]\n")
    with pytest.raises(OptionError, match=r"p.yml: unknown key\(s\) \['reset_gain'\]"):
        load_performance_protocol(str(path))
    with pytest.raises(SystemExit, match="2"):
        main(["score", "--protocol", "v2-stric", "--robot", "acrobot", "--controller", "lqr",
              "--out", str(tmp_path / "o")])
    assert "invalid choice: 'v2-stric'" in capsys.readouterr().err
    assert main(["benchmark", "--protocol", "v2-psh", "--robot", "acrobot", "--controller",
                 "lqr", "--out", str(tmp_path / "b")]) == 2
    assert "unknown protocol 'v2-psh'; available: paper, v1, v2, v2-push" in \
        capsys.readouterr().err


def test_uptime_counts_each_up_sample_for_the_step_before_it_under_the_community_rule():
    p = _nominal("acrobot")
    t, x, u = _constructed_run(10.0, 3.0, down_at_end=True)
    c = judge_performance(t, x, u, p.l1, p.l2, get_performance_protocol("v3"), 10.0)
    s = judge_performance(t, x, u, p.l1, p.l2, get_performance_protocol("v3-pd"), 10.0)
    up = x[:, 0] == np.pi
    assert c.uptime == pytest.approx(np.sum(np.diff(t, prepend=0.0)[up]))
    assert s.uptime == pytest.approx(np.sum(np.diff(t)[up[:-1]]))
    assert c.uptime == pytest.approx(s.uptime, abs=0.0021)  # one boundary step apart
