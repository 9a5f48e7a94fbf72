"""Training throughput of the seed 002 agents on PrecisionBall stage 3.

Run from the repository root::

    nice .venv/bin/python benchmarks/bench_seed002.py [--steps 2000] [--size paper]
        [--algos ddpg_her,tqc_her] [--threads 1] [--json]

For each algorithm, with its settings at ``--size`` (paper: the seed's and the zoo's;
small: the documented overrides), a model trains ``--steps`` transitions on stage 3
of the default scene and the script prints transitions per second, updates per second
(SB3's ``_n_updates``: gradient steps for the off-policy agents, epochs for PPO) and the
projected hours for the paper budget of 250k transitions. PPO trains at least one
whole rollout (``n_steps`` x ``n_envs`` transitions). Measured here (2 shared cores,
``--steps 1000``): PPO 365 transitions/s; DDPG+HER 215 transitions/s, 46 gradient
steps/s (0.3 h projected; a real 250k run took 72 min under load 5-9). One process,
CPU, ``torch.set_num_threads(--threads)``.
"""

from __future__ import annotations

import argparse
import json
import time

import torch

from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002.agents import make_vec_env
from neurocoach.experiments.seed002.models import build_model


def measure(algo: str, size: str, steps: int) -> dict:
    """Train ``algo`` for ``steps`` transitions; its throughput."""
    a = cfg.ALGORITHMS[algo]
    s = cfg.algorithm_settings(algo, size)
    venv = make_vec_env(3, "default:0.1", int(s["n_envs"]), seed=0)
    if s.get("normalize"):
        from stable_baselines3.common.vec_env import VecNormalize

        venv = VecNormalize(venv, norm_obs=True, norm_reward=False, clip_obs=s["clip_obs"],
                            gamma=s["gamma"])
    model = build_model(a["class"], s, venv, seed=0, total_timesteps=250_000, her=a["her"])
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - start
    grads = int(getattr(model, "_n_updates", 0))
    venv.close()
    rate = model.num_timesteps / wall
    return {"algorithm": algo, "size": size, "transitions": int(model.num_timesteps),
            "wall_s": wall, "transitions_per_s": rate, "gradient_steps": grads,
            "gradient_steps_per_s": grads / wall,
            "paper_budget_hours_projected": 250_000 / rate / 3600}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--size", choices=["small", "paper"], default="paper")
    parser.add_argument("--algos", default=",".join(cfg.ALGORITHM_NAMES))
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rows = [measure(a, args.size, args.steps) for a in args.algos.split(",")]
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    for r in rows:
        print(f"{r['algorithm']:>9} ({r['size']}): {r['transitions_per_s']:7.1f} transitions/s, "
              f"{r['gradient_steps_per_s']:6.1f} updates/s, 250k steps in "
              f"{r['paper_budget_hours_projected']:.1f} h")


if __name__ == "__main__":
    main()
