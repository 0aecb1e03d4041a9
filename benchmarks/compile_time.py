"""CPU seconds numba takes to compile one kernel of the main job's first run, from scratch.

Each measurement is a fresh process with an empty ``NUMBA_CACHE_DIR``, so nothing is
loaded from a cache; it times (user + sys CPU of the process) the first call of the
kernel on small data, which compiles it and everything it calls. ``--src`` picks the
pendulab sources (default: this checkout's), so alternating two checkouts gives a
before/after on the same machine state.

    python benchmarks/compile_time.py [--src SRC] [--repeats 3] [--kernel linearize|step]

``linearize``: TVLQR's (and the iLQR's) RK4 linearisation, ``trajopt._kernels.linearize``;
``step``: the simulator's integrator step, ``dynamics.integrators.step_by_id``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import _common  # noqa: F401  (pins BLAS threads)

HERE = Path(__file__).resolve().parent

_CHILD = """
import resource, sys
import numpy as np
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
pv = tuple(np.linspace(0.1, 1.0, 19))
if sys.argv[1] == "linearize":
    from pendulab.trajopt._kernels import linearize
    X, U, F = np.full((4, 4), 0.3), np.full((4, 2), 0.1), np.empty((3, 4, 6))
    start = cpu()
    linearize(pv, 0.001, X, U, F)
else:
    from pendulab.dynamics.integrators import step_by_id
    start = cpu()
    step_by_id(1, pv, (0.1, 0.2, 0.3, 0.4), (0.5, 0.6), 0.001)
print(cpu() - start)
"""


def compile_seconds(src: Path, kernel: str) -> float:
    """CPU seconds of the kernel's first call in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory(prefix="compile_time_") as cache:
        env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=cache)
        proc = subprocess.run([sys.executable, "-c", _CHILD, kernel], env=env,
                              capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{kernel} failed: {proc.stderr.strip()[-400:]}")
    return float(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--src", type=Path, default=HERE.parent / "src")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--kernel", choices=["linearize", "step"], default="linearize")
    opts = parser.parse_args()
    runs = [compile_seconds(opts.src, opts.kernel) for _ in range(opts.repeats)]
    print(f"{opts.kernel} from {opts.src}: compile {statistics.median(runs):.2f} s CPU "
          f"(runs {', '.join(f'{r:.2f}' for r in runs)}; load {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
