"""The SAC example (examples/train_sac_pendubot.py) as a smoke run of a few thousand steps:
it trains on the vector environment, scores the policy on the v2 board, plots the curve."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3",
                    reason='the rl extra is not installed (pip install "pendulab[rl]")')

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_sac_pendubot.py"


def test_sac_example_smoke_run(tmp_path):
    spec = importlib.util.spec_from_file_location("train_sac_pendubot", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.main(["--steps", "2500", "--envs", "2", "--dt", "0.01",
                           "--out", str(tmp_path)])
    assert result["steps"] >= 2500 and result["training_seconds"] > 0
    assert 0.0 <= result["score_v2"] <= 1.0
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["score_v2"] == result["score_v2"]
    assert (tmp_path / "learning_curve.png").stat().st_size > 1000
    episodes = (tmp_path / "monitor.csv").read_text().splitlines()[2:]
    assert len(episodes) >= 2  # each copy finished a 10 s episode (1000 steps at 10 ms)
    # the saved model is a plug-in controller on the command line too
    from pendulab.control import make_controller
    from pendulab.params import load

    design = load("design_C.1/model_1.0", robot="pendubot", variant=1, torque_limit=6.0)
    ctrl = make_controller("pendulab.gym.policy:sb3_policy", design,
                           path=str(tmp_path / "model.zip"), observation="realaigym-sincos")
    u = ctrl(0.0, np.zeros(4))
    assert u.shape == (2,) and u[1] == 0.0 and abs(u[0]) <= 6.0
