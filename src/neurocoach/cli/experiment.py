"""The ``neurocoach experiment`` commands (wired into :mod:`neurocoach.cli` as ``experiment``).

``neurocoach experiment seed001 [--runs N] [--size small|paper] [--seed N]
[--participant P1|P2|all] [--target 1-5] [--no-simulation] [--decoder FILE] --out DIR``
runs seed 001's learning study two ways (:mod:`neurocoach.experiments.seed001.study`): the
replay of the seed's own decoder tables, and simulated observers through the EEG layer;
it writes ``seed001.json``, the Q-value figures and the simulated observers' decoders
(``decoder_P1.skops``, reusable with ``--decoder``) into a new directory; a directory
that holds anything is refused. Bad input raises :class:`~neurocoach._validate.InputError`, which
``neurocoach``'s entry point prints as one line with exit status 2; input is checked
before anything is created.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import MAX_SEED, check_option, parse_int
from neurocoach.cli import _logs
from neurocoach.cli._options import address_option, as_options, engine_option, open_engine
from neurocoach.report.seed001_tables import confusion_table, goal_lines, learner_table

logger = logging.getLogger(__name__)

#: --runs at most: each run keeps about 36 bytes of results, so 10 million (a thousand
#: times the paper's 10,000) is 0.4 GB
MAX_SEED001_RUNS = 10_000_000

experiment_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Run the seeds' studies (seed 001: learning a chosen basket from ErrPs).",
    pretty_exceptions_enable=False,
)
console = Console()

_PARTICIPANT_CHOICES = ("P1", "P2", "all")


@experiment_app.callback()
def _root() -> None:
    """Run the seeds' studies (seed 001: learning a chosen basket from ErrPs)."""


@experiment_app.command()
def seed001(
    runs: Optional[str] = typer.Option(
        None, help="Runs per participant and learner, both paths (default: small 1000 "
                   "replay / 100 simulated, paper 10000 / 1000)."),
    size: str = typer.Option("small", help="small (about a minute) or paper (the seed's "
                                           "120 ERPs per basket; a benchmark)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    participant: str = typer.Option("all", help="P1, P2 or all."),
    target: Optional[str] = typer.Option(
        None, help="Basket (1-5 from the left) the simulated observers choose; default "
                   "the seed's, as --chosen-baskets reads them. The replay keeps the "
                   "seed's choices."),
    chosen_baskets: str = typer.Option(
        "labels", help="labels (P1 chose basket 4, P2 basket 1: the tables' row labels) or "
                       "text (P1 1, P2 4: section III.B's sentence), for the simulated "
                       "observers; the replay always reads the labels."),
    simulation: bool = typer.Option(True, help="Also run the simulated observers."),
    decoder: Optional[Path] = typer.Option(
        None, help="A five-class detector file (.skops, e.g. a run's decoder_P1.skops) for "
                   "the simulated observer instead of training one; needs --participant "
                   "P1 or P2 and the seed's 32 channels at 256 Hz."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/seed001-<time>); never overwritten."),
    engine: str = engine_option(),
    address: Optional[str] = address_option(),
) -> None:
    """Seed 001's study: Q-learning and our target learners, replay and simulation."""
    from neurocoach.experiments.seed001 import study as s1
    from neurocoach.store import run_dir as rd

    check_option("--size", size, s1.SIZES)
    check_option("--participant", participant, _PARTICIPANT_CHOICES)
    check_option("--chosen-baskets", chosen_baskets, tuple(s1.CHOSEN_BASKET_READINGS))
    n_runs = None if runs is None else parse_int("--runs", runs, min_value=1,
                                                 max_value=MAX_SEED001_RUNS)
    rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
    sim_target = None if target is None else parse_int("--target", target, min_value=1,
                                                       max_value=5)
    participants = s1.PARTICIPANTS if participant == "all" else (participant,)
    with as_options({"runs": "--runs", "sim_runs": "--runs", "participants": "--participant",
                     "sim_target": "--target", "decoder_path": "--decoder", "size": "--size"}):
        config = s1.Seed001Config.preset(size, runs=n_runs, participants=participants,
                                         simulate=simulation, sim_target=sim_target,
                                         chosen_baskets=chosen_baskets,
                                         decoder_path=None if decoder is None
                                         else str(decoder.resolve()))
    if decoder is not None:
        from neurocoach.experiments.seed001.simulation import load_trained_decoder

        load_trained_decoder(decoder)  # refuses other channels or rates before any write
    with open_engine(engine, address) as runner:
        directory = rd.new_run_dir(out, s1.KIND)  # refuses a directory that holds anything
        start = time.perf_counter()
        with _logs.run_log(directory), _logs.progress(
                "[bold]seed 001 (replay, simulation)", console) as progress:
            task = progress.add_task("steps", total=s1.progress_total(config))
            results = s1.run(directory, config, rng_seed,
                             advance=lambda k: progress.advance(task, k), engine=runner)
    elapsed = time.perf_counter() - start
    console.print(learner_table(results, "replay"))
    lines = goal_lines(results, "replay")
    if config.simulate:
        console.print(learner_table(results, "simulation"))
        names = list(results["replay"]["classes"])
        for p, part in results["simulation"]["participants"].items():
            console.print(confusion_table(
                f"Simulated {p}: calibration confusion, % (10-fold CV)",
                part["confusion"], names, names))
            console.print(confusion_table(
                f"Simulated {p}: transfer to basket {part['chosen_basket']}, % "
                "(rows: basket reached)", part["transfer_confusion"],
                [f"basket {b + 1}" for b in range(5)], names))
        lines += goal_lines(results, "simulation")
    else:
        console.print("Simulated observers: skipped (--no-simulation).")
    for line in lines:
        console.print(line)
    console.print("* = the participant's new learner, picked on worlds drawn from the "
                  "calibration matrix alone")
    console.print(f"Run directory: {directory} ({s1.RESULTS_FILENAME}), {elapsed:.1f} s")


@experiment_app.command("export-policy")
def export_policy(
    run: Path = typer.Argument(..., help="One finished run of a seed002 study of yours: "
                               "<study>/runs/<run id>."),
    out: Path = typer.Option(..., help="The .npz file to write; never overwritten."),
) -> None:
    """Share a trained seed002 policy without pickle: its weights and config as .npz."""
    from neurocoach.experiments.seed002.export import export_policy as export

    path = export(run, out)
    console.print(f"wrote {path}: load it with "
                  "neurocoach.experiments.seed002.export.load_exported_policy")


def _register_seed002() -> None:
    from neurocoach.cli.seed002 import seed002

    experiment_app.command("seed002")(seed002)


_register_seed002()
