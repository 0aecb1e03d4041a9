"""The PFL presets' table in docs/control.md: swing-up time, nearby starts, perturbations.

For the paper's and the tuned presets (``make_swingup`` ``pfl`` and ``pfl-tuned``: PFL +
LQR) on the ideal models (variant 1, 5 N m), dt = 0.002 s, 20 s, success = the state stays within
``DEFAULT_EPS`` of the goal until the end (``SimResult.stays_from``):

- the time from which it stays, from ``[0.1, 0, 0, 0]``;
- successes out of the 6 starts ``STARTS``;
- successes out of 10 seeded random perturbation profiles (``GaussianPulses.random`` with
  ``numpy.random.default_rng(seed)``, seeds 0-9, the v2 defaults: pulses on both joints),
  from ``[0.1, 0, 0, 0]``.

    python benchmarks/pfl_presets.py

``--identified-grid`` ranks the gains of the acrobot M1 ``identified`` preset: a grid of
``kp, kd, ke`` (cut 5, the paper's) on the identified M1 acrobot as ``pendulab swingup`` runs
it (designed on ``b = cf = 0`` with the rotor inertia, both motors compensating, plant limit
6 N m), by successes (the state stays within ``DEFAULT_EPS`` until the end) out of
``STARTS`` and ``MORE_STARTS``, then by the latest of those times.
"""

from __future__ import annotations

import itertools
import sys

import _common  # noqa: F401  (pins BLAS threads)
import numpy as np

from pendulab import params as P
from pendulab.control.registry import controller_record
from pendulab.control.swingup import make_swingup
from pendulab.sim import DEFAULT_EPS, GaussianPulses, simulate

_PFL = controller_record("pfl")  # the paper's PFL runs: 20 s at 2 ms from [0.1, 0, 0, 0]
T_FINAL, DT, X0 = _PFL.timing.t_final, _PFL.timing.dt, list(_PFL.x0)
STARTS = ([0.1, 0, 0, 0], [0.08, 0, 0, 0], [0.12, 0, 0, 0], [0.1, 0.02, 0, 0],
          [0.1, -0.02, 0, 0], [0, 0, 0, 0])
SEEDS = range(10)
MORE_STARTS = ([0.05, 0, 0, 0], [0.15, 0, 0, 0], [0.1, 0, 0.1, 0], [0.1, 0, 0, 0.1],
               [-0.1, 0, 0, 0], [0.2, 0.05, 0, 0])
GRID = {"kp": (10.0, 15.0, 20.0, 30.0, 40.0), "kd": (4.0, 6.0, 8.0, 10.0),
        "ke": (6.0, 8.0, 12.0, 16.0)}


def evaluate(robot: str, model: str, tuned: bool) -> tuple[float | None, int, int]:
    """``(time from [0.1, 0, 0, 0] or None, starts succeeded, perturbed runs succeeded)``."""
    params = P.load(model, robot=robot, variant=1, torque_limit=5.0)
    ctrl = make_swingup("pfl-tuned" if tuned else "pfl", params)

    def stays(x0, **effects):
        return simulate(params, ctrl, x0, T_FINAL, DT, **effects).stays_from(DEFAULT_EPS)

    starts = sum(stays(x0) is not None for x0 in STARTS)
    perturbed = sum(stays(X0, perturbation=GaussianPulses.random(np.random.default_rng(s),
                                                                  T_FINAL)) is not None
                    for s in SEEDS)
    return stays(X0), starts, perturbed


def main() -> None:
    print("| robot, model | paper | tuned |")
    print("|---|---|---|")
    for robot in ("acrobot", "pendubot"):
        for model in ("M1", "M2"):
            cells = []
            for tuned in (False, True):
                t, starts, perturbed = evaluate(robot, model, tuned)
                time = "-" if t is None else f"{t:.1f} s"
                cells.append(f"{time} ({starts}/{len(STARTS)}, {perturbed}/{len(SEEDS)})")
            print(f"| {robot}, {model} | {cells[0]} | {cells[1]} |", flush=True)


def identified_grid(top: int = 10) -> None:
    """Print the ``top`` grid points on the compensated identified M1 acrobot."""
    from pendulab.dynamics.compensation import plan_compensation

    plant = P.load("M1", robot="acrobot", torque_limit=6.0)
    design, comp = plan_compensation(plant, "both")
    rows = []
    for kp, kd, ke in itertools.product(*GRID.values()):
        ctrl = make_swingup("pfl", design, kp=kp, kd=kd, ke=ke, cut=5.0)
        times = [simulate(plant, ctrl, x0, T_FINAL, DT, friction_comp=comp).stays_from(DEFAULT_EPS)
                 for x0 in STARTS + MORE_STARTS]
        done = [t for t in times if t is not None]
        rows.append((len(done), -max(done, default=np.inf), kp, kd, ke))
    rows.sort(reverse=True)
    print("| kp | kd | ke | successes | latest (s) |")
    print("|---|---|---|---|---|")
    for n, latest, kp, kd, ke in rows[:top]:
        print(f"| {kp:g} | {kd:g} | {ke:g} | {n}/{len(STARTS) + len(MORE_STARTS)} | "
              f"{-latest:.1f} |")


if __name__ == "__main__":
    if "--identified-grid" in sys.argv[1:]:
        identified_grid()
    else:
        main()
