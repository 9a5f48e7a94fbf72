"""The ``neurocoach live`` commands: run a session online, play a virtual lab, replay.

``neurocoach live virtual-lab --paradigm seed000|seed001 [--size small|paper] [--trials N]
[--seed N] [--speed X]`` plays the lab (simulated people as LSL streams) until the
session says it is complete. ``neurocoach live run --paradigm ... [--config lab.yaml]
--out DIR`` (or ``--resume DIR``) runs the session against the lab's streams and ends by
itself when it is complete; ``neurocoach live replay DIR --out DIR2 [--speed X]`` plays
a session's recording back through the same loop; ``neurocoach live brainflow --board
...`` publishes a BrainFlow board as the lab's EEG stream. Bad input raises
:class:`~neurocoach._validate.InputError`, which ``neurocoach``'s entry point prints as
one line with exit status 2.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from neurocoach._validate import (
    MAX_SEED,
    InputError,
    check_float,
    check_option,
    parse_int,
)
from neurocoach.cli import _logs
from neurocoach.cli._options import as_options, check_out_or_resume

__all__ = ["live_app"]

logger = logging.getLogger(__name__)

live_app = typer.Typer(add_completion=False, no_args_is_help=True,
                       help="Run seed 000's and seed 001's experiments online over LSL.",
                       pretty_exceptions_enable=False)
console = Console()

_PARADIGMS = ("seed000", "seed001")
_SIZES = ("small", "paper")


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--speed must be a number in [0.01, 10000]; got {text!r}.") from None
    return check_float("--speed", value, min_value=0.01, max_value=10_000.0)


@live_app.callback()
def _root() -> None:
    """Run seed 000's and seed 001's experiments online over LSL."""


@live_app.command("virtual-lab")
def virtual_lab(
    paradigm: str = typer.Option(..., help="seed000 (experts throwing, 7 ch at 200 Hz) or "
                                 "seed001 (an observer of the robot, 32 ch at 256 Hz)."),
    size: str = typer.Option("small", help="small or paper: the session it expects."),
    trials: Optional[str] = typer.Option(None, help="Online trials it expects."),
    seed: str = typer.Option("0", help="Random seed of the simulated people."),
    speed: str = typer.Option("1", help="Times real time (1: a live session)."),
    chunk: Optional[str] = typer.Option(None, help="EEG samples a push, 1-1024 (default: "
                                        "one real-time sample period of wall time, "
                                        "max(1, speed))."),
) -> None:
    """Publish simulated people as a lab's LSL streams until the session is complete."""
    from neurocoach.experiments.live.virtual_lab import VirtualLab

    check_option("--paradigm", paradigm, _PARADIGMS)
    check_option("--size", size, _SIZES)
    n = None if trials is None else parse_int("--trials", trials, min_value=1,
                                              max_value=1_000_000)
    lab = VirtualLab(paradigm, size=size, n_trials=n,
                     rng_seed=parse_int("--seed", seed, min_value=0, max_value=MAX_SEED),
                     speed=_speed(speed),
                     chunk=None if chunk is None else parse_int("--chunk", chunk, min_value=1,
                                                                max_value=1024))
    console.print(f"virtual lab: {paradigm}, {lab.sfreq_hz:g} Hz, {len(lab.channels)} "
                  f"channels, x{lab.speed:g} real time; streams neurocoach-lab-eeg, "
                  "-markers" + (", -tracker" if paradigm == "seed000" else "") +
                  ". Start 'neurocoach live run' now; Ctrl-C stops.")
    try:
        served = lab.run()
    except KeyboardInterrupt:
        lab.stop_event.set()
        console.print("virtual lab stopped.")
        raise typer.Exit(130) from None
    console.print(f"virtual lab: the session is complete; {served['trials']} trials, "
                  f"{served['stream_s']:.0f} s of stream.")


@live_app.command("brainflow")
def brainflow(
    board: str = typer.Option("synthetic", help="synthetic, cyton, cyton-daisy, ganglion, "
                              "unicorn, muse-2 or muse-s."),
    serial_port: Optional[str] = typer.Option(None, help="The board's serial port."),
    source_id: Optional[str] = typer.Option(None, help="LSL source id to publish under "
                                            "(default brainflow-<board>); pin it in "
                                            "lab.yaml."),
) -> None:
    """Publish a BrainFlow board as an LSL EEG stream (on the LSL clock) until Ctrl-C."""
    from neurocoach.bci.live.brainflow_bridge import BrainFlowBridge

    bridge = BrainFlowBridge(board, serial_port=serial_port, source_id=source_id)
    bridge.open()
    console.print(f"BrainFlow {board}: {len(bridge.channels)} EEG channels at "
                  f"{bridge.sfreq_hz:g} Hz as LSL stream BrainFlow-{bridge.name} (source_id "
                  f"{bridge.source_id}); Ctrl-C stops.")
    try:
        bridge.run()
    except KeyboardInterrupt:
        bridge.close()
        console.print(f"stopped after {bridge.n_pushed} samples.")
        raise typer.Exit(130) from None


def _run(session, total: int) -> dict:
    with _logs.progress("[bold]live {task.description}", console) as progress:
        task = progress.add_task("connecting", total=total)
        session.on_status = lambda s: progress.update(
            task, completed=s["trial"], description=s["phase"])
        try:
            return session.run()
        except KeyboardInterrupt:
            session.stop("Ctrl-C")
            raise


def _start_ui(port: int):
    """The operator page, served before the session starts; its address printed."""
    from neurocoach.ui.server import UIServer

    ui = UIServer(port=port)
    url = ui.start()
    console.print(f"operator page: {url}", soft_wrap=True)
    console.print(f"participant's screen: {url}participant", soft_wrap=True)
    return ui


def _print_results(result: dict, run_dir: Path, replay: bool = False) -> None:
    from neurocoach.report.live_tables import summary_lines

    for line in summary_lines(result, replay=replay):
        console.print(line)
    console.print(f"Run directory: {run_dir} (live.json, run.sqlite, "
                  f"{result.get('recording') or 'no recording'})")


@live_app.command("run")
def run(
    paradigm: str = typer.Option(..., help="seed000 or seed001."),
    size: str = typer.Option("small", help="small (a couple of minutes at real time) or "
                             "paper (the seed's session)."),
    trials: Optional[str] = typer.Option(None, help="Online trials (default: the size's)."),
    config: Optional[Path] = typer.Option(None, help="The lab's YAML config (streams, "
                                          "channels, protocol times); default: the virtual "
                                          "lab's streams."),
    seed: str = typer.Option("0", help="Random seed of the session."),
    out: Optional[Path] = typer.Option(None, help="New run directory (default: "
                                       "runs/live-<time>); never overwritten."),
    resume: Optional[Path] = typer.Option(None, help="Continue the stopped session in this "
                                          "directory (its config and seed are kept)."),
    ui_port: str = typer.Option("0", help="Port of the operator page on 127.0.0.1 (0: an "
                                "open one, printed at the start)."),
    no_ui: bool = typer.Option(False, "--no-ui", help="Serve no operator page."),
) -> None:
    """Run an online session against the lab's LSL streams; ends when it is complete."""
    check_option("--paradigm", paradigm, _PARADIGMS)  # before the heavy imports
    check_option("--size", size, _SIZES)
    port = parse_int("--ui-port", ui_port, min_value=0, max_value=65535)
    rng_seed = parse_int("--seed", seed, min_value=0, max_value=MAX_SEED)
    n = None if trials is None else parse_int("--trials", trials, min_value=1,
                                              max_value=1_000_000)
    check_out_or_resume(out, resume, "session")
    from neurocoach.bci.live.config import load_lab_config
    from neurocoach.experiments.live.session import LiveSession
    from neurocoach.store import run_dir as rd

    ui = None if no_ui else _start_ui(port)  # before anything is written
    if resume is not None:
        session = LiveSession(resume, None, resume=True)
        run_dir = resume
    else:
        with as_options({"online_trials": "--trials", "size": "--size"}):
            lab = load_lab_config(config, paradigm, size, online_trials=n)
        run_dir = rd.new_run_dir(out, "live", resumable=True)
        session = LiveSession(run_dir, lab, rng_seed)
    total = session.config.calibration_trials + session.config.online_trials
    if ui is not None:
        session.detailed_status = True  # the page's channels and traces in every snapshot
        ui.session = session
    try:
        with _logs.run_log(run_dir):
            result = _run(session, total)
    except KeyboardInterrupt:
        console.print(f"stopped at trial {len(session.records)}; every trial so far is in "
                      f"{run_dir / 'run.sqlite'}. Continue with: neurocoach live run "
                      f"--paradigm {session.config.paradigm} --resume {run_dir}")
        raise typer.Exit(130) from None
    finally:
        if ui is not None:
            ui.stop()
    if result.get("stopped"):
        console.print(f"stopped at trial {result['trials']}; continue with: neurocoach live "
                      f"run --paradigm {session.config.paradigm} --resume {run_dir}")
        return
    _print_results(result, run_dir)


@live_app.command("replay")
def replay(
    run_dir: Path = typer.Argument(..., help="A live session's run directory."),
    out: Optional[Path] = typer.Option(None, help="New run directory for the replay "
                                       "(default: runs/live-replay-<time>)."),
    speed: str = typer.Option("1", help="Times the original session's pace."),
) -> None:
    """Play a session's recording back through the same loop; the same decisions."""
    from neurocoach.experiments.live.replay import replay_session
    from neurocoach.store import run_dir as rd

    factor = _speed(speed)
    from neurocoach.experiments.live.replay import check_replayable, trial_ranges

    check_replayable(run_dir)  # before --out is made
    target = rd.new_run_dir(out, "live-replay")
    with _logs.run_log(target):
        result = replay_session(run_dir, target, factor)
    if result.get("stopped"):
        console.print(f"the replay stopped at trial {result['trials']}: the recording ended "
                      "before the session did")
    else:
        _print_results(result, target, replay=True)
    skipped = result.get("not_replayed") or []
    if skipped:
        console.print(f"trials {trial_ranges(skipped)} were committed but not recorded (a "
                      "crash or a stop cut the recording): taken from the original's store, "
                      "not replayed")
    same = result.get("same_decisions")
    if same is not None:
        console.print("every trial's decision equals the original's" if same else
                      "[bold red]decisions differ from the original's[/bold red] (see "
                      f"{target / 'replay.json'})")
        if not same:
            raise typer.Exit(1)
