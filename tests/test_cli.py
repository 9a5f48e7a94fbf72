"""The command line: bad input is one line on stderr and exit 2; nothing is touched."""

import hashlib
import os
import re
import subprocess
import sys

import pytest

from neurocoach.store import run_store


def neurocoach(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "neurocoach.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def assert_one_line_error(result, *words):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0]


def test_help_lists_every_option():
    result = neurocoach("demo", "--help")
    assert result.returncode == 0
    for option in ("--size", "--seed", "--out", "--resume"):
        assert option in result.stdout


@pytest.mark.parametrize(
    "args, words",
    [
        (["demo", "--size", "huge"], ["--size", "'small'", "'huge'"]),
        (["demo", "--seed", "-3"], ["--seed", "-3"]),
        (["demo", "--seed", "abc"], ["--seed", "'abc'"]),
        (["demo", "--seed", "1.5"], ["--seed", "'1.5'"]),
        (["demo", "--frobnicate"], ["--frobnicate"]),
    ],
)
def test_bad_option_values_exit_2_with_one_line(args, words, tmp_path):
    result = neurocoach(*args, "--out", str(tmp_path / "new"), cwd=tmp_path)
    assert_one_line_error(result, *words)
    assert not (tmp_path / "new").exists()


def test_resume_of_a_directory_that_is_not_a_run(tmp_path):
    assert_one_line_error(neurocoach("demo", "--resume", str(tmp_path)), "not a run directory")
    assert_one_line_error(neurocoach("demo", "--resume", str(tmp_path / "nope")),
                          "no such directory")


def test_resume_of_a_corrupt_store_leaves_it_untouched(tmp_path):
    store = tmp_path / run_store.STORE_FILENAME
    store.write_bytes(b"\x00garbage" * 512)
    before = hashlib.sha256(store.read_bytes()).hexdigest()
    assert_one_line_error(neurocoach("demo", "--resume", str(tmp_path)), "not a readable")
    assert hashlib.sha256(store.read_bytes()).hexdigest() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [run_store.STORE_FILENAME]


def test_resume_of_a_newer_schema_is_refused(tmp_path):
    import sqlite3

    run_store.create(tmp_path).close()
    db = sqlite3.connect(tmp_path / run_store.STORE_FILENAME)
    with db:
        db.execute("UPDATE meta SET value = '7' WHERE key = 'schema_version'")
    db.close()
    before = hashlib.sha256((tmp_path / run_store.STORE_FILENAME).read_bytes()).hexdigest()
    assert_one_line_error(neurocoach("demo", "--resume", str(tmp_path)), "schema version 7")
    assert hashlib.sha256((tmp_path / run_store.STORE_FILENAME).read_bytes()).hexdigest() == before


def test_out_that_already_holds_a_run_is_refused_and_untouched(tmp_path):
    run_store.create(tmp_path).close()
    (tmp_path / "results.json").write_text('{"keep": true}')
    digests = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in tmp_path.iterdir()}
    assert_one_line_error(neurocoach("demo", "--out", str(tmp_path)), "already holds files")
    assert {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in tmp_path.iterdir()} == digests


def test_out_and_resume_together_are_refused(tmp_path):
    assert_one_line_error(
        neurocoach("demo", "--out", str(tmp_path / "a"), "--resume", str(tmp_path)),
        "--out", "--resume")


def test_version_prints_the_package_s_version(capsys):
    from neurocoach import __version__
    from neurocoach.cli import main

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"neurocoach {__version__}"


def test_ctrl_c_says_what_was_kept_and_how_to_resume(tmp_path):
    """SIGINT (Ctrl-C) mid-run: exit 130 and the exact --resume command."""
    import signal
    import time

    run = tmp_path / "run"
    # a suite started in the background (nohup, CI) ignores SIGINT, and so would the child
    proc = subprocess.Popen([sys.executable, "-m", "neurocoach", "demo", "--out", str(run)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not (run / "run.sqlite").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err[-2000:]
    assert err.strip().splitlines()[-1] == (
        f"neurocoach: interrupted; everything committed so far is in {run}. Continue with: "
        f"neurocoach demo --resume {run}")


def test_help_shows_the_real_type_of_text_parsed_options(capsys, monkeypatch):
    from neurocoach.cli import main

    monkeypatch.setenv("COLUMNS", "80")
    main(["live", "run", "--help"])
    lines = capsys.readouterr().out.splitlines()
    shown = {name: next(line for line in lines if f"--{name} " in line)
             for name in ("seed", "trials", "ui-port", "paradigm")}
    assert "<int>" in shown["seed"] and "<int>" in shown["trials"]
    assert "<int>" in shown["ui-port"] and "<str>" in shown["paradigm"]


def test_the_cli_s_early_choices_are_the_library_s():
    """The choices the CLI checks before its heavy imports are the library's own."""
    from neurocoach.cli import DEMO_SIZES, DEMO_TEACHING_MODES
    from neurocoach.cli.eeg import SIMULATE_FORMATS, SIMULATE_PARADIGMS
    from neurocoach.eeg.io.dataset import FORMATS, PARADIGMS
    from neurocoach.experiments.seed000.study import SIZES, TEACHING_MODES

    assert (DEMO_SIZES, DEMO_TEACHING_MODES) == (SIZES, TEACHING_MODES)
    assert (SIMULATE_PARADIGMS, SIMULATE_FORMATS) == (PARADIGMS, FORMATS)


@pytest.mark.parametrize("args", [["demo", "--seed", "x"], ["demo", "--teaching-mode", "robot"],
                                  ["live", "run", "--paradigm", "seed001", "--seed", "x"],
                                  ["data", "simulate", "--paradigm", "seed9", "--out", "x"]])
def test_a_bad_value_is_told_before_the_heavy_imports(args):
    code = ("import sys\nfrom neurocoach.cli import main\ncode = main(sys.argv[1:])\n"
            "heavy = [m for m in ('mne', 'sklearn', 'torch', 'mujoco') if m in sys.modules]\n"
            "print(code, heavy)")
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, timeout=120)
    assert done.stdout.strip() == "2 []", (done.stdout, done.stderr[-1000:])


HELP_CHILD = """
import contextlib, io, json, sys
import typer
from neurocoach.cli import app, main
out, raw = {}, {}
root = typer.main.get_command(app)
for command in json.loads(sys.argv[1]):
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        main([*command, "--help"])
    out[" ".join(command)] = buffer.getvalue()
    click_command = root
    for name in command:
        click_command = click_command.commands[name]
    raw[" ".join(command)] = [getattr(p, "help", None) or "" for p in click_command.params]
print(json.dumps([out, raw]))
"""
COMMANDS = [["demo"], ["live", "virtual-lab"], ["live", "run"], ["live", "replay"],
            ["live", "brainflow"], ["data", "simulate"], ["decode", "benchmark"],
            ["learn", "compare"], ["robot", "evaluate"], ["experiment", "seed001"],
            ["experiment", "seed002"], ["experiment", "export-policy"]]


def test_every_help_text_reads_whole_at_80_columns():
    """Issue 25 item 4: help texts list their choices in full (the --algos list was cut)."""
    import json

    done = subprocess.run([sys.executable, "-c", HELP_CHILD, json.dumps(COMMANDS)],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "COLUMNS": "80", "TERM": "dumb"})
    helps, raw_helps = json.loads(done.stdout.splitlines()[-1])
    assert set(helps) == {" ".join(c) for c in COMMANDS}
    for command, text in helps.items():
        assert "Usage" in text, command
        assert "…" not in text, (command, [line for line in text.splitlines() if "…" in line])
        assert max(len(line) for line in text.splitlines()) <= 80, command
    # every algorithm, in order, over the wrapped lines (the box's borders left out)
    from neurocoach.experiments.seed002.config import ALGORITHM_NAMES

    seed002_help = " ".join(helps["experiment seed002"].replace("│", " ").split())
    assert "subset of: " + ", ".join(ALGORITHM_NAMES) + "." in seed002_help
    # rich reads "[word]" as markup and drops it: the --engine help lost its "[ray]" extra
    for command, texts in raw_helps.items():
        shown = " ".join(helps[command].split())
        for text in texts:
            for bracketed in re.findall(r"\[[a-z][^\]]*\]", text.replace("\\[", "[")):
                assert bracketed in shown, (command, bracketed)
    assert "the [ray] extra" in " ".join(helps["experiment seed002"].split())
