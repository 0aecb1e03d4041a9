"""The main job end to end: ``pendulab swingup`` (default options, animation included).

Each run is a fresh process, as a user runs it; printed: the median wall time and the median
CPU time (user + sys of the process; on a shared machine the wall time also measures the
other users), and the run's own split (controller build, simulation) from its result.json.

- warm: the numba cache and the nominal's cache filled (one untimed run first);
- cold: each run with an empty numba cache (``NUMBA_CACHE_DIR`` a fresh folder; the nominal
  stays cached, as after a source edit), or with ``--cold all`` an empty
  ``PENDULAB_CACHE`` (a first run after installing: the nominal's iLQR too).

    python benchmarks/main_job.py [--src SRC] [--repeats 3] [--only warm|cold] [--cold all]

``--src`` picks the pendulab sources (default: this checkout's ``src``), so the same script
measures another checkout (before/after).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import _common  # noqa: F401  (pins BLAS threads)

HERE = Path(__file__).resolve().parent


def run_once(src: Path, env_extra: dict[str, str], out: Path,
             args: list[str]) -> dict[str, float | bool]:
    """One ``pendulab swingup`` in a fresh process: wall and CPU seconds, the run's split."""
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg", **env_extra)
    if "NUMBA_CACHE_DIR" not in env_extra:
        env.pop("NUMBA_CACHE_DIR", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pendulab.cli.main", "swingup", "--out",
                           str(out), *args], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"swingup failed ({proc.returncode}): {proc.stderr.strip()[-400:]}")
    timing = json.loads((out / "result.json").read_text())["timing"]
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "build_s": timing["controller_build_s"],
            "sim_s": timing["simulation_s"], "notice": "first run:" in proc.stderr}


def summarise(label: str, runs: list[dict]) -> None:
    med = {k: statistics.median(float(r[k]) for r in runs)
           for k in ("wall_s", "cpu_s", "build_s", "sim_s")}
    walls = ", ".join(f"{r['wall_s']:.1f}" for r in runs)
    print(f"{label:5s} wall {med['wall_s']:6.1f} s (runs {walls})  cpu {med['cpu_s']:6.1f} s  "
          f"build {med['build_s']:5.1f} s  simulate {med['sim_s']:5.1f} s  "
          f"notice shown {sum(bool(r['notice']) for r in runs)}/{len(runs)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--src", type=Path, default=HERE.parent / "src")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--only", choices=["warm", "cold"], default=None)
    parser.add_argument("--cold", choices=["numba", "all"], default="numba")
    parser.add_argument("swingup_args", nargs="*", help="extra swingup options (after --)")
    opts = parser.parse_args()
    print(f"pendulab swingup from {opts.src}; {os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.1f}; medians of {opts.repeats}")
    with tempfile.TemporaryDirectory(prefix="main_job_") as tmp:
        root = Path(tmp)
        if opts.only in (None, "warm"):
            run_once(opts.src, {}, root / "out", opts.swingup_args)  # fills the caches
            summarise("warm", [run_once(opts.src, {}, root / "out", opts.swingup_args)
                               for _ in range(opts.repeats)])
        if opts.only in (None, "cold"):
            runs = []
            for k in range(opts.repeats):
                cache = root / f"cold{k}"
                if opts.cold == "all":
                    extra = {"PENDULAB_CACHE": str(cache)}
                else:
                    extra = {"NUMBA_CACHE_DIR": str(cache / "numba" / "fresh")}
                runs.append(run_once(opts.src, extra, root / "out", opts.swingup_args))
                shutil.rmtree(cache, ignore_errors=True)
            summarise("cold", runs)


if __name__ == "__main__":
    main()
