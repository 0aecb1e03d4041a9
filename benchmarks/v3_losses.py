"""Where a library entry's v3 uptime is lost: seconds per loss class and seed.

Builds the entry once (``task_controller(NAME, ROBOT, OPTIONS, protocol="v3")``), runs
``run_v3(..., seed=S)`` for each seed with its lookups and modes recorded, and splits the
60 s not "up" (SPEC.md 9) into:

- ``reset``: during the resets (the board's PID drives the pendulum; not the controller's);
- ``rest``: the swing-up from the hanging rest (``fast-tvlqr``'s nominal);
- ``plan``: after a reset, the first looked-up plan's own time from the joined knot to "up"
  (its nominal's), capped by the time the pendulum took;
- ``join``: the time to the first "up" beyond what that plan promised (the joined plan not
  followed, a plan ending outside the catch region, repeated lookups);
- ``short``: never up before the next reset, which came before the plan could be up;
- ``fall_lqr`` / ``fall_plan``: after the first "up", the time not up again, by the mode of
  the call where "up" was lost (the balancing LQR / a plan tracked).

Also the lookups beyond the first of each reset (``extra``). Prints a markdown table.

    python benchmarks/v3_losses.py [--robot pendubot] [--controller library-rti]
        [--options '{"time_weight": 0}'] [--seeds 0 1 2 3 4 5]
"""

from __future__ import annotations

import argparse
import json

import _common  # noqa: F401  (pins BLAS threads)
import numpy as np

from pendulab.benchmark.performance import run_v3, task_controller
from pendulab.benchmark.scores import is_up

CLASSES = ("reset", "rest", "plan", "join", "short", "fall_lqr", "fall_plan")


def promised(nominal, k: int, l1: float, l2: float) -> float:
    """The time (s) from knot ``k`` of ``nominal`` to its first up knot (inf: none)."""
    up = is_up(nominal.X[k:], l1, l2)
    return float(nominal.t[k + np.argmax(up)] - nominal.t[k]) if up.any() else np.inf


class Recorder:
    """Calls the supervisor, recording each call's mode and each lookup's promised time."""

    def __init__(self, ctrl) -> None:
        self.ctrl, self.modes, self.lookups = ctrl, [], []
        replan = ctrl._replan

        def recorded(t, x):
            plan = replan(t, x)
            k = plan.nominal.index(t - ctrl._t_plan)
            self.lookups.append((t, promised(plan.nominal, k, ctrl.params.l1, ctrl.params.l2)))
            return plan

        ctrl._replan = recorded

    def reset(self) -> None:
        self.ctrl.reset()
        self.modes.clear()
        self.lookups.clear()

    def __call__(self, t, x):
        u = self.ctrl(t, x)
        self.modes.append((t, 2 if self.ctrl._balancing else 0 if self.ctrl._from_rest else 1))
        return u


def losses(run: dict, rec: Recorder, l1: float, l2: float, length: float = 0.2
           ) -> tuple[dict[str, float], int]:
    """Seconds not up per class of one ``run_v3`` result, and the extra lookups."""
    res = run["result"]
    t, up = res.t, is_up(res.x, l1, l2)
    w = np.diff(t, prepend=0.0)
    mt, mode = np.array(rec.modes).T
    bounds = [0.0] + [b for r in run["reset_times"] for b in (r, r + length)] + [t[-1]]
    c = dict.fromkeys(CLASSES, 0.0)
    extra = 0
    for i in range(0, len(bounds) - 1, 2):
        a, b = bounds[i], bounds[i + 1]
        idx = np.flatnonzero((t > a + 1e-9) & (t <= b + 1e-9))
        if i > 0:
            during = (t > bounds[i - 1] + 1e-9) & (t <= a + 1e-9)
            c["reset"] += float(np.sum(w[during & ~up]))
        u = up[idx]
        times = [p for s, p in rec.lookups if a - 1e-9 <= s < b]
        extra += max(0, len(times) - 1)
        p = times[0] if times else 0.0
        if not u.any():
            first = len(u)
            if i == 0:
                c["rest"] += b - a
            elif np.isfinite(p) and b - a <= p + 1e-9:
                c["short"] += b - a
            else:
                c["plan"] += min(p, b - a) if np.isfinite(p) else 0.0
                c["join"] += b - a - (min(p, b - a) if np.isfinite(p) else 0.0)
            continue
        first = int(np.argmax(u))
        before = float(np.sum(w[idx[:first]]))
        if i == 0:
            c["rest"] += before
        else:
            mine = min(before, p) if np.isfinite(p) else 0.0
            c["plan"] += mine
            c["join"] += before - mine
        k = first
        while k < len(u):  # each fall after the first up, by the mode where it began
            if u[k]:
                k += 1
                continue
            j = k
            while j < len(u) and not u[j]:
                j += 1
            m = mode[min(np.searchsorted(mt, t[idx[k - 1]] - 1e-9), mode.size - 1)]
            c["fall_lqr" if m == 2 else "fall_plan"] += float(np.sum(w[idx[k:j]]))
            k = j
    return c, extra


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="pendubot")
    ap.add_argument("--controller", default="library-rti")
    ap.add_argument("--options", default="{}", help="the entry's options (JSON)")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(6)))
    args = ap.parse_args()
    ctrl = task_controller(args.controller, args.robot, json.loads(args.options), protocol="v3")
    rec = Recorder(ctrl)
    rows, scores = [], []
    print("| seed | score | lost (s) | " + " | ".join(CLASSES) + " | extra lookups |")
    print("|" + "---|" * (len(CLASSES) + 4))
    for seed in args.seeds:
        run = run_v3(rec, args.robot, seed=seed)
        c, extra = losses(run, rec, ctrl.params.l1, ctrl.params.l2)
        rows.append([c[k] for k in CLASSES] + [extra])
        scores.append(run["score"])
        print(f"| {seed} | {run['score']:.3f} | {60 * (1 - run['score']):.2f} | "
              + " | ".join(f"{c[k]:.2f}" for k in CLASSES) + f" | {extra} |", flush=True)
    mean = np.mean(rows, axis=0)
    print(f"| mean | {np.mean(scores):.3f} | {60 * (1 - np.mean(scores)):.2f} | "
          + " | ".join(f"{v:.2f}" for v in mean[:-1]) + f" | {mean[-1]:.1f} |")
    if len(scores) > 1:
        print(f"seed {args.seeds[0]}: {scores[0]:.4f}; the others' mean "
              f"{np.mean(scores[1:]):.4f}; all {np.mean(scores):.4f}")


if __name__ == "__main__":
    main()
