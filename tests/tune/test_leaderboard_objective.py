"""The sim-v2 and robustness-v2 objectives of ``pendulab tune``: the loss is minus the
board's score of the decoded fast-tvlqr entry; the CLI tunes, checks held-back seeds and
writes a preset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pendulab.benchmark import BenchmarkSpec, ControllerSpec, load_protocol, run_benchmark
from pendulab.benchmark.performance import design_model, load_performance_protocol, run_performance
from pendulab.cli.main import main
from pendulab.control.fast_swingup import fast_tvlqr
from pendulab.errors import OptionError
from pendulab.tune.leaderboard import TUNE_START, ScoreLoss, score_entry, tune_start


def test_score_loss_is_minus_the_boards_score_of_the_decoded_entry():
    loss = ScoreLoss("pendubot", TUNE_START["pendubot"])
    z = loss.encode(TUNE_START["pendubot"])
    assert loss.decode(z) == TUNE_START["pendubot"]
    design = design_model("pendubot", load_performance_protocol("v2"))
    board = run_performance(fast_tvlqr(design, loss.decode(z), cache=False), "pendubot", "v2",
                            seed=0)
    assert board["criteria"]["success"]
    assert loss(z) == pytest.approx(-board["score"], abs=1e-9)
    miss = loss(np.array([1.0, 0.0, 0.0, 2.0, 0.0, 0.0]))  # far too weak to swing up
    assert 1.0 < miss <= 10.0
    with pytest.raises(OptionError, match="unknown objective"):
        ScoreLoss("pendubot", TUNE_START["pendubot"], objective="v9")


def test_tune_objective_cli(tmp_path, capsys):
    out = tmp_path / "tune"
    code = main(["tune", "--controller", "fast-tvlqr", "--objective", "sim-v2", "--robot",
                 "pendubot", "--budget", "2", "--popsize", "2", "--held-back", "1", "--quiet",
                 "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    assert result["check"]["held_back_seeds"] == [1]
    assert result["score_best"] >= result["score_start"] > 0.5
    assert "pendubot:" in (out / "tuned.yml").read_text()
    assert main(["tune", "--controller", "pfl", "--objective", "sim-v2", "--out",
                 str(tmp_path / "x")]) == 2
    assert "--objective applies to --controller fast-tvlqr" in capsys.readouterr().err
    assert main(["tune", "--controller", "fast-tvlqr", "--objective", "sim-v2", "--robot",
                 "pendubot", "--keep-nominal", "--out", str(tmp_path / "y")]) == 2
    assert "apply to --objective robustness-v2" in capsys.readouterr().err
    assert main(["tune", "--controller", "fast-tvlqr", "--objective", "sim-v2", "--robot",
                 "pendubot", "--predictor", "0.04", "--out", str(tmp_path / "z")]) == 2
    assert "--predictor apply to --objective robustness-v2" in capsys.readouterr().err
    assert main(["tune", "--controller", "fast-tvlqr", "--objective", "robustness-v2",
                 "--robot", "pendubot", "--predictor", "-1", "--out", str(tmp_path / "w")]) == 2
    assert "predictor must be a delay >= 0 s" in capsys.readouterr().err


def test_robustness_loss_is_minus_the_robustness_boards_score():
    base = tune_start("pendubot", "robustness-v2")
    assert base.estimator > 0  # the search starts with the rig's estimator
    loss = ScoreLoss("pendubot", base, "robustness-v2")
    z = loss.encode(base)
    assert z.size == len(loss.names) == 10 and loss.names[-1] == "log10_estimator"
    decoded = loss.decode(z)
    for key, value in base.to_dict().items():
        np.testing.assert_allclose(getattr(decoded, key), value, rtol=1e-12)
    protocol = load_protocol("v2")
    board = run_benchmark(BenchmarkSpec(protocol, "pendubot", protocol.model,
                                        ControllerSpec("fast-tvlqr", decoded.to_dict())),
                          progress=False)
    assert 0.5 < board.score < 1.0
    assert loss(z) == pytest.approx(-board.score, abs=1e-12)
    # below the floor the sim-v2 shortfall is penalised, five times over
    sim = score_entry("pendubot", decoded, "sim-v2")[0]["score"]
    floored = ScoreLoss("pendubot", base, "robustness-v2", floor=sim + 0.1)
    assert floored(z) == pytest.approx(-board.score + 0.5, abs=1e-9)
    with pytest.raises(OptionError, match="apply to the robustness-v2 objective"):
        ScoreLoss("pendubot", base, floor=0.5)
    # keeping the nominal: the vector is the four robustness levers, the swing-up the base's
    kept = ScoreLoss("pendubot", base, "robustness-v2", keep_nominal=True)
    assert kept.names == loss.names[6:]
    np.testing.assert_allclose(kept.encode(base), z[6:])
    changed = kept.decode(z[6:] + [1.0, 0.0, 0.0, 0.0])
    assert changed.lqr_R == pytest.approx(10 * base.lqr_R)
    assert changed.horizon == base.horizon
    np.testing.assert_allclose([*changed.Q, changed.R, *changed.Qf],
                               [*base.Q, base.R, *base.Qf], rtol=1e-12)
