"""The ``neurocoach robot`` commands (to be wired into :mod:`neurocoach.cli` as ``robot``).

``neurocoach robot evaluate [--size small|paper] [--seed N] --out DIR [--resume DIR]``
teaches the SAPM
as the closed loop does, throws its plan on the Jaco arm in MuJoCo in every state
(:mod:`neurocoach.experiments.seed000.robot_evaluate`) and writes ``robot.json`` into a new
directory; a directory that holds anything is refused. Bad input raises
:class:`~neurocoach._validate.InputError` (``neurocoach``'s entry point prints it as one
line, exit status 2); input is checked before anything is created.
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
from neurocoach.cli._options import check_out_or_resume
from neurocoach.report.robot_tables import by_state_table

logger = logging.getLogger(__name__)

robot_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="The Jaco arm in MuJoCo: seed 000's robot test (Table V, Fig. 7).",
    pretty_exceptions_enable=False,
)
console = Console()


@robot_app.callback()
def _root() -> None:
    """The Jaco arm in MuJoCo: seed 000's robot test (Table V, Fig. 7)."""


@robot_app.command()
def evaluate(
    size: str = typer.Option("small", help="small (20 throws per state, minutes) or paper "
                             "(the seed's teaching scale and 50 throws per state)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/robot-<time>); never overwritten."),
    resume: Optional[Path] = typer.Option(
        None, help="Continue the stopped evaluation in this directory (its size and seed "
                   "are kept)."),
) -> None:
    """Teach the SAPM, throw its plan on the MuJoCo Jaco in every state, write robot.json."""
    from neurocoach.experiments.seed000 import robot_evaluate as re_
    from neurocoach.store import run_dir as rd

    check_out_or_resume(out, resume)
    if resume is not None:
        directory, config, rng_seed = resume, None, 0
    else:
        check_option("--size", size, re_.SIZES)
        rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
        config = re_.RobotEvaluateConfig.preset(size)
        directory = rd.new_run_dir(out, re_.KIND)  # refuses a directory that holds anything
    start = time.perf_counter()
    with _logs.run_log(directory), _logs.progress("[bold]robot evaluate (trials)",
                                                  console) as progress:
        task = progress.add_task("trials", total=None)
        results = re_.run(directory, config, rng_seed, resume=resume is not None,
                          advance=lambda k: progress.advance(task, k),
                          on_total=lambda n: progress.update(task, total=n))
    elapsed = time.perf_counter() - start
    console.print(by_state_table(results))
    robot, fk, phys = results["robot"], results["fk_agreement"], results["physics_agreement"]
    console.print(
        f"Robot: {robot['success_rate']:.3f} in the box over {robot['n_throws']} throws "
        f"(within 6/8/10 in: {robot['within_6in']:.3f}/{robot['within_8in']:.3f}/"
        f"{robot['within_10in']:.3f}); seed 000 reports 0.78 and 0.81 within 6 in.")
    console.print(
        f"FK vs MuJoCo over {fk['n_configs']} postures: max {fk['max_error_m']:.2e} m, "
        f"mean {fk['mean_error_m']:.2e} m. Flight vs ballistic solver over "
        f"{phys['n_throws_compared']} throws: max {phys['max_landing_difference_m']:.2e} m, "
        f"mean {phys['mean_landing_difference_m']:.2e} m.")
    coaching, seed_c = results["coaching"], results["seed_reported"]["coaching"]["by_distance"]
    cells = ", ".join(
        f"{ft} ft {row['robot_within_6in']:.2f}/{row['human_within_6in']:.2f} "
        f"(seed {seed_c[ft]['robot_within_6in']:.2f}/{seed_c[ft]['human_within_6in']:.2f})"
        for ft, row in coaching["by_distance"].items())
    console.print(f"Table VI, children within 6 in, Jaco-coached/human-coached: {cells}.")
    console.print(f"Run directory: {directory} ({re_.RESULTS_FILENAME}), {elapsed:.1f} s")
