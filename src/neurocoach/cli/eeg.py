"""EEG commands: ``neurocoach data simulate`` and ``neurocoach decode benchmark``.

Two :class:`typer.Typer` apps, :data:`data_app` and :data:`decode_app`, for the main
command to add (``app.add_typer(data_app, name="data")``, and ``decode``). Bad input
raises :class:`~neurocoach._validate.InputError`, which the main entry point prints
as one line with exit status 2.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import InputError, check_float, check_option, parse_int
from neurocoach.cli import _logs
from neurocoach.cli._options import as_options
from neurocoach.report.decode_tables import SIMULATED_NOTE, benchmark_tables

console = Console()

__all__ = ["SIMULATE_FORMATS", "SIMULATE_PARADIGMS", "data_app", "decode_app"]

#: ``data simulate``'s choices (``eeg.io.dataset.PARADIGMS`` and ``FORMATS``; a test keeps
#: them equal), here so that a wrong value is told before MNE is imported.
SIMULATE_PARADIGMS = ("seed000", "seed001")
SIMULATE_FORMATS = ("bids", "edf", "brainvision", "fif")

logger = logging.getLogger(__name__)

data_app = typer.Typer(add_completion=False, no_args_is_help=True,
                       help="Datasets: simulate EEG recordings as real files.",
                       pretty_exceptions_enable=False)
decode_app = typer.Typer(add_completion=False, no_args_is_help=True,
                         help="Decoders: the seeds' decoding protocols.",
                         pretty_exceptions_enable=False)


def _int(name: str, value: str, lo: int, hi: int) -> int:
    return parse_int(name, value, min_value=lo, max_value=hi)


@data_app.command("simulate")
def simulate(
    paradigm: str = typer.Option(..., help="seed000 (7 ch, 200 Hz, ball throw) or seed001 "
                                 "(32 ch, 256 Hz, five baskets)."),
    subjects: str = typer.Option("2", help="Number of simulated subjects."),
    out: Path = typer.Option(..., help="New (or empty) directory; never overwritten."),
    format: str = typer.Option("bids", "--format", help="bids, edf, brainvision or fif."),
    sessions: str = typer.Option("2", help="Sessions per subject."),
    trials: str = typer.Option("50", help="seed000: throws per session."),
    runs: str = typer.Option("2", help="seed001: runs (5 x 10 movements) per session."),
    seed: str = typer.Option("0", help="Random seed (non-negative integer)."),
    snr: str = typer.Option("1", help="The simulator's task-signal scale (> 0, at most 100; "
                            "1: the default person, near chance for every decoder; see "
                            "docs/eeg.md for the accuracy each gives)."),
) -> None:
    """Simulate a dataset and write it as real EEG files with labelled events."""
    check_option("--paradigm", paradigm, SIMULATE_PARADIGMS)  # before the heavy imports
    check_option("--format", format, SIMULATE_FORMATS)
    n_sub = _int("--subjects", subjects, 1, 1000)
    n_ses = _int("--sessions", sessions, 1, 100)
    n_tr = _int("--trials", trials, 2, 100000)
    n_runs = _int("--runs", runs, 1, 1000)
    rng_seed = _int("--seed", seed, 0, 2**63 - 1)
    scale = check_float("--snr", snr, min_value=0.0, max_value=100.0, min_inclusive=False)
    from neurocoach.eeg.io.dataset import check_fits_in_memory, simulate_dataset, write_dataset
    from neurocoach.store.run_dir import new_run_dir

    check_fits_in_memory(paradigm, n_sub, n_ses, n_tr, n_runs)  # before --out is made
    folder = new_run_dir(out, "dataset")
    with _logs.run_log(folder), _logs.progress(
            "[bold]data simulate (recordings)", console) as progress:
        task = progress.add_task("recordings", total=2 * n_sub * n_ses)
        recs = simulate_dataset(paradigm, n_sub, rng_seed, n_sessions=n_ses,
                                trials_per_session=n_tr, runs_per_session=n_runs, snr=scale,
                                advance=lambda k: progress.advance(task, k))
        files = write_dataset(recs, folder, format, rng_seed=rng_seed,
                              advance=lambda k: progress.advance(task, k))
    typer.echo(f"wrote {len(files)} {format} recordings of {n_sub} subjects "
               f"({paradigm}) to {folder}")


@decode_app.command("benchmark")
def benchmark(
    paradigm: str = typer.Option(..., help="seed000, seed001, or errp (error vs correct "
                                 "on any recording annotated 'correct'/'error': BNCI "
                                 "013-2015, Kaggle NER 2015, yours)."),
    data: Optional[Path] = typer.Option(None, help="Directory of recordings (default: "
                                        "simulate one)."),
    size: str = typer.Option("small", help="small or paper (simulated data only)."),
    out: Path = typer.Option(..., help="New (or empty) directory; never overwritten."),
    seed: str = typer.Option("0", help="Random seed (non-negative integer)."),
) -> None:
    """Run a seed's decoding protocol; print the tables beside the seed's numbers."""
    from neurocoach.experiments.decode.benchmark import BenchmarkConfig, run_benchmark
    from neurocoach.store.run_dir import new_run_dir

    rng_seed = _int("--seed", seed, 0, 2**31 - 1)
    options = {"paradigm": "--paradigm", "size": "--size", "data": "--data"}
    with as_options(options):
        config = BenchmarkConfig.preset(size, paradigm=paradigm,
                                        data=None if data is None else str(data))
    made = out is None or not Path(out).exists()
    folder = new_run_dir(out, f"decode-{paradigm}")
    try:
        with as_options(options), _logs.run_log(folder), _logs.progress(
                "[bold]decode benchmark (evaluations)", console) as progress:
            task = progress.add_task("evaluations", total=None)  # known once data is read
            result = run_benchmark(config, folder, rng_seed=rng_seed,
                                   advance=lambda k: progress.advance(task, k),
                                   on_total=lambda n: progress.update(task, total=n))
    except InputError:  # a damaged dataset is found while reading it: leave nothing
        log = folder / _logs.LOG_FILENAME
        if made and all(p == log for p in folder.iterdir()):
            log.unlink(missing_ok=True)
            folder.rmdir()
        raise
    for table in benchmark_tables(result):
        console.print(table)
    for row in result["tables"]["classifiers"]:
        if row["accuracy"] is None:
            console.print(f"not fitted: {row['classifier']} on {row['feature']}: "
                          f"{row.get('error', '')}", markup=False, highlight=False)
    if "data" not in result["config"]:
        typer.echo(SIMULATED_NOTE)
    typer.echo(f"Run directory: {folder} (benchmark.json, CSV tables, figures)")
