import json

import pytest

from pendulab.cli.main import main
from pendulab.design import DesignMap


def test_design_command_writes_maps_optima_and_figure(tmp_path, capsys):
    out = tmp_path / "design"
    code = main(["design", "--robot", "acrobot", "pendubot", "--grid", "2", "--max-evals", "6",
                 "--n-samples", "2000", "--n-verify", "10", "--t-final", "3",
                 "--workers", "1", "--no-progress", "--out", str(out)])
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    for robot in ("acrobot", "pendubot"):
        entry = result["robots"][robot]
        assert 0.2 <= entry["optimum"]["l1"] <= 0.3 and entry["optimum"]["volume"] > 0
        assert entry["grid_best"]["l1"] in (0.1, 0.4)
        dmap = DesignMap.from_json(out / f"map_{robot}.json")
        assert dmap.volume.shape == (2, 2) and dmap.study.options["runs"].t_final == 3.0
        assert (out / f"optimum_{robot}.json").is_file()
    assert (out / "volume_map.png").stat().st_size > 10_000
    assert "pendubot: optimum" in capsys.readouterr().out


def test_design_sos_needs_pydrake_or_runs(tmp_path):
    pytest.importorskip("pydrake")
    out = tmp_path / "sos"
    assert main(["design", "--robot", "pendubot", "--grid", "0", "--max-evals", "3",
                 "--method", "sos", "--n-verify", "10", "--no-progress",
                 "--out", str(out)]) == 0
    best = json.loads((out / "result.json").read_text())["robots"]["pendubot"]["optimum"]
    assert best["status"] == "verified" and best["volume"] > 0


def test_a_map_without_verified_cells_still_gives_results(tmp_path, capsys):
    # runs of 0.02 s cannot converge, so no estimate is verified: the command reports that
    # and still writes its map, figure and result.json
    out = tmp_path / "design"
    assert main(["design", "--robot", "acrobot", "--grid", "2", "--max-evals", "0",
                 "--n-samples", "200", "--n-verify", "5", "--t-final", "0.02",
                 "--workers", "1", "--no-progress", "--out", str(out)]) == 0
    assert "no grid cell has a verified estimate" in capsys.readouterr().out
    result = json.loads((out / "result.json").read_text())
    assert result["robots"]["acrobot"]["grid_best"] is None
    assert (out / "map_acrobot.json").is_file() and (out / "volume_map.png").is_file()
