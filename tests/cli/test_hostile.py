"""Every option of every command, fed hostile values (issue 17's walking test).

The commands and their options are read from the argparse parsers themselves (a new option is
walked without touching this file). Each option gets values from a table chosen by its type
(negative, zero, NaN, inf, huge, empty, wrong type, missing or unwritable paths); every run
must end with exit code 0, 1 or 2, print no traceback, give a one-line error without Python
wording, and, when it fails, leave the ``--out`` folder of an earlier good run as it was.

Each command runs in-process with cheap base arguments (tiny run lengths, small grids, one
benchmark task), so a hostile value that is accepted does not start a long job; every run has
a time limit, and a run beyond it fails the test naming the option and value.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import shutil
import signal
import subprocess
import sys
import time
import traceback
from functools import partial
from pathlib import Path

import pytest

from pendulab.cli.main import build_parser, main

#: Seconds one run may take (an accepted value runs the cheap base command).
TIME_LIMIT = 60.0
#: Cheap base arguments per command; OUT is the output folder, CSV / STEPS recordings.
BASE = {
    ("params", "show"): ["M1"],
    ("params", "list"): [],
    ("simulate",): ["--t-final", "0.02", "--no-animation", "--out", "OUT"],
    ("swingup",): ["--controller", "pfl", "--t-final", "0.02", "--no-animation",
                   "--out", "OUT"],
    ("benchmark",): ["--robot", "acrobot", "--controller", "pfl", "--no-figures",
                     "--out", "OUT"],
    ("score",): ["--robot", "acrobot", "--controller", "lqr", "--out", "OUT"],
    ("leaderboard",): ["--robot", "acrobot", "--boards", "sim-v2", "--controllers", "lqr",
                       "--no-animation", "--out", "OUT"],
    ("study",): ["--controllers", "pfl", "--robots", "acrobot", "--models", "M1",
                 "--out", "OUT"],
    ("tune",): ["--controller", "lqr", "--budget", "4", "--t-final", "0.05", "--quiet",
                "--out", "OUT"],
    ("sysid", "excite"): ["--period", "2", "--harmonics", "2", "--dt", "0.01",
                          "--out", "OUT"],
    ("sysid", "fit"): ["CSV", "--out", "OUT"],
    ("sysid", "friction"): ["STEPS", "--joints", "2", "--out", "OUT"],
    ("rig", "run"): ["--t-final", "0.02", "--no-plot", "--out", "OUT"],
    ("rig", "check"): [],
    ("check-controller",): ["lqr", "--robot", "acrobot"],
    ("roa",): ["--n-samples", "200", "--n-verify", "4", "--t-final", "0.2", "--no-plot",
               "--out", "OUT"],
    ("design",): ["--robot", "acrobot", "--grid", "2", "--max-evals", "0", "--n-samples",
                  "200", "--n-verify", "2", "--t-final", "0.2", "--no-progress",
                  "--out", "OUT"],
}
#: Hostile values by the option's type.
NUMBERS = ["-1", "0", "nan", "inf", "-inf", "1e300", "abc", ""]
INTEGERS = ["-1", "0", "1000000000000", "abc", ""]
TEXT = ["", "nope", "MISSING", "DIR", "BADYAML", "{"]
PATHS = ["FILE", "FILE/sub", "/proc", ""]
DATA = ["MISSING", "DIR", "EMPTY", "BADYAML", "BINARY"]
#: Known failures, each with the reason (none at present: every hostile value is handled).
KNOWN: dict[tuple, str] = {}
#: Messages that speak Python to a user of the command line.
PYTHON_WORDING = re.compile(r"\b(pass|try|use) \w+=|np\.\w+\(|\bkwargs?\b")


def leaf_parsers(parser: argparse.ArgumentParser, path: tuple = ()):
    """``(command path, parser)`` of every runnable command, nested actions included."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, sub in subs[0].choices.items():
        yield from leaf_parsers(sub, (*path, name))


def hostile_values(action: argparse.Action) -> list[str]:
    """The table of values for one option (empty: a flag, which takes none)."""
    if action.nargs == 0:
        return []
    if action.choices is not None:
        return ["nope"]
    name = (action.option_strings or [action.dest])[-1]
    if name == "--out":
        return PATHS
    if action.dest in ("data", "name") or name in ("--params", "--plant", "--base",
                                                   "--controller-params"):
        return DATA + (["nope"] if name.startswith("--") else [])
    kind = getattr(action.type, "__qualname__", "")
    if action.type is int:
        return INTEGERS
    if action.type is float or "floats" in kind:
        return NUMBERS
    return TEXT


def width(action: argparse.Action) -> int:
    """How many words one value of the option takes."""
    if isinstance(action.nargs, int):
        return action.nargs
    if "floats" in getattr(action.type, "__qualname__", "") and isinstance(action.default, list):
        return len(action.default) if action.nargs is None else 1
    return 1


def cases():
    for path, parser in leaf_parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
                continue
            for value in hostile_values(action):
                name = (action.option_strings or [action.dest])[-1]
                case = (path, name, value)
                marks = [pytest.mark.xfail(reason=KNOWN[case], strict=False)] \
                    if case in KNOWN else []
                yield pytest.param(path, action, value, marks=marks,
                                   id=f"{' '.join(path)} {name}={value!r}")


class Hung(BaseException):
    """Raised in a run that took longer than :data:`TIME_LIMIT`."""


def _alarm(signum, frame):
    raise Hung


def run_cli(argv: list[str], limit: float | None = TIME_LIMIT) -> tuple[int, str]:
    """Run the command in this process: ``(exit code, problem or '')``."""
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, limit or 0)
    start = time.perf_counter()
    try:
        code, problem = main(argv), ""
    except SystemExit as exc:  # argparse
        code, problem = (exc.code if isinstance(exc.code, int) else 2), ""
    except Hung:
        code, problem = -1, f"still running after {time.perf_counter() - start:.0f} s"
    except BaseException:  # noqa: BLE001 - the test's subject
        code, problem = -1, "traceback:\n" + traceback.format_exc()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return code, problem


def digest(folder: Path) -> dict[str, str]:
    """Hash of every file under ``folder`` (by relative path)."""
    return {str(p.relative_to(folder)): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def fixtures(tmp_path_factory) -> dict[str, Path]:
    """Files the placeholders of :data:`BASE` and the value tables stand for."""
    from pendulab import params as P
    from pendulab import sysid

    root = tmp_path_factory.mktemp("hostile")
    m1 = P.load("M1", robot="full")
    design = sysid.design_excitation(m1, period=4.0, harmonics=3, seed=0)
    sysid.synthetic_recording(m1, design.trajectory, 8.0, 200.0, seed=1).to_csv(root / "rec.csv")
    steps = sysid.VelocitySteps([1.0, -1.0, 3.0, -3.0], joint=1, hold=2.0, ramp=0.5)
    sysid.synthetic_recording(m1.replace(b2=0.01), steps, steps.duration, 200.0,
                              seed=3).to_csv(root / "steps.csv")
    (root / "file").write_text("not a directory\n")
    (root / "empty.csv").write_text("")
    (root / "bad.yml").write_text("m1: [0.5, 0.6\nl1: : 0.2\n")
    (root / "binary.csv").write_bytes(b"PK\x03\x04\xff\xfe\x00\x81")
    (root / "dir").mkdir()
    lines = (root / "rec.csv").read_text().splitlines()
    column = lines[0].split(",").index("vel_meas1")
    row = lines[100].split(",")
    row[column] = "1e300"
    (root / "huge.csv").write_text("\n".join([*lines[:100], ",".join(row), *lines[101:]]) + "\n")
    return {"HUGE": root / "huge.csv", "CSV": root / "rec.csv", "STEPS": root / "steps.csv",
            "FILE": root / "file",
            "EMPTY": root / "empty.csv", "BADYAML": root / "bad.yml",
            "BINARY": root / "binary.csv", "DIR": root / "dir", "MISSING": root / "missing.yml",
            "root": root}


def substitute(words: list[str], fixtures: dict[str, Path], out: Path) -> list[str]:
    table = {k: str(v) for k, v in fixtures.items()} | {"OUT": str(out)}
    result = []
    for word in words:
        head, sep, tail = word.partition("/")
        result.append(table[head] + sep + tail if head in table else word)
    return result


@pytest.fixture(autouse=True)
def cheap_runs(monkeypatch):
    """One task per benchmark (an accepted value must not start 883 simulations), and
    figures built but not rendered (rendering is most of a tiny run's time)."""
    from matplotlib.figure import Figure

    from pendulab.benchmark import runner, study
    from pendulab.cli import benchmark

    monkeypatch.setattr(Figure, "savefig", lambda self, path, *a, **k: Path(path).write_bytes(
        b"figure"))

    monkeypatch.setattr(benchmark, "run_benchmark", partial(runner.run_benchmark, max_tasks=1))
    monkeypatch.setattr(study, "run_benchmark",
                        partial(runner.run_benchmark, max_tasks=1, progress=False))


_GOOD: dict[tuple, Path] = {}


def good_run(path: tuple, fixtures: dict[str, Path]) -> Path:
    """A folder holding the base command's successful run (made once per command)."""
    if path not in _GOOD:  # without a time limit: the first run may compile (numba)
        out = fixtures["root"] / ("good_" + "_".join(path))
        for _ in range(2):  # a rig run may stop on a stall of a loaded machine: once more
            code, problem = run_cli([*path, *substitute(BASE[path], fixtures, out)], limit=None)
            if code == 0 and not problem:
                break
        assert code == 0 and not problem, f"the base run of {' '.join(path)} fails: {problem}"
        _GOOD[path] = out
    return _GOOD[path]


def test_every_command_has_cheap_base_arguments():
    commands = {path for path, _ in leaf_parsers(build_parser())}
    assert commands == set(BASE), "give each new command cheap base arguments in BASE"


@pytest.mark.parametrize("path,action,value", cases())
def test_hostile_value(path, action, value, fixtures, capsys, tmp_path):
    base = substitute(BASE[path], fixtures, tmp_path / "out")
    words = substitute([value], fixtures, tmp_path / "out") * width(action)
    out = None
    if "--out" in base:
        out = tmp_path / "out"
        shutil.copytree(good_run(path, fixtures), out)
        capsys.readouterr()
    before = digest(out) if out is not None else None
    if action.option_strings:
        flag = action.option_strings[-1]
        if flag in base:  # replace the base's value
            i = base.index(flag)
            del base[i:i + 1 + width(action)]
        argv = [*path, *base, flag, *words]
    else:  # a positional: the base's first positional word is replaced
        positional = [w for w in base if not w.startswith("-")][0]
        i = base.index(positional)
        argv = [*path, *base[:i], *words, *base[i + 1:]]
    code, problem = run_cli(argv)
    captured = capsys.readouterr()
    shown = f"pendulab {' '.join(argv)}"
    assert not problem, f"{shown}: {problem}"
    assert code in (0, 1, 2), f"{shown}: exit code {code}"
    text = captured.out + captured.err
    assert "Traceback" not in text, f"{shown}:\n{text}"
    if "pendulab: error: " in captured.err:
        message = captured.err.split("pendulab: error: ", 1)[1]
        assert message.strip().count("\n") == 0, f"{shown}: error over lines:\n{message}"
        assert not PYTHON_WORDING.search(message), f"{shown}: Python wording: {message}"
    if out is not None and code == 2:
        assert out.exists(), f"{shown}: removed the earlier run's folder"
        assert digest(out) == before, f"{shown}: a failed run changed --out"


#: Issue 17's cases found by hand: arguments after the command's base ones, the message.
ISSUE = [
    (("sysid", "excite"), ["--plant", "nope"], "unknown parameter set 'nope'"),
    (("sysid", "excite"), ["--period", "0"], "period must be a positive"),
    (("sysid", "excite"), ["--repeats", "1000000000"], "more than the limit of 5,000,000"),
    (("sysid", "fit"), ["--fs", "1e7"], "samples, more than the limit"),
    (("sysid", "fit"), ["--fixed", "cf1=nan"], "cf1 must be a finite number"),
    (("sysid", "fit"), ["--block", "nan"], "block must be a non-negative"),
    (("sysid", "fit"), ["--block", "-1"], "block must be a non-negative"),
    (("sysid", "fit"), ["CSV"], "the same recording is given twice"),
    (("sysid", "fit"), ["HUGE"], "the largest velocity is 1e+300"),
    (("sysid", "friction"), ["--min-duration", "nan"], "min_duration must be a finite"),
    (("tune",), ["--popsize", "0"], "popsize must be from 2"),
    (("tune",), ["--popsize", "1"], "popsize must be from 2"),
    (("tune",), ["--perturbations", "-1"], "perturbations must be a whole number >= 0"),
    (("tune",), ["--start", "0 0 0 0 0"], "{'q1': 0.0, 'q2': 0.0, 'q3': 0.0, 'q4': 0.0, "),
    (("rig", "run"), ["--cpu", "-1"], "cpu must be a CPU number"),
    (("rig", "run"), ["--reply-timeout", "0.0018", "--t-final", "1e9"], "control cycles, more"),
    (("score",), ["--controller-options", '{"Q": "abc"}'], "Q must be a number or an array"),
    (("benchmark",), ["--scheduler", "foo"], "--scheduler must be an address"),
    (("benchmark",), ["--scheduler", "tcp://127.0.0.1:1"], "cannot reach the Dask scheduler"),
    (("simulate",), ["--out", "/proc"], "the directory is not writable"),
    (("roa",), ["--params", "BADYAML"], "is not valid YAML: did not find expected ',' or ']' "
                                        "at line 2, column 3"),
]


@pytest.mark.parametrize("path,extra,message", ISSUE,
                         ids=[" ".join([*p, *e]) for p, e, _ in ISSUE])
def test_issue_17_case(path, extra, message, fixtures, capsys, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(good_run(path, fixtures), out)
    before = digest(out)
    capsys.readouterr()
    words = extra + BASE[path] if not extra[0].startswith("-") else BASE[path] + extra
    code, problem = run_cli([*path, *substitute(words, fixtures, out)])
    err = capsys.readouterr().err
    assert not problem and code == 2, problem or err
    assert message in err and err.count("\n") == 1, err
    assert digest(out) == before


def test_design_runs_the_evaluations_it_is_given(tmp_path, capsys):
    argv = [a for a in BASE[("design",)] if a != "OUT"]
    argv[argv.index("--max-evals") + 1] = "1"
    assert main(["design", *argv, str(tmp_path)]) == 0
    import json

    result = json.loads((tmp_path / "result.json").read_text())
    assert result["robots"]["acrobot"]["optimum"]["evaluations"] == 1


def test_the_default_simulate_run_succeeds(tmp_path, capsys):
    assert main(["simulate", "--no-animation", "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().out.startswith("success:")


def test_a_failed_run_leaves_no_new_folder(tmp_path, capsys):
    out = tmp_path / "new" / "run"
    assert main(["simulate", "--params", "nope", "--out", str(out)]) == 2
    assert main(["simulate", "--t-final", "0.0155", "--out", str(out)]) == 2  # not whole steps
    assert not (tmp_path / "new").exists()


#: Start-up as the console script does it; "ready" once main() is about to run (before it,
#: Python imports pendulab/__init__ and cli/main, a few ms; main imports everything else).
_START = ("import sys; from pendulab.cli.main import main; print('ready', flush=True); "
          "sys.exit(main(sys.argv[1:]))")


@pytest.mark.parametrize("delay", [0.0, 0.2, 0.5])
def test_ctrl_c_during_start_up_is_one_line(delay, tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", _START, "simulate", "--t-final", "0.02",
                             "--no-animation", "--out", str(tmp_path / "out")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert err.strip() == "pendulab: interrupted"
