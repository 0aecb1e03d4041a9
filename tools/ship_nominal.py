"""Write the shipped copy of the main job's default nominal (``control/nominals/``).

``pendulab swingup`` with its defaults stabilises the paper's iLQR swing-up of the acrobot
on M2.1; a first run after installing would compile the iLQR kernels (about a minute) to
solve it. The package ships that solution, packed (:mod:`pendulab.trajopt.packed`), as a
seed of the nominal cache (:func:`pendulab.control.swingup.cached_swingup`, found by the
problem's hash, so any other model or option still solves). Run this after a change that
alters the solution; ``tests/control/test_shipped_nominal.py`` fails until then.

    python tools/ship_nominal.py
"""

from __future__ import annotations

from pendulab.cli.swingup import default_design
from pendulab.control.swingup import SHIPPED_NOMINALS, nominal_path, nominal_trajectory
from pendulab.trajopt.packed import write_packed


def main() -> None:
    """Solve the default nominal and write it, replacing any shipped one."""
    design = default_design()
    traj = nominal_trajectory(design, cache=False)  # solved here, not read from a cache
    SHIPPED_NOMINALS.mkdir(exist_ok=True)
    for old in SHIPPED_NOMINALS.glob("*.npz"):
        old.unlink()
    path = write_packed(traj, SHIPPED_NOMINALS / f"{nominal_path(design).stem}.npz")
    print(f"{path} ({path.stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main()
