"""The ``neurocoach experiment`` commands (wired into :mod:`neurocoach.cli` as ``experiment``).

``neurocoach experiment seed001 [--runs N] [--size small|paper] [--seed N] --out DIR``
replays seed 001's learning study on the seed's own decoder tables
(:mod:`neurocoach.experiments.seed001`) and writes ``seed001.json`` and the Q-value
figures into a new directory; a directory that holds anything is refused. Bad input
raises :class:`~neurocoach._validate.InputError`, which ``neurocoach``'s entry point
prints as one line with exit status 2; input is checked before anything is created.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.table import Table

from neurocoach._validate import MAX_SEED, check_option, parse_int

logger = logging.getLogger(__name__)

experiment_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Run the seeds' studies (seed 001: learning a chosen basket from ErrPs).",
    pretty_exceptions_enable=False,
)
console = Console()


@experiment_app.callback()
def _root() -> None:
    """Run the seeds' studies (seed 001: learning a chosen basket from ErrPs)."""


def replay_table(results: dict) -> Table:
    """Per participant and learner: found share (95 % CI) and steps, beside the seed's."""
    table = Table(title="Seed 001 replay of Tables III-IV (learners know Tables I-II only)")
    for column in ("participant", "learner", "found", "95 % CI", "median steps",
                   "mean steps to commit", "runs", "seed reported"):
        table.add_column(column)
    reported = results["seed_reported"]["q_learning"]
    for p, part in results["replay"]["participants"].items():
        for name, r in part["learners"].items():
            seed = (f"{reported[p]['success_share']:.0%}, ~{reported[p]['steps']} steps"
                    if name == "q_learning" else "")
            table.add_row(p, name, f"{r['success_share']:.3f}",
                          f"[{r['success_ci95'][0]:.3f}, {r['success_ci95'][1]:.3f}]",
                          f"{r['median_steps']:.0f}", f"{r['mean_steps_committed']:.1f}",
                          str(r["runs"]), seed)
    return table


@experiment_app.command()
def seed001(
    runs: Optional[str] = typer.Option(
        None, help="Runs per participant and learner (default: 1000 small, 10000 paper)."),
    size: str = typer.Option("small", help="small (1000 runs, seconds) or paper (10000 runs)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/seed001-<time>); never overwritten."),
) -> None:
    """Replay seed 001's Q-learning study and our target-posterior learners; write seed001.json."""
    from neurocoach.experiments import run_dir as rd
    from neurocoach.experiments import seed001 as s1

    check_option("--size", size, s1.SIZES)
    n_runs = None if runs is None else parse_int("--runs", runs, min_value=1)
    rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
    config = s1.Seed001Config.preset(size, runs=n_runs)
    directory = rd.new_run_dir(out, s1.KIND)  # refuses a directory that holds anything
    start = time.perf_counter()
    results = s1.run(directory, config, rng_seed)
    elapsed = time.perf_counter() - start
    console.print(replay_table(results))
    console.print("Simulation through the EEG layer: not yet built (no numbers).")
    console.print(f"Run directory: {directory} ({s1.RESULTS_FILENAME}), {elapsed:.1f} s")
