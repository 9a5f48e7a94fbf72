"""The ``neurocoach learn`` commands (wired into :mod:`neurocoach.cli` as ``learn``).

``neurocoach learn compare --size small|paper --seed N --out DIR`` runs the learner
comparison (:mod:`neurocoach.experiments.seed000.learn_compare`) and writes ``compare.json`` and
the Fig. 6 plot into a new directory; a directory that holds anything is refused.
``--resume DIR`` continues a stopped comparison from the parts its store holds.
``--learners`` picks learners (names or the groups ``default``, ``table``, ``deep``,
``all``, comma-separated), ``--channels`` the decoder channels (``binary``, ``eeg``; both
by default), ``--deep-runs`` the runs of the deep learners. Bad
input raises :class:`~neurocoach._validate.InputError`, which ``neurocoach``'s entry point
prints as one line with exit status 2.
"""

from __future__ import annotations

from contextlib import nullcontext
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import MAX_SEED, InputError, check_option, parse_int
from neurocoach.cli import _logs
from neurocoach.cli._options import (
    address_option,
    check_out_or_resume,
    engine_option,
    open_engine,
)
from neurocoach.report.learn_tables import eeg_table, summary_table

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



def parse_learners(text: str) -> tuple[str, ...]:
    """Learner names from a comma-separated list of names and groups, in order, once each."""
    from neurocoach.experiments.seed000 import learn_compare as lc

    groups = lc.learner_groups()
    known = groups["all"]
    out: list[str] = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if item in groups:
            out.extend(groups[item])
        elif item in known:
            out.append(item)
        else:
            raise InputError(f"--learners must name learners or groups {sorted(groups)}; got "
                             f"{item!r}. Known learners: {', '.join(known)}.")
    if not out:
        raise InputError(f"--learners must name at least one learner; got {text!r}.")
    return tuple(dict.fromkeys(out))


def parse_channels(text: str) -> tuple[str, ...]:
    """Channel names from a comma-separated list."""
    from neurocoach.experiments.seed000 import learn_compare as lc

    items = tuple(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))
    if not items:
        raise InputError(f"--channels must name at least one of {lc.CHANNELS}; got {text!r}.")
    for item in items:
        check_option("--channels", item, lc.CHANNELS)
    return items


@learn_app.command()
def compare(
    size: str = typer.Option("small", help="small (minutes on 2 cores) or paper "
                             "(>= 100 runs, budgets up to 500 trials per state)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/learn-compare-<time>); never overwritten."),
    learners: str = typer.Option(
        "default", help="Comma-separated learner names or groups: default (every table "
        "learner and the cheap deep ones: ppo, a2c, dqn), table, deep, all."),
    channels: str = typer.Option(
        "binary,eeg", help="Decoder channels: binary (accuracies 0.6-1.0) and/or eeg (the "
        "closed loop's simulated EEG and detectors)."),
    deep_runs: Optional[str] = typer.Option(
        None, help="Runs of each deep learner (default: the size's, 10 small, 20 paper)."),
    resume: Optional[Path] = typer.Option(
        None, help="Continue the stopped comparison in this directory (its options are "
                   "kept; the engine may change)."),
    engine: str = engine_option(),
    address: Optional[str] = address_option(),
) -> None:
    """Run the learners on the same trials through each decoder channel and write compare.json."""
    from neurocoach.experiments.seed000 import learn_compare as lc
    from neurocoach.store import run_dir as rd

    check_out_or_resume(out, resume, "comparison")
    if resume is not None:
        directory, config, rng_seed = resume, None, 0
    else:
        check_option("--size", size, lc.SIZES)
        rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
        overrides = {"learners": parse_learners(learners), "channels": parse_channels(channels)}
        if deep_runs is not None:
            overrides["deep_runs"] = parse_int("--deep-runs", deep_runs, min_value=1,
                                               max_value=10_000)
        config = lc.CompareConfig.preset(size, **overrides)
    # no engine: lc.run makes the local one from the run's own config (a resumed run's
    # stored n_jobs)
    local = engine == "local" and address is None
    with nullcontext() if local else open_engine(engine, address) as runner:
        if resume is None:
            directory = rd.new_run_dir(out, lc.KIND, resumable=True)  # refuses a non-empty one
        with _logs.run_log(directory), _logs.progress("[bold]learner comparison (runs)",
                                                      console) as progress:
            task = progress.add_task("runs", total=None)
            results = lc.run(directory, config, rng_seed, resume=resume is not None,
                             advance=lambda k: progress.advance(task, k),
                             on_total=lambda n: progress.update(task, total=n),
                             engine=runner)
    console.print(summary_table(results))
    eeg = eeg_table(results)
    if eeg is not None:
        console.print(eeg)
    goal = results["goal"]
    if goal["measured"]:
        console.print(f"Goal (best >= 0.9 of the oracle at accuracy 0.9, 50 trials, >= 100 runs): "
                      f"{'met' if goal['met'] else 'not met'} by {goal['best_learner']} "
                      f"({goal['best_oracle_ratio']:.3f}, {goal['runs']} runs).")
        top = goal["best_any_runs"]
        if top["learner"] != goal["best_learner"]:
            console.print(f"Best row with fewer runs: {top['learner']} ({top['oracle_ratio']:.3f} "
                          f"[{top['ci95'][0]:.3f}, {top['ci95'][1]:.3f}], {top['runs']} runs).")
    console.print(f"Run directory: {directory} ({lc.RESULTS_FILENAME})")
