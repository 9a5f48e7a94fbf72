"""The run store: trials committed one by one, bad stores refused without a write."""

import hashlib
import sqlite3

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.store import run_store
from neurocoach.store.run_store import Trial


def make_trial(session_id, index, reward=1.0):
    return Trial(session_id, index, state=3, action=17, success=True, miss_radial_m=0.1,
                 erd_detected=True, errp_probability=0.2, errp_detected=False,
                 reward=reward, params={"q": [0.1, 0.2]})


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_trials_round_trip_and_survive_reopening(tmp_path):
    store = run_store.create(tmp_path)
    run_id = store.add_run("seed000", {"size": "small"}, rng_seed=5)
    sid, done = store.session(run_id, "teaching", "expert-0", 3, {"tilt_rad": 0.1})
    assert not done
    store.add_trial(make_trial(sid, 0))
    store.add_trial(make_trial(sid, 1, reward=None))
    store.close()
    store = run_store.open_existing(tmp_path)
    assert store.run()["rng_seed"] == 5
    assert store.session(run_id, "teaching", "expert-0", 3, {}) == (sid, False)
    trials = store.trials(sid)
    assert [t.trial_index for t in trials] == [0, 1]
    assert trials[0] == make_trial(sid, 0)
    assert trials[1].reward is None
    assert store.count_trials(run_id, "teaching") == 2


def test_a_trial_cannot_be_stored_twice(tmp_path):
    store = run_store.create(tmp_path)
    run_id = store.add_run("seed000", {}, 0)
    sid, _ = store.session(run_id, "teaching", "e", 0, {})
    store.add_trial(make_trial(sid, 0))
    with pytest.raises(sqlite3.IntegrityError):
        store.add_trial(make_trial(sid, 0))
    assert store.count_trials(run_id) == 1


def test_checkpoints_round_trip(tmp_path):
    store = run_store.create(tmp_path)
    run_id = store.add_run("seed000", {}, 0)
    store.save_checkpoint(run_id, "expert-0", 12, {"a": np.arange(4)})
    n, arrays = store.load_checkpoint(run_id, "expert-0")
    assert n == 12
    np.testing.assert_array_equal(arrays["a"], np.arange(4))
    assert store.load_checkpoint(run_id, "expert-1") is None


def test_a_second_store_is_never_created_over_the_first(tmp_path):
    run_store.create(tmp_path).close()
    before = digest(tmp_path / run_store.STORE_FILENAME)
    with pytest.raises(InputError, match="already exists"):
        run_store.create(tmp_path)
    assert digest(tmp_path / run_store.STORE_FILENAME) == before


def test_a_corrupt_store_is_reported_and_left_untouched(tmp_path):
    path = tmp_path / run_store.STORE_FILENAME
    path.write_bytes(b"not a database" * 100)
    with pytest.raises(InputError, match="not a readable neurocoach run store"):
        run_store.open_existing(tmp_path)
    assert path.read_bytes() == b"not a database" * 100
    assert sorted(p.name for p in tmp_path.iterdir()) == [run_store.STORE_FILENAME]


def test_a_store_from_a_newer_schema_is_refused_and_left_untouched(tmp_path):
    run_store.create(tmp_path).close()
    path = tmp_path / run_store.STORE_FILENAME
    db = sqlite3.connect(path)
    with db:
        db.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    db.close()
    before = digest(path)
    with pytest.raises(InputError, match="schema version 99, newer"):
        run_store.open_existing(tmp_path)
    assert digest(path) == before


def test_a_directory_without_a_store_is_not_a_run(tmp_path):
    with pytest.raises(InputError, match="not a run directory"):
        run_store.open_existing(tmp_path)
    with pytest.raises(InputError, match="no such directory"):
        run_store.open_existing(tmp_path / "missing")


def test_a_store_is_created_with_its_run_in_one_step(tmp_path):
    # a process killed while creating leaves only a hidden temporary, never a store
    # without its run; the next creation replaces the temporary
    (tmp_path / f".{run_store.STORE_FILENAME}.creating").write_bytes(b"half")
    store = run_store.create(tmp_path, ("seed000", {"a": 1}, 7))
    with store:
        assert store.run()["rng_seed"] == 7 and store.run()["config"] == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir() if not p.name.endswith(("-wal", "-shm"))) \
        == [run_store.STORE_FILENAME]
    assert run_store.check_existing(tmp_path).name == run_store.STORE_FILENAME


def _store_with_pages(tmp_path, n_trials=400):
    store = run_store.create(tmp_path, ("live", {}, 0))
    run_id = int(store.run()["run_id"])
    for i in range(n_trials):
        store.add_live_trial(run_id, {"trial": i, "phase": "online", "note": "x" * 200})
    store.close()
    return tmp_path / run_store.STORE_FILENAME


def test_a_store_damaged_mid_file_is_refused_before_a_write(tmp_path):
    path = _store_with_pages(tmp_path)
    data = bytearray(path.read_bytes())
    page = 4096
    assert len(data) > 20 * page
    middle = (len(data) // page // 2) * page
    data[middle:middle + 2 * page] = np.random.default_rng(0).integers(
        0, 256, 2 * page, dtype=np.uint8).tobytes()  # two pages of noise, header intact
    path.write_bytes(bytes(data))
    before = digest(path)
    with pytest.raises(InputError, match="damaged|not a readable") as err:
        run_store.open_existing(tmp_path)
    assert "left untouched" in str(err.value) and "\n" not in str(err.value)
    assert digest(path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == [run_store.STORE_FILENAME]


def test_a_second_process_on_the_same_run_is_refused_at_once(tmp_path):
    path = _store_with_pages(tmp_path, n_trials=3)
    first = run_store.open_existing(tmp_path)
    before = digest(path)
    with pytest.raises(InputError, match="another neurocoach process is running this run"):
        run_store.open_existing(tmp_path)
    assert digest(path) == before
    first.close()  # the lock goes with the store
    run_store.open_existing(tmp_path).close()


def test_a_forked_worker_does_not_keep_the_run_s_lock(tmp_path):
    """A worker forked while the store is open (learn compare's pool) drops its copy of
    the lock: the run can be opened again while the worker still lives."""
    import os
    import signal

    _store_with_pages(tmp_path, n_trials=1)
    store = run_store.open_existing(tmp_path)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the worker: says it is up, then waits to be killed
        os.write(write, b"up")
        signal.pause()
        os._exit(0)
    try:
        assert os.read(read, 2) == b"up"
        store.close()
        run_store.open_existing(tmp_path).close()  # refused if the worker held the lock
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(read)
        os.close(write)


def test_a_store_that_fails_mid_run_ends_in_one_line(tmp_path, monkeypatch, capsys):
    from neurocoach.cli import main
    from neurocoach.experiments.seed000 import study

    def failing_run(*args, **kwargs):
        raise sqlite3.DatabaseError("database disk image is malformed")

    monkeypatch.setattr(study, "run", failing_run)
    code = main(["demo", "--size", "small", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "could not be read or written" in err[0] and "malformed" in err[0]
