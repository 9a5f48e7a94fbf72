"""The Ray half of ``tests/test_engine.py``: run in a network namespace that holds only the
loopback interface, beside a Ray cluster started there (``ray start --head``).

``python tests/ray_session.py OUT ADDRESS`` writes, under ``OUT``:

- ``seed002/``: the tiny study (three runs) as Ray tasks, uninterrupted;
- ``seed002-stopped/``: the same, stopped in this process as the first run's result
  comes back, then resumed by ``neurocoach experiment seed002 --resume ... --engine ray``;
  its ``finished_at_stop.json`` lists each run's result file that existed at the stop
  and its modification time;
- ``seed001/``: ``neurocoach experiment seed001 ... --engine ray``;
- ``compare/``: the tiny learner comparison as Ray tasks, uninterrupted;
- ``compare-stopped/``: the same under the local engine, stopped after its first batch,
  then resumed by ``neurocoach learn compare --resume ... --engine ray``.

Each command's exit status goes to ``OUT/exit_codes.json``. The test compares every
results file with the one the local engine writes.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from engine_runs import SEED001_ARGS, compare_config, seed002_config  # noqa: E402
from neurocoach.cli import main  # noqa: E402
from neurocoach.engine import RayEngine  # noqa: E402
from neurocoach.experiments.seed000 import learn_compare as lc  # noqa: E402
from neurocoach.experiments.seed002 import study as s2  # noqa: E402
from neurocoach.store.run_dir import new_run_dir  # noqa: E402


class Stopped(Exception):
    """The interruption the session injects."""


def _stop_at_first(n: int) -> None:
    raise Stopped


def main_session(out: Path, address: str) -> None:
    codes: dict[str, object] = {}
    ray_args = ["--engine", "ray", "--address", address]
    with RayEngine(address) as engine:
        # seed 002 uninterrupted, and stopped as the first run ends, then resumed by the
        # command
        s2.run(new_run_dir(out / "seed002", s2.KIND, resumable=True), seed002_config(), 3,
               engine=engine)
        directory = new_run_dir(out / "seed002-stopped", s2.KIND, resumable=True)
        try:
            s2.run(directory, seed002_config(), 3, engine=engine, advance=_stop_at_first)
        except Stopped:
            pass
        finished = {str(p.relative_to(directory)): p.stat().st_mtime_ns
                    for p in sorted((directory / "runs").glob("*/result.json"))}
        (directory / "finished_at_stop.json").write_text(json.dumps(finished))
        # an InputError raised in a worker reaches the driver as one (a run directory
        # the worker cannot see)
        spec = s2.plan_runs(seed002_config())[0]
        try:
            list(engine.imap(s2.train_spec, [(spec, out / "nowhere" / "runs" / spec.run_id,
                                              seed002_config(), 3, None)]))
            codes["worker error"] = "none raised"
        except Exception as err:  # noqa: BLE001 (recorded for the test)
            codes["worker error"] = f"{type(err).__name__}: {err}"
        # learn compare: uninterrupted, and stopped after its first batch
        lc.run(out / "compare", compare_config(), rng_seed=3, engine=engine)
    # stopped under the local engine, resumed under Ray (the engine is no setting)
    try:
        lc.run(out / "compare-stopped", compare_config(), rng_seed=3, advance=_stop_at_first)
    except Stopped:
        pass
    codes["seed002 --resume"] = main(["experiment", "seed002", "--resume",
                                      str(out / "seed002-stopped"), *ray_args])
    codes["seed001"] = main(["experiment", "seed001", *SEED001_ARGS, *ray_args,
                             "--out", str(out / "seed001")])
    codes["learn compare --resume"] = main(["learn", "compare", "--resume",
                                            str(out / "compare-stopped"), *ray_args])
    (out / "exit_codes.json").write_text(json.dumps(codes))


if __name__ == "__main__":
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    main_session(Path(sys.argv[1]), sys.argv[2])
