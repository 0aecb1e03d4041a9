"""The sim-v2 objective of ``pendulab tune``: the loss is minus the board's score of the
decoded fast-tvlqr entry; the CLI tunes, checks held-back seeds and writes a preset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pendulab.benchmark.performance import design_model, load_performance_protocol, run_performance
from pendulab.cli.main import main
from pendulab.control.fast_swingup import fast_tvlqr
from pendulab.errors import OptionError
from pendulab.tune.leaderboard import TUNE_START, ScoreLoss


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
