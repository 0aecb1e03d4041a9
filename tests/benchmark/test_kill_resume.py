"""Kill ``pendulab benchmark``, ``pendulab study`` and ``pendulab leaderboard`` (SIGKILL,
SIGTERM) while tasks run, resume, and get the uninterrupted results; no worker outlives its
parent. (Each test starts
one process: loading the compiled kernels takes most of its time.)"""

import dataclasses
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pendulab.benchmark import load_checkpoint, run_benchmark
from pendulab.benchmark.leaderboard import LeaderboardSpec, run_leaderboard
from pendulab.benchmark.study import benchmark_folder, run_study

from .test_runner import NEAR_TOP, spec

psutil = pytest.importorskip("psutil")

TESTS = str(Path(__file__).resolve().parents[1])

# The real CLI on the tests' small protocol (as "paper"), each task slowed down by DELAY s
# (a sleep: the numbers do not change) so that a signal can arrive while tasks run.
DRIVER = """
import dataclasses, functools, sys, time
sys.path.insert(0, {tests!r})
from benchmark.test_runner import spec
import pendulab.benchmark.protocol as protocol
import pendulab.benchmark.runner as runner
import pendulab.benchmark.study as study
from pendulab.cli.main import main

if sys.argv[2] != "leaderboard":  # the leaderboard runs its own (community) protocol
    specs = [spec(), dataclasses.replace(spec(), robot="acrobot")]
    protocol.PROTOCOLS["paper"] = specs[0].protocol
    study.study_specs = lambda *a, **k: specs
    study.run_study = functools.partial(study.run_study, figures=False)
delay, run_task = float(sys.argv[1]), runner.run_task
def slow(spec_, task):
    time.sleep(delay)
    return run_task(spec_, task)
runner.run_task = slow
sys.exit(main(sys.argv[2:]))
"""


def _argv(command, out, workers):
    if command == "study":
        return ["study", "--workers", str(workers), "--out", str(out)]
    s = spec()
    return ["benchmark", "--robot", s.robot, "--params", s.model, "--controller", "lqr",
            "--controller-options", json.dumps(s.controller.options),
            "--x0", " ".join(repr(v) for v in NEAR_TOP), "--seed", str(s.seed),
            "--workers", str(workers), "--no-figures", "--out", str(out)]


def _specs(command):
    return [spec(), dataclasses.replace(spec(), robot="acrobot")] if command == "study" \
        else [spec()]


def _run(argv, delay):
    return subprocess.Popen([sys.executable, "-c", DRIVER.format(tests=TESTS), str(delay),
                             *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _task_lines(path: Path) -> int:
    try:
        return sum('"index"' in line for line in path.read_text().splitlines())
    except FileNotFoundError:
        return 0


@pytest.fixture(scope="module")
def uninterrupted():
    """``(index, success, cost)`` of every task and the score of each benchmark, run in one
    go, by folder name."""
    results = {benchmark_folder(s): run_benchmark(s, progress=False) for s in _specs("study")}
    return {name: ([(t.index, t.success, t.cost) for t in r.tasks], r.score)
            for name, r in results.items()}


@pytest.mark.parametrize("command,sig,workers", [
    ("benchmark", signal.SIGTERM, 2), ("benchmark", signal.SIGKILL, 2),
    ("study", signal.SIGTERM, 1), ("study", signal.SIGKILL, 2)])
def test_killed_and_resumed_gives_the_uninterrupted_result(tmp_path, uninterrupted, command,
                                                           sig, workers):
    specs = _specs(command)
    folders = [tmp_path / benchmark_folder(s) if command == "study" else tmp_path
               for s in specs]
    first = folders[0] / "tasks.jsonl"
    proc = _run(_argv(command, tmp_path, workers), delay=0.05)
    deadline = time.monotonic() + 120
    while _task_lines(first) < 10:  # some tasks done, most not
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no tasks finished in 120 s"
        time.sleep(0.01)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) == (workers if workers > 1 else 0)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    gone, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, f"workers {[p.pid for p in alive]} outlived their parent"
    n_done = _task_lines(first)
    assert 10 <= n_done < len(uninterrupted[benchmark_folder(specs[0])][0])
    if sig == signal.SIGTERM:
        assert proc.returncode == 143, err
        assert err.strip().splitlines()[-1] == "pendulab: terminated"
        assert "Traceback" not in err
        last = json.loads(first.read_text().splitlines()[-1])
        assert last["session"]["tasks"] == n_done  # the session was recorded
    else:
        assert proc.returncode == -signal.SIGKILL

    # resume in this process (its compiled kernels are loaded: a new process takes seconds)
    if command == "study":
        results = run_study(tmp_path, specs=specs, progress=False, figures=False)
    else:
        results = [run_benchmark(specs[0], tmp_path, progress=False)]
    for s, folder, resumed in zip(specs, folders, results, strict=True):
        rows, score = uninterrupted[benchmark_folder(s)]
        assert [(t.index, t.success, t.cost) for t in resumed.tasks] == rows
        assert resumed.score == score and resumed.info["complete"]
        # a SIGTERM records the session it ends, a SIGKILL cannot
        recorded = 1 if s is specs[0] and sig == signal.SIGTERM else 0
        assert resumed.info["sessions"] == recorded + 1
        done = load_checkpoint(folder / "tasks.jsonl", s)
        assert [(t.index, t.success, t.cost) for t in (done[i] for i in sorted(done))] == rows


# The leaderboard's robustness board (723 runs of the LQR; the acrobot from hanging)
BOARD = LeaderboardSpec(boards=("robustness-v2",), robots=("acrobot",), controllers=("lqr",))
BOARD_ARGV = ["leaderboard", "--boards", "robustness-v2", "--robot", "acrobot",
              "--controllers", "lqr", "--no-figures", "--no-animation"]


def _rows(out: Path) -> dict[str, list[dict]]:
    """The task records of every robustness run under ``out`` in task order, without their
    wall times (workers finish out of order)."""
    return {str(p.relative_to(out)): sorted(
                ({k: v for k, v in json.loads(line).items() if k != "wall_time"}
                 for line in p.read_text().splitlines() if line.startswith('{"index"')),
                key=lambda row: row["index"])
            for p in sorted((out / "runs").rglob("tasks.jsonl"))}


@pytest.mark.parametrize("sig,workers", [(signal.SIGTERM, 1), (signal.SIGKILL, 2)])
def test_killed_and_resumed_leaderboard_gives_the_uninterrupted_board(tmp_path, sig, workers):
    out = tmp_path / "site"
    proc = _run([*BOARD_ARGV, "--workers", str(workers), "--out", str(out)], delay=0.05)
    deadline = time.monotonic() + 120
    tasks = out / "runs" / "robustness-v2" / "lqr_acrobot_design_C.1_model_1.0" / "tasks.jsonl"
    while _task_lines(tasks) < 10:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no runs finished in 120 s"
        time.sleep(0.01)
    children = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    _, alive = psutil.wait_procs(children, timeout=10)
    assert not alive, f"workers {[p.pid for p in alive]} outlived their parent"
    if sig == signal.SIGTERM:
        assert proc.returncode == 143, err
        assert err.strip().splitlines()[-1] == "pendulab: terminated"
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    assert 10 <= _task_lines(tasks) < 723
    assert not (out / "index.html").exists()  # the site is written only by a whole run

    resumed = run_leaderboard(BOARD, out, progress=False)
    fresh = run_leaderboard(BOARD, tmp_path / "fresh", progress=False)
    assert _rows(out) == _rows(tmp_path / "fresh")
    assert [len(rows) for rows in _rows(out).values()] == [723]
    assert [t.to_dict() for t in resumed.tables] == [t.to_dict() for t in fresh.tables]
