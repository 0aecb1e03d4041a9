"""The examples under ``examples/``: list them and run one (the docs gallery and the tests).

Every example takes ``--out DIR`` and writes its figure (PNG) there; with the environment
variable ``PENDULAB_EXAMPLES_FAST=1`` it runs a smaller version of itself (a smoke run).
:data:`SMOKE_ARGS` holds the extra options an example needs for that, :data:`REQUIRES` the
optional module without which it cannot run.
"""

from __future__ import annotations

import importlib.util
import os
import resource
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: Extra options of an example's smoke run.
SMOKE_ARGS: dict[str, list[str]] = {
    "train_sac_pendubot": ["--steps", "2500", "--envs", "2", "--dt", "0.01"]}
#: The optional module an example needs.
REQUIRES: dict[str, str] = {"train_sac_pendubot": "stable_baselines3"}


@dataclass
class Run:
    """One example's run: its figures, printed output, wall and CPU time (s)."""

    name: str
    figures: list[Path]
    output: str
    seconds: float
    cpu_seconds: float = 0.0


def examples() -> list[Path]:
    """The example scripts, in name order (files starting with ``_`` are helpers)."""
    return sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("_"))


def missing_requirement(name: str) -> str | None:
    """The optional module example ``name`` needs and this environment lacks, if any."""
    module = REQUIRES.get(name)
    return module if module and importlib.util.find_spec(module) is None else None


def title(path: Path) -> str:
    """The first line of an example's docstring."""
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text())) or path.stem
    return doc.strip().splitlines()[0].rstrip(".")


def run(path: Path, out: Path, fast: bool = True, timeout: float = 900.0) -> Run:
    """Run example ``path`` with ``--out out`` (a smoke run when ``fast``); raise on failure.

    The printed output is also kept in ``out/output.txt``.
    """
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, MPLBACKEND="Agg",
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    args = [sys.executable, str(path), "--out", str(out)]
    if fast:
        env["PENDULAB_EXAMPLES_FAST"] = "1"
        args += SMOKE_ARGS.get(path.stem, [])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(args, env=env, capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    if proc.returncode != 0:
        raise RuntimeError(f"example {path.name} failed ({proc.returncode}):\n"
                           f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    (out / "output.txt").write_text(proc.stdout)
    return Run(path.stem, sorted(out.glob("*.png")), proc.stdout, seconds, cpu)
