import dataclasses
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from pendulab.benchmark import (
    BenchmarkSpec,
    ControllerSpec,
    Criterion,
    RunSettings,
    get_protocol,
    load_checkpoint,
    make_tasks,
    run_benchmark,
)
from pendulab.benchmark.runner import make_chunks
from pendulab.parallel import make_executor

NEAR_TOP = (np.pi - 0.15, 0.15, 0.0, 0.0)


def small_protocol(**changes):
    """The paper protocol cut down: 3 values per criterion, 1 s runs (fast tests)."""
    paper = get_protocol("paper")
    crit = []
    for c in paper.criteria:
        vals = (c.values[0], c.values[10], c.values[-1])
        crit.append(Criterion(c.name, c.category, c.kind, vals, c.quantity, c.relative,
                              min(c.repetitions, 3), c.variants))
    crit.append(Criterion("perturbation", "perturbation", "perturbation", repetitions=3))
    return paper.with_changes(criteria=tuple(crit), run=RunSettings(1.0, 0.002),
                              success_rule="final", eps=(0.35, 0.35, 1.0, 1.0),
                              perturbation={"n_per_joint": 1, "min_dist": 0.2}, **changes)


def spec(seed=3):
    return BenchmarkSpec(small_protocol(), "pendubot", "M2",
                         ControllerSpec("lqr", {"Q": [10, 10, 1, 1], "R": 1.0}, x0=NEAR_TOP),
                         seed)


def _rows(result):
    return [(t.index, t.success, t.cost) for t in result.tasks]


def test_task_counts_of_the_paper_protocol():
    assert get_protocol("paper").n_runs == 882
    assert len(make_tasks(get_protocol("paper"))) == 883  # plus the nominal run


def test_serial_process_pool_and_dask_agree_bit_for_bit():
    s = spec()
    serial = run_benchmark(s, progress=False)
    with make_executor(2) as ex:
        pooled = run_benchmark(s, executor=ex, progress=False)
    assert _rows(serial) == _rows(pooled)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        dask = run_benchmark(s, executor=make_executor(scheduler=client), progress=False)
    assert _rows(serial) == _rows(dask)
    # noise really enters: noisy runs differ from the nominal cost
    costs = {t.criterion: t.cost for t in serial.tasks if t.value_index == 2}
    assert costs["velocity_noise"] != serial.nominal.cost


@pytest.mark.parametrize("n,workers", [(882, 2), (315, 4), (7, 2), (1, 1)])
def test_guided_chunks_cover_every_task_once_and_shrink(n, workers):
    chunks = make_chunks(list(range(n)), workers)
    assert [t for c in chunks for t in c] == list(range(n))  # in order, none lost or repeated
    sizes = [len(c) for c in chunks]
    assert min(sizes) >= 1 and max(sizes) <= 25
    assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
    assert [len(c) for c in make_chunks(list(range(12)), 2, chunk_size=5)] == [5, 5, 2]


def test_seed_changes_noisy_runs_only():
    a, b = run_benchmark(spec(1), progress=False), run_benchmark(spec(2), progress=False)
    by = lambda r, name: [t.cost for t in r.tasks if t.criterion == name]  # noqa: E731
    assert by(a, "m1r1") == by(b, "m1r1")
    assert by(a, "torque_noise") != by(b, "torque_noise")


def test_aggregation_counts_and_scores():
    res = run_benchmark(spec(), progress=False)
    crit = res.criteria()
    vel = crit["velocity_noise"]
    assert vel.total == 6 and set(vel.variants) == {"none", "lowpass"}
    for variant in vel.variants:
        for n_ok, counted in zip(vel.successes[variant], vel.level_success[variant]):
            assert counted == (n_ok > 0.5 * 3)
    cats = res.category_scores()
    model = [c for c in crit.values() if c.category == "model"]
    assert cats["model"] == pytest.approx(sum(c.count for c in model) / 30)
    assert res.score == pytest.approx(np.mean(list(cats.values())))
    d = res.to_dict()
    assert d["n_simulations"] == sum(c.n_runs for c in res.protocol.criteria)
    assert d["protocol_version"] == res.protocol.version


def test_protocol_change_changes_version():
    p = get_protocol("paper")
    assert p.with_changes(eps=(0.1, 0.1, 0.5, 0.6)).version != p.version
    c0 = p.criteria[0]
    changed = Criterion(c0.name, c0.category, c0.kind, c0.values[:-1], c0.quantity, c0.relative)
    assert p.with_changes(criteria=(changed,) + p.criteria[1:]).version != p.version
    assert get_protocol("paper").version == p.version  # deterministic
    assert len({get_protocol(n).version for n in ("paper", "v1", "v2")}) == 3


KILL_SCRIPT = textwrap.dedent("""
    import os, sys, threading
    sys.path.insert(0, {tests!r})
    from benchmark.test_runner import spec
    from pendulab.benchmark import run_benchmark
    from pendulab.benchmark.checkpoint import Checkpoint
    seen = []
    original = Checkpoint.append
    def append_then_die(self, records):
        original(self, records)
        seen.extend(records)
        if len(seen) >= 20:
            self._file.write('{{"index": 99999, "crit')  # a torn line, then killed
            self._file.flush()
            os._exit(9)
    Checkpoint.append = append_then_die
    run_benchmark(spec(), {out!r}, chunk_size=5, progress=False)
""")


def test_resume_after_kill_loses_nothing_and_repeats_nothing(tmp_path):
    import pathlib

    tests_dir = str(pathlib.Path(__file__).resolve().parents[1])
    out = tmp_path / "bench"
    proc = subprocess.run([sys.executable, "-c", KILL_SCRIPT.format(tests=tests_dir, out=str(out))],
                          capture_output=True, text=True)
    assert proc.returncode == 9, proc.stderr
    s = spec()
    done_before = load_checkpoint(out / "tasks.jsonl", s)
    assert 20 <= len(done_before) < len(make_tasks(s.protocol))
    import pendulab.benchmark.tasks as tasks_mod

    ran = []
    original = tasks_mod.run_task

    def counting(spec_, task):
        ran.append(task.index)
        return original(spec_, task)

    import pendulab.benchmark.runner as runner

    runner.run_task, saved = counting, runner.run_task
    try:
        resumed = run_benchmark(s, out, progress=False)
    finally:
        runner.run_task = saved
    assert not set(ran) & set(done_before)  # nothing repeated
    assert len(ran) + len(done_before) == len(make_tasks(s.protocol))  # nothing lost
    assert resumed.info["complete"]
    fresh = run_benchmark(s, progress=False)
    assert _rows(resumed) == _rows(fresh)
    lines = (out / "tasks.jsonl").read_text().splitlines()
    rows = [json.loads(line) for line in lines[1:] if line.endswith("}")]
    indices = [row["index"] for row in rows if "session" not in row]
    assert sorted(indices) == sorted(set(indices))


def test_serial_run_checkpoints_each_chunk_and_stops_on_ctrl_c(tmp_path, monkeypatch):
    # one worker: every finished chunk is on disk before the next runs, and an interrupt in
    # a simulation ends the run there (no later task runs)
    import pendulab.benchmark.runner as runner

    ran = []
    original = runner.run_task

    def interrupted_at_12(spec_, task):
        ran.append(task.index)
        if len(ran) == 12:
            raise KeyboardInterrupt
        return original(spec_, task)

    monkeypatch.setattr(runner, "run_task", interrupted_at_12)
    with pytest.raises(KeyboardInterrupt):
        run_benchmark(spec(), tmp_path, chunk_size=5, progress=False)
    assert len(ran) == 12
    assert sorted(load_checkpoint(tmp_path / "tasks.jsonl", spec())) == ran[:10]


def test_controller_that_cannot_be_built_stops_the_benchmark_before_any_task(tmp_path):
    from pendulab.errors import OptionError

    for name, options, match in (("tvlqrr", {}, "unknown controller"),
                                 ("lqr", {"Qq": 1.0}, "Qq")):
        bad = dataclasses.replace(spec(), controller=ControllerSpec(name, options,
                                                                    x0=NEAR_TOP))
        with pytest.raises(OptionError, match=match):
            run_benchmark(bad, tmp_path / name, progress=False)
        assert not load_checkpoint(tmp_path / name / "tasks.jsonl", bad)


def test_fresh_start_keeps_the_old_checkpoint_and_needs_a_buildable_controller(tmp_path):
    from pendulab.errors import OptionError

    run_benchmark(spec(), tmp_path, progress=False, max_tasks=6)
    old = (tmp_path / "tasks.jsonl").read_text()
    bad = dataclasses.replace(spec(), controller=ControllerSpec("lqr", {"Qq": 1.0},
                                                                x0=NEAR_TOP))
    with pytest.raises(OptionError, match="Qq"):
        run_benchmark(bad, tmp_path, progress=False, fresh=True)
    assert (tmp_path / "tasks.jsonl").read_text() == old  # nothing lost
    assert not (tmp_path / "tasks.jsonl.bak").exists()
    run_benchmark(spec(), tmp_path, progress=False, fresh=True, max_tasks=3)
    assert (tmp_path / "tasks.jsonl.bak").read_text() == old
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", spec())) == 3  # started over


def test_controller_cache_tells_nominal_models_apart():
    # two specs that differ only in the nominal variant get their own controllers
    from pendulab.benchmark.tasks import benchmark_controller

    ideal = spec()
    full = dataclasses.replace(ideal, protocol=ideal.protocol.with_changes(nominal_variant=0))
    assert benchmark_controller(ideal) is benchmark_controller(ideal)
    assert benchmark_controller(full) is not benchmark_controller(ideal)
    assert benchmark_controller(full).params == full.nominal_params()


def test_leaderboard_study_runs_each_benchmark_once():
    from pendulab.benchmark.study import study_specs

    for protocol, n in (("paper", 20), ("v1", 10), ("v2", 10)):
        keys = [s.key for s in study_specs(protocol)]
        assert len(keys) == len(set(keys)) == n


def test_result_json_round_trip_keeps_the_protocol(tmp_path):
    # the tests' protocol is a changed copy of "paper": result.json must rebuild that one
    from pendulab.benchmark import BenchmarkResult
    from pendulab.errors import DataFormatError

    result = run_benchmark(spec(), progress=False, max_tasks=12)
    path = result.to_json(tmp_path / "result.json")
    back = BenchmarkResult.from_json(path)
    assert back.protocol == result.protocol
    assert back.protocol.version == result.protocol.version != get_protocol("paper").version
    assert back.score == result.score and back.to_dict()["counts"] == result.to_dict()["counts"]
    assert back.info["controller_options"] == {"Q": [10, 10, 1, 1], "R": 1.0}
    data = json.loads(path.read_text())
    data["protocol_spec"]["cost_R"] = 2.0  # edited by hand: no longer the recorded version
    path.write_text(json.dumps(data))
    with pytest.raises(DataFormatError, match="is not"):
        BenchmarkResult.from_json(path)


def test_checkpoint_of_another_benchmark_is_refused(tmp_path):
    from pendulab.errors import OptionError

    run_benchmark(spec(1), tmp_path, progress=False, max_tasks=3)
    with pytest.raises(OptionError, match="belongs to another benchmark"):
        run_benchmark(spec(2), tmp_path, progress=False)


def test_wall_time_adds_up_over_resumed_sessions(tmp_path):
    s = spec()
    first = run_benchmark(s, tmp_path, progress=False, max_tasks=7)
    assert first.info["sessions"] == 1 and not first.info["complete"]
    assert first.info["wall_time_total"] == pytest.approx(first.info["wall_time"])
    second = run_benchmark(s, tmp_path, progress=False)
    assert second.info["complete"] and second.info["sessions"] == 2
    assert second.info["wall_time_total"] == pytest.approx(first.info["wall_time"]
                                                           + second.info["wall_time"])
    assert second.info["task_time"] == pytest.approx(sum(t.wall_time for t in second.tasks))
    again = run_benchmark(s, tmp_path, progress=False)  # nothing left to run: no new session
    assert again.info["sessions"] == 2
    lines = (tmp_path / "tasks.jsonl").read_text().splitlines()
    assert sum('"session"' in line for line in lines) == 2
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", s)) == len(make_tasks(s.protocol))
    assert _rows(second) == _rows(run_benchmark(s, progress=False))


def test_figures_label_the_varied_quantity_and_mark_failures(tmp_path):
    from matplotlib.colors import to_hex

    from pendulab.viz.benchmark import plot_category_scores, plot_relative_costs

    result = run_benchmark(spec(), progress=False)
    fig = plot_relative_costs(result)
    axes = {ax.get_title().split(" (")[0]: ax for ax in fig.axes if ax.get_title()}
    assert axes["m2"].get_xlabel() == "m2 / nominal"
    assert axes["delay"].get_xlabel() == "delay (s)"
    assert axes["torque_noise"].get_xlabel() == "torque noise std (N m)"
    assert all(ax.get_ylabel() == "J / J_nominal" for ax in axes.values())
    crit = result.criteria()
    # one background per value and variant, red where it failed, green where it counted
    colours = {name: [to_hex(p.get_facecolor()) for p in ax.patches] for name, ax in axes.items()}
    for name in axes:
        c = crit[name]
        ok = [v for variant in c.variants for v in c.level_success[variant]]
        assert len(colours[name]) == len(ok)
        assert colours[name].count("#f08080") == len(ok) - sum(ok)
        assert colours[name].count("#7fc97f") == sum(ok)
    assert sum(c.count("#f08080") for c in colours.values()) > 0
    # the design model's value is marked: 1 for a relative parameter, no delay, k_resp 1
    marks = {name: [line.get_xdata()[0] for line in ax.lines if line.get_linestyle() == ":"]
             for name, ax in axes.items()}
    assert marks["m2"] == [1.0] and marks["delay"] == [0.0]
    assert marks["torque_response"] == [1.0]
    plot_relative_costs(result, tmp_path / "r.png")
    plot_category_scores([result], tmp_path / "c.png")
    for name in ("r.png", "c.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_study_writes_every_benchmark_and_a_summary(tmp_path):
    from pendulab.benchmark.study import benchmark_folder, run_study

    specs = [spec(), dataclasses.replace(spec(), robot="acrobot")]
    results = run_study(tmp_path, specs=specs, progress=False, figures=False)
    summary = json.loads((tmp_path / "result.json").read_text())
    assert summary["command"] == "study" and summary["seed"] == 3
    assert summary["protocol_version"] == specs[0].protocol.version
    assert [b["folder"] for b in summary["benchmarks"]] == [benchmark_folder(s) for s in specs]
    table = (tmp_path / "table.md").read_text().splitlines()[2:]
    for b, r, row in zip(summary["benchmarks"], results, table, strict=True):
        assert b["score"] == r.score and b["robot"] in row
        assert f"{b['successes']}/{b['total']}" in row  # the table's total column
        assert (tmp_path / b["folder"] / "result.json").is_file()
