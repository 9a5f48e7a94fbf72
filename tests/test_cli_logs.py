"""Issue 25 item 2: library warnings and MNE's chatter go to the run's log file; --quiet
and --verbose say what reaches the terminal."""

from __future__ import annotations

import subprocess
import sys

import pytest

from neurocoach.cli._logs import LOG_FILENAME, take_verbosity

CHILD = """
import logging, sys, warnings
import mne
from neurocoach.cli import _logs
_logs.configure(sys.argv[2])
with _logs.run_log(sys.argv[1]):
    warnings.warn("a library's ConvergenceWarning", UserWarning)
    logging.getLogger("neurocoach.study").warning("our own warning")
    logging.getLogger("neurocoach.study").info("our own progress note")
    mne.utils.logger.info("Reading 0 ... 34499")
    logging.getLogger("neurocoach.study").error("an error")
print("final summary")
"""
MESSAGES = ("a library's ConvergenceWarning", "our own warning", "our own progress note",
            "Reading 0 ... 34499", "an error")


@pytest.mark.parametrize("verbosity, on_terminal", [
    ("normal", {"our own warning", "an error"}),
    ("quiet", {"an error"}),
    ("verbose", set(MESSAGES)),
])
def test_what_reaches_the_terminal_and_what_the_log_file_keeps(tmp_path, verbosity,
                                                               on_terminal):
    done = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path), verbosity],
                          capture_output=True, text=True, timeout=120, check=True)
    terminal = done.stdout + done.stderr
    assert {m for m in MESSAGES if m in terminal} == on_terminal
    assert "final summary" in done.stdout
    log = (tmp_path / LOG_FILENAME).read_text()
    assert all(m in log for m in MESSAGES)  # the file keeps everything from INFO up


def test_quiet_and_verbose_may_stand_anywhere_and_the_last_wins():
    assert take_verbosity(["demo", "--quiet", "--seed", "1"]) == ("quiet",
                                                                  ["demo", "--seed", "1"])
    assert take_verbosity(["-v", "demo"]) == ("verbose", ["demo"])
    assert take_verbosity(["demo", "-q", "--verbose"]) == ("verbose", ["demo"])
    assert take_verbosity(["demo"]) == ("normal", ["demo"])


def test_quiet_data_simulate_prints_its_summary_alone(tmp_path):
    out = tmp_path / "data"
    done = subprocess.run([sys.executable, "-m", "neurocoach", "data", "simulate", "--paradigm",
                           "seed000", "--subjects", "1", "--sessions", "1", "--trials", "4",
                           "--format", "fif", "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stderr == "" and done.stdout.startswith("wrote 1 fif recordings")
