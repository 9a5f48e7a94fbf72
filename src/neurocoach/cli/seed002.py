"""``neurocoach experiment seed002``: seed 002's precision-ball study with Stable-Baselines3.

Registered by the lead in :mod:`neurocoach.cli.experiment` with
``experiment_app.command("seed002")(seed002)``. Trains PPO, DDPG, DDPG+HER (the
seed's) and SAC+HER, TQC+HER (ours) on PrecisionBall stages, the Table I conditions
and EEG rewards (:mod:`neurocoach.experiments.seed002.study`), and writes ``seed002.json``,
the figures, ``table1.csv`` and ``policy.gif`` into a new directory. ``--resume DIR``
continues a stopped study (finished runs are skipped, started ones continue from
their checkpoint). Bad input raises :class:`~neurocoach._validate.InputError` before
anything is created (``neurocoach``'s entry point prints it as one line, exit 2).
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import MAX_SEED, InputError, check_option, parse_int
from neurocoach.cli import _logs
from neurocoach.cli._options import (
    address_option,
    as_options,
    check_out_or_resume,
    engine_option,
    open_engine,
)
from neurocoach.experiments.seed002.config import ALGORITHM_NAMES
from neurocoach.report.seed002_tables import anchors_table, eeg_table, results_table

logger = logging.getLogger(__name__)

__all__ = ["seed002"]

console = Console()
#: Library parameter -> option (the errors of the study's config name the option).
_OPTIONS = {"size": "--size", "algorithms": "--algos", "stages": "--stages",
            "conditions": "--conditions", "n_seeds": "--n-seeds", "first_seed": "--first-seed",
            "total_timesteps": "--steps",
            "eeg_accuracies": "--eeg-accuracies", "condition": "--conditions",
            "n_envs": "--n-envs"}


def _split(name: str, text: str | None) -> list[str] | None:
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"{name} must list one or more comma-separated values; got {text!r}.")
    return items


def _parse_accuracy(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--eeg-accuracies must hold numbers in (0.5, 1]; got {text!r}.") \
            from None
    if not 0.5 < value <= 1.0:
        raise InputError(f"--eeg-accuracies must hold numbers in (0.5, 1]; got {text!r}.")
    return value


def seed002(
    size: str = typer.Option("small", help="small (minutes on 2 cores; see docs/"
                             "precision_ball.md), paper (250k steps per run) or seed-scale "
                             "(the seed's 12 workers x 2 rollouts x 80 epochs: 7.68 M steps "
                             "per run, 24 environments; DDPG+HER at stage 3)."),
    seed: str = typer.Option("0", help="Random seed of the study (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/seed002-<time>); never overwritten."),
    resume: Optional[Path] = typer.Option(
        None, help="Continue the stopped study in this directory (its settings are kept)."),
    algos: Optional[str] = typer.Option(
        None, help=f"Comma-separated subset of: {', '.join(ALGORITHM_NAMES)}."),
    stages: Optional[str] = typer.Option(None, help="Comma-separated stages, e.g. 3 or 1,2."),
    conditions: Optional[str] = typer.Option(
        None, help="Comma-separated ball:friction (e.g. bocce:0.1,boccia:0.4): train every "
                   "chosen algorithm and stage on these (default: the seed's plan)."),
    n_seeds: Optional[str] = typer.Option(None, help="Seeds per run (default 1 small, 3 paper)."),
    first_seed: Optional[str] = typer.Option(
        None, help="Number of each run's first seed (default 0): --first-seed 1 --n-seeds 2 "
        "trains seeds 1 and 2 as a 3-seed study with the same --seed and options does, "
        "e.g. on a second machine."),
    steps: Optional[str] = typer.Option(None, help="Training steps per run (default 2000 "
                                        "small, 250000 paper)."),
    eeg: Optional[bool] = typer.Option(
        None, "--eeg/--no-eeg", help="Train the EEG-reward runs (PPO at stage 1; default: "
        "yes, but not at seed-scale)."),
    eeg_accuracies: Optional[str] = typer.Option(
        None, help="Comma-separated decoder balanced accuracies in (0.5, 1] (default "
                   "1.0,0.8,0.6 small; 1.0,0.95,0.9,0.8,0.7 paper)."),
    gif: bool = typer.Option(True, help="Render policy.gif (MuJoCo EGL)."),
    n_envs: Optional[str] = typer.Option(
        None, "--n-envs", help="Environments per run (in subprocesses at paper and "
        "seed-scale), the batch scaled as the seed's MPI workers: DDPG(+HER) 128 x N "
        "transitions per update (default: 2; seed-scale 24)."),
    engine: str = engine_option(),
    address: Optional[str] = address_option(),
) -> None:
    """Train seed 002's PPO, DDPG, DDPG+HER and our SAC/TQC+HER; write seed002.json."""
    from neurocoach.experiments.seed002 import study as s2
    from neurocoach.store import run_dir as rd

    check_out_or_resume(out, resume)
    if resume is not None:
        if not resume.is_dir():
            raise InputError(f"--resume {resume}: no such directory.")
        directory, config, rng_seed = resume, None, 0
    else:
        check_option("--size", size, s2.SIZES)
        rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
        algo_list = _split("--algos", algos)
        stage_list = _split("--stages", stages)
        stage_ints = None if stage_list is None else [
            parse_int("--stages", t, min_value=1, max_value=3) for t in stage_list]
        with as_options(_OPTIONS):
            config = s2.Seed002Config.preset(
                size, algorithms=algo_list, stages=stage_ints,
                conditions=_split("--conditions", conditions),
                n_seeds=None if n_seeds is None else parse_int("--n-seeds", n_seeds,
                                                               min_value=1, max_value=100),
                first_seed=None if first_seed is None else parse_int(
                    "--first-seed", first_seed, min_value=0, max_value=99),
                total_timesteps=None if steps is None else parse_int(
                    "--steps", steps, min_value=200, max_value=100_000_000),
                eeg_accuracies=None if eeg_accuracies is None else [
                    _parse_accuracy(t) for t in _split("--eeg-accuracies", eeg_accuracies)],
                eeg=eeg, gif=gif,
                n_envs=None if n_envs is None else parse_int("--n-envs", n_envs,
                                                             min_value=1, max_value=256))
        if not s2.plan_runs(config):
            raise InputError("the chosen --algos, --stages and --conditions leave no run.")
    with open_engine(engine, address) as runner:
        if resume is None:
            directory = rd.new_run_dir(out, s2.KIND, resumable=True)
        start = time.perf_counter()
        with _logs.run_log(directory), _logs.progress(
                "[bold]seed 002[/bold] {task.description}", console) as progress:
            task = progress.add_task("steps", total=None)
            results = s2.run(directory, config, rng_seed, resume=resume is not None,
                             on_total=lambda n: progress.update(task, total=n),
                             advance=lambda k: progress.advance(task, k),
                             on_run=lambda name: progress.update(task, description=name),
                             engine=runner)
    console.print(results_table(results))
    console.print(anchors_table(results))
    eeg = eeg_table(results)
    if eeg is not None:
        console.print(eeg)
    gif_note = results["gif"].get("path") or f"no GIF ({results['gif'].get('reason')})"
    console.print(f"Run directory: {directory} ({s2.RESULTS_FILENAME}, "
                  f"{', '.join(results['figures'])}, {gif_note}), "
                  f"{time.perf_counter() - start:.0f} s")
