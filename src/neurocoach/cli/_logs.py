"""Where the command's messages go: the terminal, and a log file in the run directory.

Three verbosities, chosen by ``--quiet`` / ``--verbose`` anywhere on the command line:

* normal (default): the terminal shows progress bars, neurocoach's own warnings and the
  final tables; library warnings (scikit-learn's ``ConvergenceWarning``...) and MNE's
  chatter ("Reading 0 ... 34499") go to the run directory's ``run.log`` only;
* ``--verbose``: all of that on the terminal too, from INFO up;
* ``--quiet``: errors and the final summary only; no progress bars.

``run.log`` holds every record from INFO up, whatever the verbosity. Python's
``logging`` does the work (``captureWarnings`` turns warnings into records); MNE's logger
prints to stdout by itself, so it is made to hand its records to ours once MNE is loaded.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rich.progress import Progress

__all__ = ["LOG_FILENAME", "VERBOSITIES", "configure", "progress", "progress_disabled",
           "run_log", "status", "take_verbosity"]

#: The log file each run directory gets.
LOG_FILENAME = "run.log"
#: The three verbosities.
VERBOSITIES = ("quiet", "normal", "verbose")
_FLAGS = {"--quiet": "quiet", "-q": "quiet", "--verbose": "verbose", "-v": "verbose"}
_FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"
_state = {"verbosity": "normal"}


class _Terminal(logging.Filter):
    """What the terminal shows at the current verbosity (the file takes everything)."""

    def filter(self, record: logging.LogRecord) -> bool:
        verbosity = _state["verbosity"]
        if verbosity == "verbose":
            return True
        if verbosity == "quiet":
            return record.levelno >= logging.ERROR
        return record.levelno >= logging.WARNING and (
            record.name == "neurocoach" or record.name.startswith("neurocoach."))


def take_verbosity(argv: list[str]) -> tuple[str, list[str]]:
    """Remove ``--quiet``/``--verbose`` (``-q``/``-v``) from ``argv``; the verbosity named.

    They may stand anywhere (``neurocoach demo --quiet``); the last one wins.
    """
    verbosity, rest = "normal", []
    for arg in argv:
        if arg in _FLAGS:
            verbosity = _FLAGS[arg]
        else:
            rest.append(arg)
    return verbosity, rest


def configure(verbosity: str = "normal") -> None:
    """Set up the terminal handler and capture warnings; safe to call again."""
    _state["verbosity"] = verbosity if verbosity in VERBOSITIES else "normal"
    root = logging.getLogger()
    # INFO records are made only where someone reads them: --verbose, or a run's log file
    # (run_log lowers the level while it runs)
    root.setLevel(logging.INFO if _state["verbosity"] == "verbose" else logging.WARNING)
    for handler in list(root.handlers):
        if getattr(handler, "_neurocoach_terminal", False):
            root.removeHandler(handler)
    terminal = logging.StreamHandler(sys.stderr)
    terminal.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    terminal.addFilter(_Terminal())
    terminal._neurocoach_terminal = True  # type: ignore[attr-defined]
    root.addHandler(terminal)
    logging.captureWarnings(True)
    # MNE prints to stdout through its own handler from its import on; below --verbose
    # it keeps to warnings (and run_log hands those to the log file once MNE is loaded)
    if _state["verbosity"] != "verbose":
        os.environ.setdefault("MNE_LOGGING_LEVEL", "WARNING")


def progress_disabled() -> bool:
    """True under ``--quiet``: progress bars are not drawn."""
    return _state["verbosity"] == "quiet"


def progress(label: str, console) -> "Progress":
    """A progress bar with counts, elapsed time and an ETA; not drawn under ``--quiet``.

    ``label`` is rich markup and may name ``{task.description}``.
    """
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(TextColumn(label), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=console,
                    transient=False, disable=progress_disabled())


def status(console, text: str):
    """A spinner saying what runs, for work with no count to show; nothing under --quiet."""
    return contextlib.nullcontext() if progress_disabled() else console.status(text)


def _adopt_mne() -> tuple[list[logging.Handler], bool, int]:
    """Make MNE's logger (which prints to stdout itself) pass its records to ours.

    Returns what it had (handlers, propagate, level), for :func:`_release_mne`.
    """
    mne_logger = logging.getLogger("mne")
    had = (list(mne_logger.handlers), mne_logger.propagate, mne_logger.level)
    for handler in had[0]:
        mne_logger.removeHandler(handler)
    mne_logger.propagate = True
    mne_logger.setLevel(logging.INFO)  # its chatter reaches the log file, not the terminal
    return had


def _release_mne(had: tuple[list[logging.Handler], bool, int]) -> None:
    mne_logger = logging.getLogger("mne")
    handlers, mne_logger.propagate, level = had
    mne_logger.setLevel(level)
    for handler in handlers:
        mne_logger.addHandler(handler)


@contextlib.contextmanager
def run_log(run_dir: str | Path) -> Iterator[Path]:
    """Write every record from INFO up to ``run_dir/run.log`` while the block runs."""
    path = Path(run_dir) / LOG_FILENAME
    if not Path(run_dir).is_dir():  # a --resume of no directory: it is refused, not logged
        yield path
        return
    handler = logging.FileHandler(path, encoding="utf-8", delay=True)  # no record, no file
    handler.setLevel(logging.INFO)
    handler.setFormatter(logging.Formatter(_FORMAT))
    root = logging.getLogger()
    level = root.level
    if level > logging.INFO or level == logging.NOTSET:
        root.setLevel(logging.INFO)
    mne_had = _adopt_mne() if "mne" in sys.modules else None
    root.addHandler(handler)
    try:
        yield path
    finally:
        root.removeHandler(handler)
        handler.close()
        root.setLevel(level)
        if mne_had is not None:
            _release_mne(mne_had)
