"""Bad inputs through the command line, as a review would try them (issue 26).

Each row runs one command line in a process of its own (forked from one warmed-up
interpreter by ``tests/cli_driver.py``, through the console script's entry point) and
must end with exit status 2, one line on stderr naming the problem, no traceback, and
the working tree exactly as it was (no ``--out`` directory left behind, no file
changed).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurocoach.eeg.io.dataset import DATASET_FILE
from neurocoach.store import run_store

DRIVER = Path(__file__).with_name("cli_driver.py")


def _damaged_store(root):
    run = root / "damaged"
    run.mkdir()
    store = run_store.create(run, ("seed000", {}, 0))
    run_id = int(store.run()["run_id"])
    for i in range(300):
        store.add_live_trial(run_id, {"trial": i, "phase": "online", "pad": "x" * 200})
    store.close()
    path = run / run_store.STORE_FILENAME
    data = bytearray(path.read_bytes())
    middle = (len(data) // 4096 // 2) * 4096
    data[middle:middle + 8192] = np.random.default_rng(1).integers(
        0, 256, 8192, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(data))


def _setup(root):
    (root / "empty").mkdir()
    os.symlink(root / "nowhere", root / "dangling")
    os.symlink(root / "empty", root / "to-empty")
    (root / "afile").write_text("x")
    (root / "bad-key.yaml").write_text("paradigm: seed001\nstreemz: {}\n")
    (root / "not-yaml.yaml").write_text("paradigm: [seed001\n")
    (root / "bad-value.yaml").write_text("paradigm: seed001\nonline_trials: -4\n")
    _damaged_store(root)
    (root / "unknown-config").mkdir()
    run_store.create(root / "unknown-config", ("seed000", {"size": "small", "gravity": 3},
                                               0)).close()
    plans = {"plan-not-json": "{", "plan-list": "[]",
             "plan-unknown-key": json.dumps({"experiment": "seed002", "rng_seed": 0,
                                             "config": {"size": "small", "warp": 9}})}
    for name, text in plans.items():
        (root / name).mkdir()
        (root / name / "seed002_plan.json").write_text(text)
    descriptions = {"ds-list": [], "ds-files-5": {"files": 5},
                    "ds-no-path": {"files": [{"subject": "01", "session": "1"}]},
                    "ds-n-times": {"files": [{"path": "a.fif", "subject": "01", "session": "1",
                                              "n_times": "abc"}]},
                    "ds-outside": {"files": [{"path": "/etc/passwd", "subject": "01",
                                              "session": "1"}]},
                    "ds-dotdot": {"files": [{"path": "../afile", "subject": "01",
                                             "session": "1"}]}}
    for name, desc in descriptions.items():
        (root / name).mkdir()
        (root / name / DATASET_FILE).write_text(json.dumps(desc))


CASES = [
    # (id, args, words in the one line)
    ("out-dangling-link", ["demo", "--out", "dangling"], ["symbolic link", "nothing"]),
    ("out-link-to-empty-dir", ["demo", "--out", "to-empty"], ["symbolic link"]),
    ("out-under-a-file", ["demo", "--out", "afile/run"], ["afile", "is a file"]),
    ("out-name-too-long", ["demo", "--out", "r" * 300], ["255"]),
    ("out-is-a-file", ["demo", "--out", "afile"], ["is a file"]),
    ("resume-damaged-store", ["demo", "--resume", "damaged"], ["left untouched"]),
    ("live-config-unknown-key", ["live", "run", "--paradigm", "seed001", "--config",
                                 "bad-key.yaml", "--out", "new"], ["streemz"]),
    ("live-config-not-yaml", ["live", "run", "--paradigm", "seed001", "--config",
                              "not-yaml.yaml", "--out", "new"], ["not-yaml.yaml"]),
    ("live-config-bad-value", ["live", "run", "--paradigm", "seed001", "--config",
                               "bad-value.yaml", "--out", "new"], ["online_trials", "-4"]),
    ("live-resume-not-live", ["live", "run", "--paradigm", "seed001", "--resume", "damaged"],
     ["left untouched"]),
    ("live-replay-no-run", ["live", "replay", "empty", "--out", "new"], ["empty"]),
    ("live-speed-zero", ["live", "virtual-lab", "--paradigm", "seed001", "--speed", "0"],
     ["--speed"]),
    ("live-chunk-zero", ["live", "virtual-lab", "--paradigm", "seed001", "--chunk", "0"],
     ["--chunk"]),
    *[(f"decode-{name}", ["decode", "benchmark", "--paradigm", "seed001", "--data", name,
                          "--out", "new"], words)
      for name, words in [("ds-list", ["damaged", "JSON object"]),
                          ("ds-files-5", ["damaged", "'files'"]),
                          ("ds-no-path", ["files[0]", "'path'"]),
                          ("ds-n-times", ["n_times", "'abc'"]),
                          ("ds-outside", ["/etc/passwd", "leaves"]),
                          ("ds-dotdot", ["../afile", "leaves"])]],
    ("seed001-runs-beyond-memory", ["experiment", "seed001", "--runs", "1000000000000",
                                    "--out", "new"], ["--runs", "10000000"]),
    ("resume-unknown-config-key", ["demo", "--resume", "unknown-config"],
     ["'gravity'", "does not know"]),
    *[(f"seed002-resume-{name}", ["experiment", "seed002", "--resume", name], words)
      for name, words in [("plan-not-json", ["not a readable plan"]),
                          ("plan-list", ["a list, not a JSON object"]),
                          ("plan-unknown-key", ["'warp'", "does not know"])]],
    ("simulate-beyond-memory", ["data", "simulate", "--paradigm", "seed000", "--subjects",
                                "1000", "--sessions", "100", "--trials", "100000", "--out",
                                "new"], ["GiB of memory", "--trials"]),
    ("simulate-snr-zero", ["data", "simulate", "--paradigm", "seed001", "--snr", "0",
                           "--out", "new"], ["--snr", "(0, 100]"]),
    ("decode-data-missing", ["decode", "benchmark", "--paradigm", "seed001", "--data", "missing",
                             "--out", "new"],
     ["--data", "missing"]),
]


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Every row's exit status, stderr and whether the tree changed, in one driver run."""
    root = tmp_path_factory.mktemp("bad")
    _setup(root)
    spec = {"cwd": str(root), "rows": [c[1] for c in CASES]}
    done = subprocess.run([sys.executable, str(DRIVER)], input=json.dumps(spec),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return dict(zip([c[0] for c in CASES], json.loads(done.stdout), strict=True))


@pytest.mark.parametrize("name, words", [(c[0], c[2]) for c in CASES],
                         ids=[c[0] for c in CASES])
def test_a_bad_input_is_one_line_exit_2_and_changes_nothing(outcomes, name, words):
    result = outcomes[name]
    lines = result["stderr"].strip().splitlines()
    assert result["code"] == 2, (result["code"], result["stderr"][-2000:])
    assert len(lines) == 1 and "Traceback" not in result["stderr"], result["stderr"][-2000:]
    for word in words:
        assert word in lines[0], lines[0]
    assert not result["tree_changed"]


def test_the_driver_sees_a_traceback_and_a_changed_tree(tmp_path):
    """The table's checks can fail: a command that crashes, or writes, is seen."""
    spec = {"cwd": str(tmp_path), "entry": "probe", "rows": [["raise"], ["write", "made"]]}
    done = subprocess.run([sys.executable, str(DRIVER)], input=json.dumps(spec),
                          capture_output=True, text=True, timeout=300)
    crashed, wrote = json.loads(done.stdout)
    assert crashed["code"] == 1 and "Traceback" in crashed["stderr"]
    assert "RuntimeError: a bug" in crashed["stderr"] and not crashed["tree_changed"]
    assert wrote["code"] == 2 and wrote["tree_changed"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere: no unwritable parent")
def test_an_unwritable_parent_is_one_line(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        result = subprocess.run([sys.executable, "-m", "neurocoach", "demo", "--out",
                                 str(locked / "run")], capture_output=True, text=True,
                                timeout=120)
        assert result.returncode == 2 and "not writable" in result.stderr
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o755)


def test_a_read_only_run_directory_is_refused_before_any_work(tmp_path, monkeypatch):
    """--resume of a run this user cannot write fails at once, not after minutes of
    work (``os.access`` is stood in for: the suite may run as root, who writes anywhere)."""
    from neurocoach.experiments.seed000.study import run as run_seed000
    from neurocoach.store import run_dir

    run = tmp_path / "run"
    run.mkdir()
    run_store.create(run, ("seed000", {"size": "small"}, 0)).close()
    read_only = {run / run_store.STORE_FILENAME}
    real_access = os.access
    monkeypatch.setattr(run_dir.os, "access",
                        lambda p, mode: Path(p) not in read_only and real_access(p, mode))
    before = sorted((p.name, p.stat().st_mtime_ns) for p in run.iterdir())
    with pytest.raises(Exception, match="run.sqlite is not writable by this user"):
        run_seed000(run, resume=True)
    assert sorted((p.name, p.stat().st_mtime_ns) for p in run.iterdir()) == before
