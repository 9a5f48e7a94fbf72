"""Wall time of one seed 002 study under the local engine and as Ray tasks.

Run from the repository root::

    .venv/bin/python benchmarks/bench_engine.py [--runs 4] [--steps 1000]
        [--address HOST:PORT] [--json]

The study is ``--runs`` DDPG+HER runs (one seed each) of ``--steps`` transitions at
stage 1. It runs twice from the same seed: under ``--engine local`` (one run after
another in this process: today's default) and under ``--engine ray`` (each run a Ray
task; on the cluster at ``--address``, or on a Ray instance this script starts on this
machine with one worker per core). The script prints both wall times, their ratio (the
speed-up), and whether the two ``seed002.json`` agree but for where and how long they
ran (they must). Measured on this 2-core machine (2026-12-24, ``--runs 4 --steps
1000``): local 41.1 s, Ray on 2 workers 25.8 s (+4.2 s to start Ray), 1.60 x, the same
results.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from neurocoach.engine import LocalEngine, RayEngine
from neurocoach.experiments.seed002 import study as s2
from neurocoach.store.run_dir import new_run_dir

WHERE = ("engine", "wall_s", "timing_s", "versions")


def _without(data):
    if isinstance(data, dict):
        return {k: _without(v) for k, v in data.items() if k not in WHERE}
    if isinstance(data, list):
        return [_without(v) for v in data]
    return data


def measure(engine, config: s2.Seed002Config, base: Path) -> tuple[float, dict]:
    directory = new_run_dir(base / engine.name, s2.KIND, resumable=True)
    start = time.perf_counter()
    results = s2.run(directory, config, 0, engine=engine)
    return time.perf_counter() - start, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--address", default=None)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    config = s2.Seed002Config.preset("small", algorithms=["ddpg_her"], stages=[1], eeg=False,
                                     gif=False, total_timesteps=args.steps, n_seeds=args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp)
        local_s, local = measure(LocalEngine(1), config, base)
        start = time.perf_counter()
        with RayEngine(args.address) as engine:
            connect_s = time.perf_counter() - start
            ray_s, there = measure(engine, config, base)
            workers = engine.workers
    out = {"runs": args.runs, "steps": args.steps, "local_s": round(local_s, 2),
           "ray_s": round(ray_s, 2), "ray_connect_s": round(connect_s, 2),
           "ray_workers": workers, "speed_up": round(local_s / ray_s, 2),
           "same_results": _without(local) == _without(there)}
    if args.json:
        print(json.dumps(out))
        return
    print(f"seed 002, {args.runs} DDPG+HER runs x {args.steps} steps at stage 1")
    print(f"  local (one after another): {local_s:7.1f} s")
    print(f"  ray ({workers} workers):        {ray_s:7.1f} s  (+{connect_s:.1f} s to start "
          "or join the cluster)")
    print(f"  speed-up: {local_s / ray_s:.2f} x; same results: {out['same_results']}")


if __name__ == "__main__":
    main()
