r"""Train SAC on the vectorised pendubot environment, then score it on the simulation v2 board.

Needs the ``rl`` extra (``pip install "pendulab[rl]"``: Stable-Baselines3 on a CPU torch).

    python examples/train_sac_pendubot.py --steps 3000 --out runs/sac-smoke   # a smoke run
    python examples/train_sac_pendubot.py --minutes 50 --out runs/sac          # the full run

Training: ``pendulab/Pendubot-v0`` as :class:`~pendulab.gym.DoublePendulumVectorEnv`
(``--envs`` copies in one compiled step, seeded per copy), the community's normalised
conventions (observation ``realaigym-sincos``, actions in [-1, 1] times 6 N m) at the control
step ``--dt``. Scoring: the trained policy becomes a pendulab controller through the same
observation mapping (:class:`~pendulab.gym.PolicyController`) and runs the leaderboard's
10 s swing-up at 2 ms (``pendulab score --protocol v2``). Writes ``model.zip``,
``monitor.csv`` (episode returns), ``learning_curve.png``, ``result.json`` and prints the
training time and the score. The same model is a plug-in controller on the command line::

    pendulab score --robot pendubot --controller pendulab.gym.policy:sb3_policy \\
        --controller-options '{"path": "runs/sac/model.zip", "observation": "realaigym-sincos"}' \\
        --out runs/sac-score
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from pendulab.benchmark.performance import design_model, load_performance_protocol, run_performance
from pendulab.errors import require

OBSERVATION = "realaigym-sincos"


def train(steps: int, n_envs: int, dt: float, seed: int, out: Path,
          minutes: float = np.inf) -> tuple[object, float, int]:
    """Train SAC; returns the model, the wall time (s) and the steps taken.

    Training stops after ``steps`` environment steps (all copies) or ``minutes`` of wall
    time, whichever comes first.
    """
    sb3 = require("stable_baselines3", "rl", "the SAC example")
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor

    class WallClock(BaseCallback):
        def _on_step(self) -> bool:
            return time.perf_counter() - start < 60.0 * minutes

    from pendulab.gym import DoublePendulumVectorEnv
    from pendulab.gym.sb3 import SB3VecEnv

    venv = DoublePendulumVectorEnv(n_envs, "pendubot", observation=OBSERVATION,
                                   action="normalized", dt=dt, t_final=10.0)
    env = VecMonitor(SB3VecEnv(venv), filename=str(out / "monitor.csv"))
    env.seed(seed)
    model = sb3.SAC("MlpPolicy", env, learning_rate=3e-4, buffer_size=min(1_000_000, steps),
                    batch_size=256, gamma=0.99, learning_starts=min(10_000, steps // 4),
                    train_freq=1, gradient_steps=1, policy_kwargs={"net_arch": [128, 128]},
                    seed=seed, device="cpu", verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=WallClock())
    elapsed = time.perf_counter() - start
    model.save(out / "model.zip")
    return model, elapsed, int(model.num_timesteps)


def score(model: object) -> dict:
    """The v2 (and v1) score of the policy on the leaderboard's 10 s pendubot swing-up."""
    from pendulab.gym import PolicyController

    protocol = load_performance_protocol("v2")
    design = design_model("pendubot", protocol)
    controller = PolicyController(model, design, observation=OBSERVATION, action="normalized")
    entry = run_performance(controller, "pendubot", protocol, seed=0)
    entry.pop("result")
    return entry


def plot_learning_curve(monitor: Path, path: Path, n_envs: int) -> None:
    """Episode returns against environment steps, with a running mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = monitor.read_text().splitlines()[2:]  # a comment line, then the header r,l,t
    data = np.array([[float(v) for v in line.split(",")] for line in lines]).reshape(-1, 3)
    fig, ax = plt.subplots(figsize=(5, 3), dpi=80)
    if len(data):
        steps = np.cumsum(data[:, 1]) / 1e6
        ax.plot(steps, data[:, 0], ".", ms=2, alpha=0.4, color="C0", label="episode")
        k = max(1, n_envs)
        if len(data) >= k:
            run = np.convolve(data[:, 0], np.ones(k) / k, mode="valid")
            ax.plot(steps[k - 1:], run, color="C3", label=f"mean of {k}")
        ax.legend(fontsize=7)
    ax.set_xlabel("environment steps (millions, finished episodes)")
    ax.set_ylabel("episode return")
    ax.set_title("SAC on the pendubot swing-up", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict:
    """Train, score, plot; returns what ``result.json`` holds."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2_000_000,
                        help="environment steps over all copies (default %(default)s)")
    parser.add_argument("--envs", type=int, default=16, help="copies (default %(default)s)")
    parser.add_argument("--dt", type=float, default=0.01,
                        help="control step of the training environment (s)")
    parser.add_argument("--minutes", type=float, default=np.inf,
                        help="stop training after this wall time (default: no limit)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/sac-pendubot")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model, elapsed, taken = train(args.steps, args.envs, args.dt, args.seed, out, args.minutes)
    entry = score(model)
    plot_learning_curve(out / "monitor.csv", out / "learning_curve.png", args.envs)
    result = {"steps": taken, "envs": args.envs, "dt": args.dt, "seed": args.seed,
              "training_seconds": elapsed, "score_v2": entry["score_v2"],
              "score_v1": entry["score_v1"], "criteria": entry["criteria"]}
    (out / "result.json").write_text(json.dumps(result, indent=2))
    print(f"trained {taken} steps ({args.envs} copies) in {elapsed:.0f} s; "
          f"v2 score {entry['score_v2']:.3f}; {out / 'learning_curve.png'}")
    return result


if __name__ == "__main__":
    main()
