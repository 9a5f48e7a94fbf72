"""The ``neurocoach learn`` commands (wired into :mod:`neurocoach.cli` as ``learn``).

``neurocoach learn compare --size small|paper --seed N --out DIR`` runs the learner
comparison (:mod:`neurocoach.experiments.learn_compare`) and writes ``compare.json`` and
the Fig. 6 plot into a new directory; a directory that holds anything is refused. Bad
input raises :class:`~neurocoach._validate.InputError`, which ``neurocoach``'s entry point
prints as one line with exit status 2.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from neurocoach._validate import MAX_SEED, InputError, check_option, parse_int

learn_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Compare learners on noisy brain rewards (seed 000's Fig. 6, ours).",
    pretty_exceptions_enable=False,
)
console = Console()


@learn_app.callback()
def _root() -> None:
    """Compare learners on noisy brain rewards (seed 000's Fig. 6, ours)."""



def summary_table(results: dict, accuracy: float = 0.9, budget: int = 50) -> Table:
    """The rows at one decoder accuracy and budget, best first, as a rich table."""
    table = Table(title=f"Planned throw's success / oracle's, decoder accuracy {accuracy}, "
                        f"{budget} trials per state")
    for column in ("learner", "oracle ratio", "95 % CI", "runs"):
        table.add_column(column)
    rows = [r for r in results["results"]
            if r["decoder_accuracy"] == accuracy and r["budget"] == budget]
    for r in sorted(rows, key=lambda r: -r["oracle_ratio"]):
        table.add_row(r["learner"], f"{r['oracle_ratio']:.3f}",
                      f"[{r['ci95'][0]:.3f}, {r['ci95'][1]:.3f}]", str(r["runs"]))
    return table


@learn_app.command()
def compare(
    size: str = typer.Option("small", help="small (minutes on 2 cores) or paper "
                             "(>= 100 runs, budgets up to 500 trials per state)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/learn-compare-<time>); never overwritten."),
) -> None:
    """Run every learner on the same trials at decoder accuracies 0.6-1.0 and write compare.json."""
    from neurocoach.experiments import learn_compare as lc
    from neurocoach.experiments import run_dir as rd

    check_option("--size", size, lc.SIZES)
    rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
    config = lc.CompareConfig.preset(size)
    directory = rd.new_run_dir(out, lc.KIND)  # refuses a directory that holds anything
    columns = (TextColumn("[bold]learner comparison (runs)"), BarColumn(),
               MofNCompleteColumn(), TimeElapsedColumn())
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task("runs", total=None)
        results = lc.run(directory, config, rng_seed,
                         advance=lambda k: progress.advance(task, k),
                         on_total=lambda n: progress.update(task, total=n))
    console.print(summary_table(results))
    goal = results["goal"]
    console.print(f"Goal (best >= 0.9 of the oracle at accuracy 0.9, 50 trials, >= 100 runs): "
                  f"{'met' if goal['met'] else 'not met'} by {goal['best_learner']} "
                  f"({goal['best_oracle_ratio']:.3f}).")
    console.print(f"Run directory: {directory} ({lc.RESULTS_FILENAME})")
