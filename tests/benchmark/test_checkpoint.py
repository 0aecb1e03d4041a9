"""Checkpoints keyed by values, damaged checkpoints, the folder lock, seeds."""

import dataclasses
import json
import os
import subprocess
import sys

import pytest

from pendulab import params as P
from pendulab.benchmark import BenchmarkSpec, ControllerSpec, load_checkpoint, run_benchmark
from pendulab.benchmark.checkpoint import Checkpoint
from pendulab.benchmark.lock import LOCK_FILE, folder_lock
from pendulab.errors import DataFormatError, OptionError

from .test_runner import NEAR_TOP, _rows, spec


@pytest.fixture(scope="module")
def partial_checkpoint(tmp_path_factory):
    """The lines of a checkpoint of ``spec()`` with 6 finished tasks."""
    out = tmp_path_factory.mktemp("partial")
    run_benchmark(spec(), out, progress=False, max_tasks=6)
    return (out / "tasks.jsonl").read_bytes().splitlines()


def _task_row(lines, **changes):
    return json.dumps(dict(json.loads(lines[2]), **changes)).encode()


CORRUPT = {  # name: (lines -> file content, what the message says)
    "header mid-file": (lambda ls: b"\n".join(ls[:3] + [ls[0]] + ls[3:]) + b"\n",
                        "line 4 is a second header"),
    "a number": (lambda ls: b"\n".join(ls[:3] + [b"42"] + ls[3:]) + b"\n", "line 4 is 42"),
    "a list": (lambda ls: b"\n".join(ls[:3] + [b"[1,2]"] + ls[3:]) + b"\n",
               r"line 4 is \[1, 2\]"),
    "an incomplete record": (lambda ls: b"\n".join(ls[:3] + [b'{"index": 3}'] + ls[3:]) + b"\n",
                             r"line 4 is not a task record \(missing fields criterion"),
    "an unknown field": (lambda ls: b"\n".join(ls[:2] + [_task_row(ls, colour=1)]) + b"\n",
                         "line 3 is not a task record .unknown field colour"),
    "another protocol's task": (lambda ls: b"\n".join(ls[:2] + [_task_row(ls, index=9999)])
                                + b"\n", "line 3 is not a task record .task 9999 is not"),
    "binary bytes": (lambda ls: b"\n".join(ls[:3] + [b"\xff\xfe\x00\x81"] + ls[3:]) + b"\n",
                     "line 4 is not text"),
    "an empty line": (lambda ls: b"\n".join(ls[:3] + [b""] + ls[3:]) + b"\n",
                      "line 4 is not JSON"),
    "binary last line": (lambda ls: b"\n".join(ls) + b"\n\x00\x01garbage",
                         "line 9 is not a record"),
    "no header": (lambda ls: b"\n".join(ls[1:]) + b"\n", "line 1 is not the header"),
}


@pytest.mark.parametrize("case", list(CORRUPT))
def test_a_damaged_checkpoint_is_refused_naming_the_line_and_fresh_keeps_it(
        tmp_path, partial_checkpoint, case):
    make, message = CORRUPT[case]
    path = tmp_path / "tasks.jsonl"
    path.write_bytes(make(partial_checkpoint))
    before = path.read_bytes()
    with pytest.raises(DataFormatError, match=message) as err:
        run_benchmark(spec(), tmp_path, progress=False)
    assert "tasks.jsonl in" in str(err.value) and "--fresh (keeps a backup)" in str(err.value)
    assert "\n" not in str(err.value)
    assert path.read_bytes() == before  # nothing written
    run_benchmark(spec(), tmp_path, progress=False, fresh=True, max_tasks=2)
    assert (tmp_path / "tasks.jsonl.bak").read_bytes() == before
    assert len(load_checkpoint(path, spec())) == 2


def test_a_directory_in_place_of_the_checkpoint_is_refused_and_fresh_moves_it(tmp_path):
    (tmp_path / "tasks.jsonl").mkdir()
    with pytest.raises(DataFormatError, match="is a directory, not a checkpoint; rerun with"):
        run_benchmark(spec(), tmp_path, progress=False)
    run_benchmark(spec(), tmp_path, progress=False, fresh=True, max_tasks=2)
    assert (tmp_path / "tasks.jsonl.bak").is_dir()
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", spec())) == 2


def test_a_torn_last_line_resumes_silently_and_is_cut_off(tmp_path, partial_checkpoint):
    path = tmp_path / "tasks.jsonl"
    path.write_bytes(b"\n".join(partial_checkpoint) + b'\n{"index": 7, "crit')
    assert len(load_checkpoint(path, spec())) == 6
    resumed = run_benchmark(spec(), tmp_path, progress=False)
    assert resumed.info["complete"]
    assert _rows(resumed) == _rows(run_benchmark(spec(), progress=False))
    for line in path.read_text().splitlines():  # the torn line is gone, every line reads
        json.loads(line)


def test_a_run_that_cannot_start_writes_no_checkpoint(tmp_path):
    bad = dataclasses.replace(spec(), controller=ControllerSpec("lqr", {"Qq": 1}, x0=NEAR_TOP))
    with pytest.raises(OptionError, match="Qq"):
        run_benchmark(bad, tmp_path, progress=False)
    assert not (tmp_path / "tasks.jsonl").exists()


def _yaml_spec(path, seed=3):
    return dataclasses.replace(spec(seed), model=str(path))


def _edit_yaml(path, **values):
    data = dict(P.load("M2").to_dict(), **values)
    path.write_text("".join(f"{k}: {v!r}\n" for k, v in data.items()))


MISMATCH = {  # name: (change of the folder's setting, message)
    "model values in the YAML file": (
        lambda d: (_edit_yaml(d / "my.yml", I2=0.06), _yaml_spec(d / "my.yml"))[1],
        r"the model changed \(I2 0.0538\d+ -> 0.06\)"),
    "controller options": (
        lambda d: dataclasses.replace(_yaml_spec(d / "my.yml"), controller=ControllerSpec(
            "lqr", {"Q": [10, 10, 1, 2], "R": 1.0}, x0=NEAR_TOP)),
        r"the controller options changed \(Q \[10, 10, 1, 1\] -> \[10, 10, 1, 2\]\)"),
    "seed": (lambda d: _yaml_spec(d / "my.yml", seed=4), r"the seed changed \(3 -> 4\)"),
    "protocol": (lambda d: dataclasses.replace(_yaml_spec(d / "my.yml"), protocol=spec(
        ).protocol.with_changes(cost_R=2.0)), r"the protocol changed \(paper-\w+ -> paper-"),
    "start state": (lambda d: dataclasses.replace(_yaml_spec(d / "my.yml"), controller=(
        dataclasses.replace(spec().controller, x0=(3.0, 0.15, 0.0, 0.0)))),
        r"the start state changed"),
}


@pytest.mark.parametrize("case", list(MISMATCH))
def test_a_checkpoint_of_other_values_is_refused_naming_the_change(tmp_path, case):
    change, message = MISMATCH[case]
    _edit_yaml(tmp_path / "my.yml")
    out = tmp_path / "out"
    run_benchmark(_yaml_spec(tmp_path / "my.yml"), out, progress=False, max_tasks=3)
    with pytest.raises(OptionError, match=message) as err:
        run_benchmark(change(tmp_path), out, progress=False)
    text = str(err.value)
    assert text.startswith(f"tasks.jsonl in {out} belongs to another benchmark: ")
    assert text.endswith("; rerun with --fresh (keeps a backup) or another --out")


def test_the_same_values_under_another_name_resume(tmp_path):
    # keyed by values: a renamed copy of the parameter file is the same benchmark, and the
    # shipped set it was copied from too
    _edit_yaml(tmp_path / "a.yml")
    run_benchmark(_yaml_spec(tmp_path / "a.yml"), tmp_path, progress=False, max_tasks=3)
    (tmp_path / "b.yml").write_text((tmp_path / "a.yml").read_text())
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", _yaml_spec(tmp_path / "b.yml"))) == 3
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", spec())) == 3


def test_a_checkpoint_of_an_older_pendulab_is_refused(tmp_path, partial_checkpoint):
    lines = list(partial_checkpoint)
    lines[0] = json.dumps({"benchmark": "0123456789abcdef", "protocol": "paper-x"}).encode()
    (tmp_path / "tasks.jsonl").write_bytes(b"\n".join(lines) + b"\n")
    with pytest.raises(OptionError, match="older pendulab that did not record the values"):
        run_benchmark(spec(), tmp_path, progress=False)


def test_the_header_holds_the_values_and_the_model_is_read_once(tmp_path, monkeypatch):
    _edit_yaml(tmp_path / "my.yml")
    s = _yaml_spec(tmp_path / "my.yml")
    loads = []
    original = P.load
    monkeypatch.setattr(P, "load", lambda *a, **k: loads.append(a) or original(*a, **k))
    run_benchmark(s, tmp_path / "out", progress=False, max_tasks=4)
    assert len(loads) == 1  # pinned: tasks do not re-read a file that may have changed
    head = json.loads((tmp_path / "out" / "tasks.jsonl").read_text().splitlines()[0])
    assert head["benchmark"] == s.key
    ident = head["identity"]
    assert ident["model"]["I2"] == P.load("M2").I2 and ident["seed"] == 3
    assert ident["controller options"] == {"Q": [10, 10, 1, 1], "R": 1.0}
    assert ident["protocol"] == s.protocol.version and ident["robot"] == "pendubot"
    assert "software version" in ident and ident["controller source"] is None


def test_a_plugin_file_is_part_of_the_identity(tmp_path):
    plugin = tmp_path / "mine.py"
    plugin.write_text("def make(params): ...\n")
    s = dataclasses.replace(spec(), controller=ControllerSpec(f"{plugin}:make"))
    before = s.identity()["controller source"]
    plugin.write_text("def make(params): return None\n")
    assert before is not None and s.identity()["controller source"] != before


def test_checkpoint_header_waits_for_the_first_records(tmp_path):
    ckpt = Checkpoint(tmp_path / "c.jsonl", {"seed": 1}, what="leaderboard")
    assert ckpt.read(dict) == ([], [])
    ckpt.close()
    assert not (tmp_path / "c.jsonl").exists()
    ckpt.append([{"index": 0}])
    ckpt.close()
    head, row = (json.loads(x) for x in (tmp_path / "c.jsonl").read_text().splitlines())
    assert head == {"leaderboard": ckpt.key, "identity": {"seed": 1}} and row == {"index": 0}
    assert Checkpoint(tmp_path / "c.jsonl", {"seed": 1}, "leaderboard").read(dict)[0] == [row]


HOLDER = """
import sys, time
from pendulab.benchmark.lock import LOCK_FILE, folder_lock
with folder_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(120)
"""


def test_a_locked_folder_is_refused_naming_the_other_process(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(tmp_path)],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(OptionError, match=rf"{tmp_path} is in use by another pendulab run "
                           rf"\(pid {holder.pid}: -c {tmp_path}\); wait for it"):
            run_benchmark(spec(), tmp_path, progress=False)
        assert not (tmp_path / "tasks.jsonl").exists()
    finally:
        holder.kill()
        holder.wait()
    assert (tmp_path / LOCK_FILE).exists()  # left by the killed holder, but no lock
    run_benchmark(spec(), tmp_path, progress=False, max_tasks=2)
    assert len(load_checkpoint(tmp_path / "tasks.jsonl", spec())) == 2
    assert not (tmp_path / LOCK_FILE).exists()


def test_the_lock_is_reentrant_in_its_thread_only(tmp_path):
    import threading

    with folder_lock(tmp_path), folder_lock(tmp_path):
        errors = []
        t = threading.Thread(target=lambda: errors.append(_try_lock(tmp_path)))
        t.start()
        t.join()
        assert "in use by another run of this process" in errors[0]
    assert not (tmp_path / LOCK_FILE).exists()  # released, and no file left behind
    with folder_lock(tmp_path):
        assert (tmp_path / LOCK_FILE).read_text().startswith(f"pid {os.getpid()}: ")


def _try_lock(folder):
    try:
        with folder_lock(folder):
            return ""
    except OptionError as exc:
        return str(exc)


def test_seeds_are_non_negative_integers_everywhere():
    import argparse

    from pendulab.cli.common import seed
    from pendulab.cli.main import build_parser

    for bad in (-1, 1.5, "3", True):
        with pytest.raises(OptionError, match="non-negative integer"):
            BenchmarkSpec(spec().protocol, "pendubot", "M2", ControllerSpec("lqr"), bad)
    for text in ("-1", "1.5", "x", ""):
        with pytest.raises(argparse.ArgumentTypeError, match="non-negative integer"):
            seed(text)
    assert seed("7") == 7

    def seed_types(parser):
        for action in parser._actions:
            if "--seed" in action.option_strings:
                yield parser.prog, action.type
            if isinstance(action.choices, dict):  # the subcommands
                for sub in action.choices.values():
                    yield from seed_types(sub)

    found = dict(seed_types(build_parser()))
    assert len(found) >= 8 and set(found.values()) == {seed}, found


def test_a_negative_seed_leaves_no_checkpoint(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", "benchmark", "--robot",
                           "pendubot", "--controller", "lqr", "--seed", "-1", "--out",
                           str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "--seed: expected a non-negative integer" in proc.stderr
    assert "Traceback" not in proc.stderr and not (tmp_path / "tasks.jsonl").exists()
