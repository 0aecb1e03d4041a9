"""A plug-in controller in a file of its own runs in swingup, simulate, benchmark (worker
processes), score and rig run, without touching the package."""

from __future__ import annotations

import json
import multiprocessing
import textwrap
from concurrent.futures import ProcessPoolExecutor

import pytest

from pendulab.benchmark import BenchmarkSpec, ControllerSpec, Criterion, run_benchmark
from pendulab.benchmark import protocol as protocol_module
from pendulab.cli import benchmark as benchmark_cli
from pendulab.cli.main import main

PLUGIN = textwrap.dedent('''
    """A user's controller: PD on the active joint towards the upright, saturated."""
    import numpy as np
    from pendulab.control import ControllerRecord, RunSettings


    class UprightPD:
        def __init__(self, params, kp, kd):
            self.robot = params.robot
            self.sel, self.limit = params.selection, params.torque_limit
            self.kp, self.kd = kp, kd

        def reset(self):
            pass

        def __call__(self, t, x):
            e = np.array([x[0] - np.pi, x[1]])
            u = -self.kp * e - self.kd * np.asarray(x)[2:]
            return np.clip(u, -self.limit, self.limit) * self.sel


    def make(params, kp=2.0, kd=0.3):
        return UprightPD(params, kp, kd)


    RECORD = ControllerRecord("upright-pd", make, "PD towards the upright",
                              x0=(3.0, 0.1, 0.0, 0.0), timing=RunSettings(0.4, 0.005), dt=0.005)
''')


@pytest.fixture
def plugin(tmp_path):
    path = tmp_path / "user_controller.py"
    path.write_text(PLUGIN)
    return path


def tiny_protocol():
    """The paper protocol cut to 2 criteria of 2 values (5 tasks), timed by the controller."""
    paper = protocol_module.get_protocol("paper")
    crit = tuple(Criterion(c.name, c.category, c.kind, c.values[:2], c.quantity, c.relative)
                 for c in paper.criteria if c.name in ("m2", "delay"))
    return paper.with_changes(criteria=crit)


def test_plugin_in_swingup_and_simulate(plugin, tmp_path):
    spec = f"{plugin}:RECORD"
    out = tmp_path / "swingup"
    assert main(["swingup", "--controller", spec, "--controller-options", '{"kp": 3.0}',
                 "--t-final", "0.5", "--no-animation", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["controller"] == spec and r["controller_options"] == {"kp": 3.0}
    assert r["x0"] == [3.0, 0.1, 0.0, 0.0] and r["dt"] == 0.005  # the record's
    out = tmp_path / "simulate"
    assert main(["simulate", "--controller", f"{plugin}:make", "--t-final", "0.2",
                 "--no-animation", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["x0"] == [0.0, 0.0, 0.0, 0.0]  # a plain factory's record starts hanging


def test_plugin_in_benchmark_with_worker_processes(plugin, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(benchmark_cli, "load_protocol", lambda name: tiny_protocol())
    out = tmp_path / "bench"
    assert main(["benchmark", "--robot", "acrobot", "--controller", f"{plugin}:RECORD",
                 "--workers", "2", "--no-figures", "--out", str(out)]) == 0
    assert f"{plugin}:RECORD acrobot M1: score " in capsys.readouterr().out
    rows = [json.loads(line) for line in (out / "tasks.jsonl").read_text().splitlines()]
    tasks = [r for r in rows[1:] if "index" in r]
    assert len(tasks) == 5 and all(t["error"] is None for t in tasks)
    assert json.loads((out / "result.json").read_text())["controller"] == \
        f"{plugin}:RECORD"


def test_plugin_benchmark_workers_resolve_the_spec_themselves(plugin):
    """Spawned workers share nothing with this process: they load the plug-in file from the
    spec string the task carries; their results are those of a serial run."""
    spec = BenchmarkSpec(tiny_protocol(), "acrobot", "M1",
                         ControllerSpec(f"{plugin}:RECORD", {"kd": 0.5}, x0=(3.0, 0.1, 0.0, 0.0)))
    serial = run_benchmark(spec, progress=False)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        spawned = run_benchmark(spec, executor=ex, progress=False, chunk_size=1)
    rows = lambda res: [(t.index, t.success, t.cost, t.error) for t in res.tasks]  # noqa: E731
    assert rows(spawned) == rows(serial) and len(rows(serial)) == 5


def test_plugin_in_score(plugin, tmp_path, capsys):
    out = tmp_path / "score"
    assert main(["score", "--robot", "acrobot", "--controller", f"{plugin}:make",
                 "--protocol", "v1", "--out", str(out)]) == 0
    r = json.loads((out / "result.json").read_text())
    assert r["controller"] == f"{plugin}:make" and r["score"] == 0.0  # PD cannot swing up
    assert "v1 score of" in capsys.readouterr().out


def test_plugin_in_rig_run(plugin, tmp_path, capsys):
    pytest.importorskip("can")
    assert main(["rig", "run", "--robot", "pendubot", "--controller", f"{plugin}:make",
                 "--controller-options", '{"kd": 0.2}', "--x0", "3.09 0.05 0 0",
                 "--t-final", "0.3", "--rate", "250", "--brake-time", "0.05", "--watchdog",
                 "0.5", "--max-overruns", "1000", "--no-plot", "--out", str(tmp_path)]) == 0
    assert "completed: t_final reached" in capsys.readouterr().out
    meta = json.loads((tmp_path / "result.json").read_text())["metadata"]
    assert meta["controller_name"] == f"{plugin}:make"
    assert meta["controller_options"] == {"kd": 0.2}


@pytest.mark.parametrize("argv", [
    ["benchmark", "--robot", "acrobot", "--controller", "tvlqr"],
    ["score", "--robot", "acrobot", "--controller", "ilqr-mpc-free"],
    ["swingup", "--controller", "tvlqr"],
    ["simulate", "--controller", "zero"],
    ["rig", "run", "--controller", "zero"],
])
def test_unknown_controller_options_are_refused_before_any_work(argv, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(argv + ["--controller-options", '{"q": 1}', "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "takes no option 'q'; its options: " in err and err.count("\n") == 1
    assert not (out / "result.json").exists()


def test_missing_plugin_file_is_one_line(tmp_path, capsys):
    for argv in (["swingup"], ["benchmark", "--robot", "acrobot"], ["study", "--controllers"]):
        flag = [] if argv[0] == "study" else ["--controller"]
        assert main(argv + flag + [f"{tmp_path}/none.py:make", "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert "none.py does not exist" in err and err.count("\n") == 1


def test_plugin_in_study(plugin, tmp_path, monkeypatch):
    from pendulab.benchmark import study

    monkeypatch.setattr(study, "load_protocol", lambda name: tiny_protocol())
    out = tmp_path / "study"
    assert main(["study", "--controllers", f"{plugin}:RECORD", "--robots", "acrobot",
                 "--models", "M1", "--out", str(out)]) == 0
    assert (out / "user_controller.py_RECORD_acrobot_M1" / "tasks.jsonl").is_file()
    summary = json.loads((out / "result.json").read_text())["benchmarks"]
    assert [b["controller"] for b in summary] == [f"{plugin}:RECORD"]
