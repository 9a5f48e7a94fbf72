"""The ``neurocoach`` command.

Exit status: 0 on success, 2 on bad input (one line on stderr, no traceback), 1 on an
internal failure.
"""

from __future__ import annotations

import sqlite3
import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import MAX_SEED, InputError, check_option, parse_int
from neurocoach.cli import _logs
from neurocoach.cli._options import check_out_or_resume

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Teach a robot arm a ball game from human brain signals, then let it coach.",
    pretty_exceptions_enable=False,
)
console = Console()


def _add_subcommands() -> None:
    from neurocoach.cli.eeg import data_app, decode_app
    from neurocoach.cli.experiment import experiment_app
    from neurocoach.cli.learn import learn_app
    from neurocoach.cli.live import live_app
    from neurocoach.cli.robot import robot_app

    app.add_typer(data_app, name="data", help="Simulate, write and read EEG datasets.")
    app.add_typer(decode_app, name="decode", help="Benchmark the seeds' EEG decoders.")
    app.add_typer(learn_app, name="learn",
                  help="Compare learners on noisy brain rewards (seed 000's science).")
    app.add_typer(experiment_app, name="experiment", help="The seeds' studies.")
    app.add_typer(live_app, name="live",
                  help="Run seed 000's and seed 001's experiments online over LSL.")
    app.add_typer(robot_app, name="robot",
                  help="The Jaco arm in MuJoCo: seed 000's robot test (Table V, Fig. 7).")


def _print_version(value: bool) -> None:
    if value:
        from neurocoach import __version__

        typer.echo(f"neurocoach {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                 help="Print neurocoach's version and exit."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only errors and the final "
                               "summary (may also follow the command)."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Also print library warnings "
                                 "and MNE's messages (always in the run directory's run.log)."),
) -> None:
    """Teach a robot arm a ball game from human brain signals, then let it coach."""
    if quiet or verbose:  # main() takes them off the command line; typer alone gets here
        _logs.configure("quiet" if quiet else "verbose")



#: ``demo --size``'s choices (``experiments.seed000.study.SIZES``; a test keeps them equal),
#: here so that a wrong value is told before the study is imported.
DEMO_SIZES = ("small", "paper")
#: ``demo --teaching-mode``'s choices (``experiments.seed000.study.TEACHING_MODES``).
DEMO_TEACHING_MODES = ("expert", "automaton")


@app.command()
def demo(
    size: str = typer.Option("small", help="small (minutes on 2 cores) or paper "
                             "(seed 000's 10 experts x 36 sessions x 50 throws)."),
    seed: str = typer.Option("0", help="Random seed of the run (a non-negative integer)."),
    out: Optional[Path] = typer.Option(
        None, help="New run directory (default: runs/seed000-<time>); never overwritten."),
    resume: Optional[Path] = typer.Option(
        None, help="Continue the stopped run in this directory (its size and seed are kept)."),
    teaching_mode: str = typer.Option(
        "expert", help="expert (the experts throw freely, the automaton learns from their "
                       "throws) or automaton (the seed's step 2: the roulette wheel draws "
                       "each teaching throw and the expert enacts it)."),
) -> None:
    """Run seed 000's closed loop on simulated experts, EEG and physics."""
    check_out_or_resume(out, resume)  # the checks before the heavy imports
    if resume is None:
        check_option("--size", size, DEMO_SIZES)
        check_option("--teaching-mode", teaching_mode, DEMO_TEACHING_MODES)
        rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
    from neurocoach.experiments.seed000 import study as seed000
    from neurocoach.report.seed000_tables import all_tables
    from neurocoach.store import run_dir as rd

    if resume is not None:
        run_dir, config, rng_seed = resume, None, 0
    else:
        config = seed000.Seed000Config.preset(size, teaching_mode=teaching_mode)
        run_dir = rd.new_run_dir(out, "seed000", resumable=True)
    with _logs.run_log(run_dir), _logs.progress("[bold]seed 000 loop", console) as progress:
        task = progress.add_task("trials", total=None)
        results = seed000.run(
            run_dir, config, rng_seed, resume=resume is not None,
            advance=lambda k: progress.advance(task, k),
            on_total=lambda n: progress.update(task, total=n),
        )
    for table in all_tables(results):
        console.print(table)
    console.print(f"Run directory: {run_dir} (results.json, figures, {'run.sqlite'})")


_add_subcommands()


#: Commands that continue a stopped run with ``--resume DIR``.
_RESUMABLE = (("demo",), ("experiment", "seed002"), ("learn", "compare"), ("live", "run"),
              ("robot", "evaluate"))


def _interrupted(args: list[str]) -> str:
    """What an interrupted command says: what was kept, and how to go on."""
    from neurocoach.store import run_dir as rd

    run = rd.last_created
    if "--resume" in args[:-1]:
        run = Path(args[args.index("--resume") + 1])
    if run is None:
        return "neurocoach: interrupted before anything was written."
    command = next((c for c in _RESUMABLE if tuple(args[:len(c)]) == c), None)
    if command is None:
        return (f"neurocoach: interrupted; {run} holds a partial run that this command "
                "cannot resume: delete it and run the command again.")
    return (f"neurocoach: interrupted; everything committed so far is in {run}. Continue "
            f"with: neurocoach {' '.join(command)} --resume {run}")


#: What ``--help`` shows for options parsed from text (so that a bad value is one line of
#: ours, not typer's): their real kind.
_REAL_TYPES = {"int": ("seed", "trials", "runs", "ui_port", "subjects", "steps", "sessions",
                        "n_seeds", "first_seed", "deep_runs", "target", "n_envs"),
               "float": ("speed", "snr"),
               "list": ("algos", "stages", "learners", "eeg_accuracies", "conditions",
                        "channels")}


def _show_real_types(command) -> None:
    """Show every text-parsed option's real kind of value in ``--help`` (``<int>``)."""
    kinds = {name: kind for kind, names in _REAL_TYPES.items() for name in names}
    for param in getattr(command, "params", []):
        if hasattr(param, "display_type_rich") and param.name in kinds:
            shown = f"<{kinds[param.name]}>"
            param.display_type_rich = lambda ctx, shown=shown: shown  # typer's help column
    for sub in getattr(command, "commands", {}).values():
        _show_real_types(sub)


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the command, turning bad input into one line and exit status 2."""
    verbosity, args = _logs.take_verbosity(list(sys.argv[1:] if argv is None else argv))
    _logs.configure(verbosity)
    command = typer.main.get_command(app)
    _show_real_types(command)
    try:
        result = command.main(args=args, prog_name="neurocoach", standalone_mode=False)
    except InputError as err:
        print(f"neurocoach: error: {err}", file=sys.stderr)
        return 2
    except sqlite3.DatabaseError as err:  # a store that failed mid-run (disk, damage)
        print(f"neurocoach: error: a run store could not be read or written (sqlite: {err}); "
              "what was committed before stays; free the disk or fix its permissions and "
              "continue with --resume (a damaged store is refused: start anew with --out).",
              file=sys.stderr)
        return 2
    except (typer.Abort, KeyboardInterrupt):  # Ctrl-C outside typer's own handling
        print(_interrupted(args), file=sys.stderr)
        return 130
    except typer.TyperException as err:  # typer's usage errors: unknown option, bad type
        if type(err).__name__ == "NoArgsIsHelpError":
            print(err.format_message())
            return 0
        message = " ".join(err.format_message().split())
        print(f"neurocoach: error: {message}", file=sys.stderr)
        return 2
    if result == 130 and args[:1] != ["live"]:  # typer's Exit(130) for Ctrl-C; live says its own
        print(_interrupted(args), file=sys.stderr)
    return result if isinstance(result, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
