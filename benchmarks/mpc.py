"""Compute time of iLQR-MPC: per control step over a swing-up, and per leaderboard task.

Default part (``--part paper``): per-step compute of the paper's MPCs (SPEC.md 4.3):
stabilising (N = 100, up to 10 iterations) along the iLQR nominal, and free (N = 200,
2 iterations), each run 10 s from the hanging state at the MPC's own step (5 ms), on the
ideal model. Prints the median and 99th percentile of the controller call time.

``--part community``: the ``ilqr-mpc-community`` entry on the robustness-v2 board (N = 100
at 2 ms, up to 10 iterations, 5000 steps per task; ``--controller``, ``--protocol`` for
another MPC entry and protocol, e.g. ``ilqr-mpc`` under ``paper``). One perturbed task
(``--step-task``) is run as Python calls to time each control step (median CPU time of
this process per call, and the iterations per step); then every ``--every``-th task of
the benchmark runs as the leaderboard runs it
(:func:`pendulab.benchmark.tasks.run_task`, the compiled loop), timed in CPU seconds of
this process (the machine is shared: wall time counts the other processes too). ``--json
FILE`` saves each task's outcome and time, so two versions of the code compare by their
results (``--compare OLD.json``: identical or not, and the time ratio).

Usage: python benchmarks/mpc.py [--robot acrobot] [--model M1]
       python benchmarks/mpc.py --part community [--robot pendubot] [--every 24]
           [--json new.json] [--compare old.json] [--controller ilqr-mpc --protocol paper]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import _common  # noqa: F401  (pins BLAS threads)
import numpy as np

from pendulab.control.ilqr_mpc import free_mpc, stabilizing_mpc
from pendulab.dynamics.angles import state_error
from pendulab.dynamics.integrators import step
from pendulab.trajopt import ilqr, paper_problem

ENTRY, PROTOCOL = "ilqr-mpc-community", "v2"


def run(params, ctrl, t_final: float, dt_sim: float = 0.001) -> tuple[np.ndarray, np.ndarray]:
    """Closed loop with RK4; returns the call times (s) and the final state."""
    pv = params.as_array()
    sub = int(round(ctrl.dt / dt_sim))
    x, times = np.zeros(4), []
    ctrl.reset()
    for i in range(int(round(t_final / ctrl.dt))):
        start = time.perf_counter()
        u = ctrl(i * ctrl.dt, x)
        times.append(time.perf_counter() - start)
        for _ in range(sub):
            x = step("rk4", pv, x, u, dt_sim)
    return np.array(times), x


def paper(robot: str, model: str, t_final: float) -> None:
    """Per-step compute of the paper's stabilising and free MPC."""
    problem = paper_problem(robot, model)
    traj = ilqr(problem)
    ctrls = {"stabilising": stabilizing_mpc(problem.params, traj),
             "free": free_mpc(problem.params)}
    print(f"iLQR-MPC per-step compute, {robot} {model}, {t_final:g} s, control every 5 ms")
    print(f"{'controller':<13}{'N':>5}{'iter':>6}{'median [ms]':>13}{'p99 [ms]':>10}"
          f"{'max [ms]':>10}  final error")
    for name, ctrl in ctrls.items():
        run(problem.params, ctrl, 0.05)  # compile / load the cache
        times, x = run(problem.params, ctrl, t_final)
        ms = times * 1e3
        err = np.round(state_error(x), 3)
        print(f"{name:<13}{ctrl.N:>5}{ctrl.options.max_iter:>6}{np.median(ms):>13.3f}"
              f"{np.percentile(ms, 99):>10.3f}{ms.max():>10.3f}  {err}")


def _spec(robot: str, controller: str, protocol: str):
    from pendulab.benchmark.study import study_specs

    return study_specs(protocol, [controller], [robot], models=("M1",))[0].pinned()


def task_setup(robot: str, index: int, controller: str = ENTRY, protocol: str = PROTOCOL):
    """Task ``index``'s run settings, plant (its effects left out) and benchmark controller."""
    from pendulab.benchmark.criteria import RunContext
    from pendulab.benchmark.tasks import _plant_and_effects, benchmark_controller, make_tasks

    spec = _spec(robot, controller, protocol)
    settings = spec.protocol.settings_for(controller)
    task = make_tasks(spec.protocol)[index]
    crit = next(c for c in spec.protocol.criteria if c.name == task.criterion)
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(index,)).spawn(2)[0])
    plant, _ = _plant_and_effects(crit, task, RunContext(spec.protocol, spec.nominal_params(),
                                                         rng, settings.t_final))
    return settings, plant, benchmark_controller(spec)


def community_steps(robot: str, index: int, controller: str = ENTRY,
                    protocol: str = PROTOCOL) -> tuple[float, float, int]:
    """Median CPU us per MPC call, mean iterations and MPC steps of task ``index``.

    Python calls, each timed in CPU time of this process; the plant and effects of the
    task; no filter (the task's variant is ``none``). The plant steps with RK4 at the
    control step, as the benchmark's simulation does.
    """
    settings, plant, ctrl = task_setup(robot, index, controller, protocol)
    mpc = getattr(ctrl, "primary", ctrl)
    pv = plant.as_array()
    ctrl.reset()
    ctrl(0.0, np.zeros(4))  # compile / load the cache
    ctrl.reset()
    x, times, iters = np.zeros(4), [], []
    for i in range(int(round(settings.t_final / settings.dt))):
        start = time.process_time()
        u = ctrl(i * settings.dt, x)
        elapsed = time.process_time() - start
        if getattr(ctrl, "active", "primary") == "primary":
            times.append(elapsed)
            iters.append(mpc.last_iterations)
        x = step("rk4", pv, x, u, settings.dt)
    return float(np.median(times)) * 1e6, float(np.mean(iters)), len(times)


def community_tasks(robot: str, every: int, controller: str = ENTRY,
                    protocol: str = PROTOCOL) -> list[dict]:
    """Every ``every``-th task of the entry's benchmark: outcome and CPU time (s)."""
    from pendulab.benchmark.tasks import make_tasks, run_task

    spec = _spec(robot, controller, protocol)
    tasks = make_tasks(spec.protocol)
    run_task(spec, tasks[0])  # build the controller, compile / load the cache
    rows = []
    for task in tasks[::every]:
        start = time.process_time()
        r = run_task(spec, task)
        rows.append({"index": task.index, "criterion": task.criterion, "success": r.success,
                     "reached": r.reached, "final": r.final, "cost": r.cost, "error": r.error,
                     "cpu": time.process_time() - start})
    return rows


def community(robot: str, every: int, step_task: int, out: str | None,
              compare: str | None, controller: str = ENTRY, protocol: str = PROTOCOL) -> None:
    us, iters, n = community_steps(robot, step_task, controller, protocol)
    print(f"{controller} {robot}, {protocol} task {step_task}: median {us:.0f} us CPU per MPC "
          f"step, {iters:.2f} iterations per step ({n} MPC steps)")
    rows = community_tasks(robot, every, controller, protocol)
    cpu = [r["cpu"] for r in rows]
    print(f"{len(rows)} tasks (every {every}th): CPU time per task median "
          f"{statistics.median(cpu):.2f} s, mean {statistics.mean(cpu):.2f} s, total "
          f"{sum(cpu):.1f} s")
    if out:
        with open(out, "w", encoding="utf-8") as fh:
            json.dump({"robot": robot, "step_us": us, "iterations": iters, "tasks": rows}, fh,
                      indent=1)
    if compare:
        with open(compare, encoding="utf-8") as fh:
            old = json.load(fh)["tasks"]
        keys = ("index", "success", "reached", "final", "cost", "error")
        same = len(old) == len(rows) and all(all(a[k] == b[k] for k in keys)
                                             for a, b in zip(old, rows))
        ratios = [b["cpu"] / a["cpu"] for a, b in zip(old, rows)]
        print(f"against {compare}: results {'identical' if same else 'DIFFERENT'}; CPU time "
              f"ratio per task median {statistics.median(ratios):.2f}, total "
              f"{sum(cpu) / sum(a['cpu'] for a in old):.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", default="paper", choices=["paper", "community"])
    parser.add_argument("--robot", default="acrobot", choices=["acrobot", "pendubot"])
    parser.add_argument("--model", default="M1")
    parser.add_argument("--t-final", type=float, default=10.0)
    parser.add_argument("--every", type=int, default=24, help="community: every k-th task")
    parser.add_argument("--step-task", type=int, default=24,
                        help="community: the task timed per step (24: m2r2 at 0.8)")
    parser.add_argument("--json", help="community: save the task results and times here")
    parser.add_argument("--compare", help="community: a --json file of another version")
    parser.add_argument("--controller", default=ENTRY, help="community: the MPC entry")
    parser.add_argument("--protocol", default=PROTOCOL, help="community: the protocol")
    args = parser.parse_args()
    if args.part == "paper":
        paper(args.robot, args.model, args.t_final)
    else:
        community(args.robot, args.every, args.step_task, args.json, args.compare,
                  args.controller, args.protocol)


if __name__ == "__main__":
    main()
