"""``pendulab leaderboard``: names checked before any run, boards that agree with the single
commands, resuming from the checkpoints, and the real-hardware board from recordings."""

from __future__ import annotations

import json
import shutil

import pytest

from pendulab.benchmark import boards as B
from pendulab.benchmark import leaderboard as L
from pendulab.benchmark.performance import run_performance, run_v3, task_controller
from pendulab.benchmark.recordings import score_recordings
from pendulab.benchmark.runner import run_benchmark
from pendulab.benchmark.tasks import BenchmarkSpec, ControllerSpec
from pendulab.cli.main import main
from pendulab.errors import OptionError

from .test_site import tiny_protocol


@pytest.mark.parametrize("argv,message", [
    (["--boards", "sim-v4", "--controllers", "lqr"],
     "unknown board 'sim-v4'; known: sim-v1, sim-v2, robustness-v1, robustness-v2, v3"),
    (["--boards", "sim-v2", "--controllers", "lqr,tvlqrr"], "unknown controller 'tvlqrr'"),
    (["--boards", "sim-v2", "--controllers", "lqr", "--criteria", "energy,enrgy"],
     "unknown criterion 'enrgy' for the boards asked for; known: success, swingup_time"),
    (["--boards", "sim-v2", "--controllers", "lqr", "--robot", "acrobat"],
     "unknown robot 'acrobat'; use acrobot and/or pendubot"),
    (["--boards", "sim-v2"], "--boards need --controllers"),
    (["--controllers", ","], "--controllers names no controller"),
    ([], "nothing to do: give --controllers and --boards, or --recordings DIR"),
    (["--boards", "sim-v2", "--controllers", "lqr,PLUGIN_A,PLUGIN_B"],
     "would share the folder and page name 'p.py_make'; rename one"),
])
def test_misspelt_names_are_one_line_before_any_run(argv, message, tmp_path, capsys,
                                                    monkeypatch):
    monkeypatch.setattr(L, "run_job", lambda job: pytest.fail("a run started"))
    for name in ("a", "b"):  # two plug-ins of the same file name
        (tmp_path / name).mkdir()
        (tmp_path / name / "p.py").write_text("def make(params):\n    return None\n")
    argv = [a.replace("PLUGIN_A", f"{tmp_path}/a/p.py:make")
            .replace("PLUGIN_B", f"{tmp_path}/b/p.py:make") for a in argv]
    out = tmp_path / "out"
    assert main(["leaderboard", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def test_single_run_boards_agree_with_the_score_command_and_resume(tmp_path, monkeypatch):
    spec = L.LeaderboardSpec(("sim-v2", "sim-v1", "v3"), ("acrobot",), ("tvlqr", "lqr"))
    board = L.run_leaderboard(spec, tmp_path, progress=False)
    tables = {t.board.name: t for t in board.tables}
    assert [t.title for t in board.tables] == ["sim-v2 acrobot", "sim-v1 acrobot", "v3 acrobot"]
    direct = run_performance(task_controller("tvlqr", "acrobot"), "acrobot", seed=0)
    rows = {r["entry"]: r for r in tables["sim-v2"].rows}
    assert rows["tvlqr"]["score"] == direct["score_v2"] > 0
    assert rows["tvlqr"]["values"]["energy"] == direct["criteria"]["energy"]
    assert {r["entry"]: r["score"] for r in tables["sim-v1"].rows}["tvlqr"] == direct["score_v1"]
    assert [r["entry"] for r in tables["sim-v2"].rows] == ["tvlqr", "lqr"]  # LQR stays down
    v3 = run_v3(task_controller("lqr", "acrobot"), "acrobot", seed=0)
    assert {r["entry"]: r["score"] for r in tables["v3"].rows}["lqr"] == v3["score_v3"]
    entry = board.entries["tvlqr_acrobot"]
    assert entry.run_label == "sim-v2 run" and entry.run[0][-1] == pytest.approx(10.0)
    # resumed: nothing runs again, the same tables
    monkeypatch.setattr(L, "run_job", lambda job: pytest.fail("ran again"))
    again = L.run_leaderboard(spec, tmp_path, progress=False)
    assert [t.to_dict() for t in again.tables] == [t.to_dict() for t in board.tables]
    # another seed is another v3 run: its checkpoint is refused, naming what changed
    with pytest.raises(OptionError, match=r"belongs to another leaderboard run: the seed "
                                          r"changed \(0 -> 1\)"):
        L.run_leaderboard(L.LeaderboardSpec(("v3",), ("acrobot",), ("lqr",), seed=1),
                          tmp_path, progress=False)


def test_a_robustness_board_is_the_benchmark_of_its_protocol(tmp_path, monkeypatch):
    path = tmp_path / "tiny.yml"
    tiny_protocol().to_yaml(path)
    board = B.Board("robustness-tiny", "robustness", str(path), "tiny")
    monkeypatch.setitem(B.BOARDS, board.name, board)
    spec = L.LeaderboardSpec((board.name,), ("acrobot",), ("tvlqr",))
    result = L.run_leaderboard(spec, tmp_path / "out", progress=False)
    (table,) = result.tables
    direct = run_benchmark(BenchmarkSpec(tiny_protocol(), "acrobot", "M1",
                                         ControllerSpec("tvlqr")), progress=False)
    (row,) = table.rows
    assert row["score"] == direct.score
    assert {k: row["values"][k] for k in ("model", "delay")} == direct.category_scores()
    assert row["values"]["m2"] == direct.criteria()["m2"].score
    assert table.columns == ("model", "delay", "m2", "b1")
    folder = tmp_path / "out" / "runs" / board.name / "tvlqr_acrobot_design_C.1_model_1.0"
    assert (folder / "tasks.jsonl").is_file()


def test_criteria_choose_the_columns(tmp_path):
    spec = L.LeaderboardSpec(("sim-v2",), ("acrobot",), ("lqr",),
                             criteria=("energy", "swingup_time"))
    (table,) = L.run_leaderboard(spec, tmp_path, progress=False).tables
    assert table.columns == ("swingup_time", "energy")


@pytest.fixture
def real_run(shared_data):
    return shared_data / "experiments/acrobot_real_hardware_v2"


def test_the_real_hardware_board_from_recordings(real_run, tmp_path, capsys):
    root = tmp_path / "boards"
    shutil.copytree(real_run, root / "tvlqr")
    second = root / "tvlqr-twice"
    shutil.copytree(real_run, second)
    shutil.copy(second / "experiment01.csv", second / "experiment02.csv")
    (root / "notes").mkdir()  # a folder without runs is no entry
    assert main(["leaderboard", "--recordings", str(root), "--no-animation",
                 "--out", str(tmp_path / "out")]) == 0
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    (board,) = data["boards"]
    assert (board["board"], board["robot"]) == ("real-v2", "acrobot")
    rows = {r["entry"]: r for r in board["rows"]}
    assert set(rows) == {"tvlqr", "tvlqr-twice"}
    published = score_recordings([real_run / "experiment01.csv"])
    assert rows["tvlqr"]["score"] == published["best"]["score"] == pytest.approx(0.588,
                                                                                 abs=5e-4)
    assert rows["tvlqr-twice"]["values"]["runs"] == 2
    assert rows["tvlqr-twice"]["values"]["average"] == pytest.approx(rows["tvlqr"]["score"])
    assert rows["tvlqr"]["values"]["swingup_time"] == pytest.approx(4.030, abs=1e-3)
    assert rows["tvlqr"]["values"]["energy"] == pytest.approx(13.72, abs=0.01)
    # the entry's own folder works as well (one entry, named by it)
    assert list(L.recording_entries(real_run)) == ["acrobot_real_hardware_v2"]


def test_a_recordings_folder_without_runs_is_refused(tmp_path, capsys):
    assert main(["leaderboard", "--recordings", str(tmp_path), "--out",
                 str(tmp_path / "out")]) == 2
    assert "no runs (*.csv) in it or in its sub-folders" in capsys.readouterr().err


PLUGIN = '''
import numpy as np


def make(params):
    """Holds still for 1 s, then commands NaN (the run fails)."""
    def control(t, x):
        return np.zeros(2) if t < 1.0 else np.full(2, np.nan)
    control.reset = lambda: None
    return control
'''


def test_a_plug_in_failing_mid_run_is_scored_on_its_part_and_says_why(tmp_path, capsys):
    plugin = tmp_path / "bad.py"
    plugin.write_text(PLUGIN)
    out = tmp_path / "out"
    assert main(["leaderboard", "--robot", "acrobot", "--boards", "sim-v2", "--controllers",
                 f"lqr,{plugin}:make", "--no-animation", "--out", str(out)]) == 0
    data = json.loads((out / "result.json").read_text())
    rows = {r["entry"]: r for r in data["boards"][0]["rows"]}
    bad = rows[f"{plugin}:make"]
    assert bad["score"] == 0.0 and bad["slug"] == "bad.py_make_acrobot"
    record = json.loads((out / "runs/sim-v2/bad.py_make_acrobot/tasks.jsonl").read_text()
                        .splitlines()[1])
    assert "non-finite" in record["error"] and not record["criteria"]["success"]
    part = (out / "runs/sim-v2/bad.py_make_acrobot/trajectory.csv").read_text().splitlines()
    assert 1 < len(part) - 1 < 5001  # the part up to the failure, not the planned 10 s
    assert "lqr_acrobot_timeseries.png" in (out / "entry_lqr_acrobot.html").read_text()


def test_a_process_pool_gives_the_serial_tables(tmp_path):
    from pendulab.parallel import executor_scope

    spec = L.LeaderboardSpec(("sim-v2", "v3"), ("acrobot", "pendubot"), ("lqr",))
    serial = L.run_leaderboard(spec, tmp_path / "serial", progress=False)
    with executor_scope(2) as ex:
        pooled = L.run_leaderboard(spec, tmp_path / "pool", ex, progress=False)
    assert [t.to_dict() for t in pooled.tables] == [t.to_dict() for t in serial.tables]
    assert pooled.info["workers"] == 2
