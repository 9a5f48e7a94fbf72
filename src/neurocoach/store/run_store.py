"""The run store: one SQLite file per run directory, every trial committed as it happens.

Tables
------
``meta``
    ``schema_version``, the neurocoach version that created the file, the creation time.
``runs``
    One row per run: its kind (``"seed000"``), the JSON config, ``rng_seed``, status.
``sessions``
    A unit of work within a run, named by ``phase`` (``"teaching"``, ``"test"``,
    ``"coaching"``...), ``participant`` and ``state``; ``completed`` is set when its last
    trial is in.
``trials``
    One row per throw: state, action index, the true outcome and miss distance, the
    decoded events (ERD/ERS detected, ErrP probability and decision), the reward the
    learner received (NULL when the trial was not used) and the continuous throw
    parameters as JSON. ``(session_id, trial_index)`` is unique, so a trial can never be
    counted twice.
``checkpoints``
    Named snapshots (``numpy.savez`` bytes, read back without pickle): learner state
    taken at session ends, where the trial log is the source of truth and a checkpoint
    only a speed-up; and, for runs without trials (``learn compare``), each finished
    batch of work, which a resumed run reads instead of doing again.
``live_trials``
    A live session's trials (schema 2): the record ``live.json`` holds, as JSON, and the
    trial's EEG windows (``numpy.savez`` bytes) where the session needs them again
    (calibration). ``(run_id, trial_index)`` is unique.
``live_faults``
    What went wrong during a live session, as it happened (JSON).

The file is opened in WAL mode. :func:`open_existing` checks a store read-only before
anything writes to it, so a corrupt file or one from a newer schema is reported and left
exactly as it was.

A process forked while a store is open (a worker pool) does not keep the run's lock: a
parent killed with its workers still alive can be resumed at once.
"""

from __future__ import annotations

import fcntl
import io
import json
import logging
import os
import sqlite3
import weakref
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach import __version__
from neurocoach._validate import MAX_SEED, InputError, check_int
from neurocoach.store.run_dir import check_resumable, new_run_dir

logger = logging.getLogger(__name__)

SCHEMA_VERSION = 2
STORE_FILENAME = "run.sqlite"

_INSERT_RUN = ("INSERT INTO runs (kind, config_json, rng_seed, status, created_at) "
               "VALUES (?, ?, ?, 'running', ?)")
_SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE runs (
    run_id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    config_json TEXT NOT NULL,
    rng_seed INTEGER NOT NULL,
    status TEXT NOT NULL,
    created_at TEXT NOT NULL
);
CREATE TABLE sessions (
    session_id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    phase TEXT NOT NULL,
    participant TEXT NOT NULL,
    state INTEGER NOT NULL,
    config_json TEXT NOT NULL,
    completed INTEGER NOT NULL DEFAULT 0,
    UNIQUE (run_id, phase, participant, state)
);
CREATE TABLE trials (
    trial_id INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES sessions(session_id),
    trial_index INTEGER NOT NULL,
    state INTEGER NOT NULL,
    action INTEGER,
    success INTEGER NOT NULL,
    miss_radial_m REAL,
    erd_detected INTEGER,
    errp_probability REAL,
    errp_detected INTEGER,
    reward REAL,
    params_json TEXT NOT NULL,
    UNIQUE (session_id, trial_index)
);
CREATE TABLE checkpoints (
    checkpoint_id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    name TEXT NOT NULL,
    n_trials INTEGER NOT NULL,
    blob BLOB NOT NULL,
    UNIQUE (run_id, name)
);
CREATE TABLE live_trials (
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    trial_index INTEGER NOT NULL,
    phase TEXT NOT NULL,
    record_json TEXT NOT NULL,
    windows BLOB,
    UNIQUE (run_id, trial_index)
);
CREATE TABLE live_faults (
    fault_id INTEGER PRIMARY KEY,
    run_id INTEGER NOT NULL REFERENCES runs(run_id),
    fault_json TEXT NOT NULL
);
"""


@dataclass(frozen=True)
class Trial:
    """One stored throw. ``reward`` is None when the learner did not use the trial."""

    session_id: int
    trial_index: int
    state: int
    action: int | None
    success: bool
    miss_radial_m: float | None
    erd_detected: bool | None
    errp_probability: float | None
    errp_detected: bool | None
    reward: float | None
    params: dict[str, Any]


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


#: The stores open in this process (a forked child drops their locks).
_OPEN: weakref.WeakSet[RunStore] = weakref.WeakSet()


def _drop_locks_in_child() -> None:  # pragma: no cover (runs in the forked child)
    """After a fork, the child closes its copies of the run directories' lock.

    An ``flock`` belongs to the open file, which a fork shares: a worker that outlived its
    killed parent would otherwise hold the run's lock, and ``--resume`` be refused until
    it ended. The child never writes the store (only the parent does).
    """
    for store in list(_OPEN):
        if store._lock_fd is not None:
            os.close(store._lock_fd)
            store._lock_fd = None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_locks_in_child)


class RunStore:
    """A run's SQLite store. Create with :func:`create` or :func:`open_existing`."""

    def __init__(self, connection: sqlite3.Connection, path: Path,
                 lock_fd: int | None = None) -> None:
        self._db = connection
        self.path = path
        self._lock_fd = lock_fd  # the run directory's lock, held while open
        _OPEN.add(self)

    # --------------------------------------------------------------- runs
    def add_run(self, kind: str, config: dict[str, Any], rng_seed: int) -> int:
        with self._db:
            cur = self._db.execute(
                _INSERT_RUN, (kind, json.dumps(config, sort_keys=True), int(rng_seed), _now()))
        return int(cur.lastrowid)

    def run(self) -> dict[str, Any]:
        """Return the (single) run of this store: kind, config, rng_seed, status."""
        row = self._db.execute(
            "SELECT run_id, kind, config_json, rng_seed, status FROM runs ORDER BY run_id"
        ).fetchone()
        if row is None:
            raise InputError(f"{self.path} holds no run; start a new one with --out.")
        return {
            "run_id": row[0], "kind": row[1], "config": json.loads(row[2]),
            "rng_seed": row[3], "status": row[4],
        }

    def set_status(self, run_id: int, status: str) -> None:
        with self._db:
            self._db.execute("UPDATE runs SET status = ? WHERE run_id = ?", (status, run_id))

    # ----------------------------------------------------------- sessions
    def session(
        self, run_id: int, phase: str, participant: str, state: int, config: dict[str, Any]
    ) -> tuple[int, bool]:
        """Return ``(session_id, completed)``, creating the session if it is new."""
        row = self._db.execute(
            "SELECT session_id, completed FROM sessions WHERE run_id = ? AND phase = ? "
            "AND participant = ? AND state = ?",
            (run_id, phase, participant, int(state)),
        ).fetchone()
        if row is not None:
            return int(row[0]), bool(row[1])
        with self._db:
            cur = self._db.execute(
                "INSERT INTO sessions (run_id, phase, participant, state, config_json) "
                "VALUES (?, ?, ?, ?, ?)",
                (run_id, phase, participant, int(state), json.dumps(config, sort_keys=True)),
            )
        return int(cur.lastrowid), False

    def complete_session(self, session_id: int) -> None:
        with self._db:
            self._db.execute(
                "UPDATE sessions SET completed = 1 WHERE session_id = ?", (session_id,)
            )

    # ------------------------------------------------------------- trials
    def add_trial(self, trial: Trial) -> None:
        """Insert and commit one trial; raises if that trial index is already stored."""
        with self._db:
            self._db.execute(
                "INSERT INTO trials (session_id, trial_index, state, action, success, "
                "miss_radial_m, erd_detected, errp_probability, errp_detected, reward, "
                "params_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    trial.session_id, trial.trial_index, trial.state,
                    None if trial.action is None else int(trial.action),
                    int(trial.success), _nullable_float(trial.miss_radial_m),
                    _nullable_int(trial.erd_detected),
                    _nullable_float(trial.errp_probability),
                    _nullable_int(trial.errp_detected), _nullable_float(trial.reward),
                    json.dumps(trial.params, sort_keys=True),
                ),
            )

    def trials(self, session_id: int) -> list[Trial]:
        """Return a session's trials in trial order."""
        rows = self._db.execute(
            "SELECT session_id, trial_index, state, action, success, miss_radial_m, "
            "erd_detected, errp_probability, errp_detected, reward, params_json "
            "FROM trials WHERE session_id = ? ORDER BY trial_index",
            (session_id,),
        ).fetchall()
        return [_trial_from_row(r) for r in rows]

    def iter_trials(self, run_id: int, phase: str) -> Iterator[tuple[str, Trial]]:
        """Yield ``(participant, trial)`` of a phase in session then trial order."""
        rows = self._db.execute(
            "SELECT s.participant, t.session_id, t.trial_index, t.state, t.action, "
            "t.success, t.miss_radial_m, t.erd_detected, t.errp_probability, "
            "t.errp_detected, t.reward, t.params_json FROM trials t JOIN sessions s "
            "ON s.session_id = t.session_id WHERE s.run_id = ? AND s.phase = ? "
            "ORDER BY s.session_id, t.trial_index",
            (run_id, phase),
        )
        for row in rows:
            yield row[0], _trial_from_row(row[1:])

    def count_trials(self, run_id: int, phase: str | None = None) -> int:
        query = (
            "SELECT COUNT(*) FROM trials t JOIN sessions s ON s.session_id = t.session_id "
            "WHERE s.run_id = ?"
        )
        args: tuple[Any, ...] = (run_id,)
        if phase is not None:
            query += " AND s.phase = ?"
            args += (phase,)
        return int(self._db.execute(query, args).fetchone()[0])

    # -------------------------------------------------------- checkpoints
    def save_checkpoint(
        self, run_id: int, name: str, n_trials: int, arrays: dict[str, np.ndarray]
    ) -> None:
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO checkpoints (run_id, name, n_trials, blob) "
                "VALUES (?, ?, ?, ?)",
                (run_id, name, int(n_trials), buffer.getvalue()),
            )

    def load_checkpoint(self, run_id: int, name: str) -> tuple[int, dict[str, np.ndarray]] | None:
        row = self._db.execute(
            "SELECT n_trials, blob FROM checkpoints WHERE run_id = ? AND name = ?",
            (run_id, name),
        ).fetchone()
        if row is None:
            return None
        with np.load(io.BytesIO(row[1])) as data:
            return int(row[0]), {k: data[k] for k in data.files}

    # --------------------------------------------------------- live sessions
    def add_live_trial(self, run_id: int, record: dict[str, Any],
                       windows: dict[str, np.ndarray] | None = None) -> None:
        """Insert and commit one live trial; raises if its index is already stored."""
        blob = None
        if windows is not None:
            buffer = io.BytesIO()
            np.savez(buffer, **windows)
            blob = buffer.getvalue()
        with self._db:
            self._db.execute(
                "INSERT INTO live_trials (run_id, trial_index, phase, record_json, windows) "
                "VALUES (?, ?, ?, ?, ?)",
                (run_id, int(record["trial"]), str(record["phase"]),
                 json.dumps(record, sort_keys=True), blob))

    def live_trials(self, run_id: int) -> list[tuple[dict[str, Any], dict[str, np.ndarray] | None]]:
        """The live trials in order: ``(record, windows or None)`` each."""
        rows = self._db.execute(
            "SELECT record_json, windows FROM live_trials WHERE run_id = ? "
            "ORDER BY trial_index", (run_id,)).fetchall()
        out = []
        for record, blob in rows:
            windows = None
            if blob is not None:
                with np.load(io.BytesIO(blob)) as data:  # allow_pickle is False
                    windows = {k: data[k] for k in data.files}
            out.append((json.loads(record), windows))
        return out

    def add_live_fault(self, run_id: int, fault: dict[str, Any]) -> None:
        """Record one fault of a live session."""
        with self._db:
            self._db.execute("INSERT INTO live_faults (run_id, fault_json) VALUES (?, ?)",
                             (run_id, json.dumps(fault, sort_keys=True)))

    def live_faults(self, run_id: int) -> list[dict[str, Any]]:
        """The faults of a live session, in order."""
        rows = self._db.execute("SELECT fault_json FROM live_faults WHERE run_id = ? "
                                "ORDER BY fault_id", (run_id,)).fetchall()
        return [json.loads(r[0]) for r in rows]

    def close(self) -> None:
        self._db.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the lock
            self._lock_fd = None

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _nullable_float(value: float | None) -> float | None:
    return None if value is None else float(value)


def _nullable_int(value: bool | None) -> int | None:
    return None if value is None else int(bool(value))


def _nullable_bool(value: int | None) -> bool | None:
    return None if value is None else bool(value)


def _trial_from_row(row: tuple[Any, ...]) -> Trial:
    return Trial(
        session_id=row[0], trial_index=row[1], state=row[2], action=row[3],
        success=bool(row[4]), miss_radial_m=row[5], erd_detected=_nullable_bool(row[6]),
        errp_probability=row[7], errp_detected=_nullable_bool(row[8]), reward=row[9],
        params=json.loads(row[10]),
    )


def _lock(run_dir: Path) -> int:
    """Take the run directory's lock (an ``flock`` on the directory itself), or refuse.

    One process at a time writes a run: a second one resuming the same directory is
    refused at once, not minutes later on a duplicate trial. The lock creates no file
    and dies with its process (a killed run leaves no stale lock).
    """
    fd = os.open(run_dir, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise InputError(f"{run_dir}: another neurocoach process is running this run "
                         "(it holds the directory's lock); wait for it to end, or give "
                         "another directory.") from None
    return fd


def _open_locked(path: Path) -> RunStore:
    fd = _lock(path.parent)
    try:
        return RunStore(_connect(path), path, fd)
    except BaseException:
        os.close(fd)
        raise


def _connect(path: Path) -> sqlite3.Connection:
    db = sqlite3.connect(path, isolation_level="DEFERRED")
    db.execute("PRAGMA journal_mode=WAL")
    db.execute("PRAGMA synchronous=NORMAL")
    db.execute("PRAGMA foreign_keys=ON")
    return db


def create(run_dir: Path, run: tuple[str, dict[str, Any], int] | None = None) -> RunStore:
    """Create a new store in ``run_dir`` (which must not already hold one).

    The store appears whole or not at all: tables, metadata and the run given as
    ``run = (kind, config, rng_seed)`` are written to a temporary file that is then
    linked to :data:`STORE_FILENAME` (a link fails if the name exists), so a process
    killed while creating it leaves no store that ``--resume`` would refuse (no schema,
    or no run). The run's id is ``store.run()["run_id"]``.
    """
    path = Path(run_dir) / STORE_FILENAME
    if path.exists():
        raise InputError(f"{path} already exists; choose a new --out or use --resume.")
    tmp = path.with_name(f".{path.name}.creating")
    tmp.unlink(missing_ok=True)  # left by a process killed while creating
    db = sqlite3.connect(tmp, isolation_level=None)
    try:
        db.executescript("BEGIN;" + _SCHEMA + "COMMIT;")
        with db:
            db.execute("BEGIN")
            db.executemany(
                "INSERT INTO meta (key, value) VALUES (?, ?)",
                [("schema_version", str(SCHEMA_VERSION)), ("neurocoach_version", __version__),
                 ("created_at", _now())],
            )
            if run is not None:
                kind, config, rng_seed = run
                db.execute(_INSERT_RUN, (kind, json.dumps(config, sort_keys=True),
                                         int(rng_seed), _now()))
        db.close()
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise InputError(f"{path} already exists; choose a new --out or use "
                             "--resume.") from None
    finally:
        db.close()
        tmp.unlink(missing_ok=True)
    return _open_locked(path)


def check_existing(run_dir: Path, option: str = "--resume") -> Path:
    """Check, without writing, that ``run_dir`` holds a store this version can use.

    Returns the store's path. Raises :class:`InputError` for a directory that is not a
    run, a file that is not a SQLite database or lacks neurocoach's tables, or a schema
    newer than this version knows.
    """
    run_dir = Path(run_dir)
    path = run_dir / STORE_FILENAME
    if not run_dir.is_dir():
        raise InputError(f"{option} {run_dir}: no such directory; give a run directory.")
    if not path.is_file():
        raise InputError(
            f"{option} {run_dir}: not a run directory (no {STORE_FILENAME}); "
            "give a directory that a neurocoach command's --out wrote."
        )
    sidecars = [path.with_name(path.name + suffix) for suffix in ("-wal", "-shm")]
    existed = [p.exists() for p in sidecars]
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            # before anything else reads it: a damaged page fails here, not mid-run
            problems = [r[0] for r in db.execute("PRAGMA quick_check").fetchall()]
            if problems != ["ok"]:
                raise InputError(
                    f"{path} is damaged (sqlite quick_check: {problems[0]}); it was left "
                    "untouched: restore it from a copy, or start a new run with --out.")
            rows = dict(db.execute("SELECT key, value FROM meta").fetchall())
            db.execute("SELECT COUNT(*) FROM trials").fetchone()
        finally:
            db.close()
            for sidecar, was_there in zip(sidecars, existed):
                # a read-only reader of a WAL database leaves index files it made
                if not was_there and sidecar.exists():
                    sidecar.unlink()
    except sqlite3.DatabaseError as err:
        raise InputError(
            f"{path} is not a readable neurocoach run store ({err}); it was left "
            "untouched: start a new run with --out."
        ) from None
    try:
        version = int(rows["schema_version"])
    except (KeyError, ValueError):
        raise InputError(f"{path} has no schema version; it is not a neurocoach store.") from None
    if version > SCHEMA_VERSION:
        raise InputError(
            f"{path} has schema version {version}, newer than this neurocoach "
            f"({__version__}) reads (<= {SCHEMA_VERSION}); upgrade neurocoach to resume it."
        )
    return path


def open_existing(run_dir: Path) -> RunStore:
    """Open the store of ``run_dir`` for resuming, after :func:`check_existing`."""
    path = check_existing(run_dir)
    check_resumable(run_dir)
    return _open_locked(path)


def resume_run(run_dir: Path, kind: str, config_class: type, results_filename: str
               ) -> tuple[RunStore, Any, int, int]:
    """Open a stopped run of ``kind`` for ``--resume``: its store, config, seed and run id.

    Refused, in one line and with nothing changed: a run whose results file exists (it is
    complete), a store of another kind, and a stored config this version cannot rebuild
    (:func:`neurocoach._validate.stored_config`).
    """
    from neurocoach._validate import stored_config

    run_dir = Path(run_dir)
    if (run_dir / results_filename).exists():
        raise InputError(f"--resume {run_dir}: the run is complete ({results_filename} "
                         "exists); nothing to resume.")
    store = open_existing(run_dir)
    try:
        stored = store.run()
        if stored["kind"] != kind:
            raise InputError(f"--resume {run_dir}: a {stored['kind']!r} run, not {kind!r}.")
        config = stored_config(config_class, stored["config"], f"--resume {run_dir}")
    except InputError:
        store.close()
        raise
    return store, config, int(stored["rng_seed"]), int(stored["run_id"])


def begin_run(run_dir: Path | None, kind: str, config_class: type, results_filename: str, *,
              resume: bool, config: Any, rng_seed: int) -> tuple[Path, RunStore, Any, int, int]:
    """A resumable command's start: a new run's store, or a stopped run's for ``--resume``.

    New: ``rng_seed`` is checked, a fresh run directory is made
    (:func:`~neurocoach.store.run_dir.new_run_dir`; one that holds anything is refused)
    and a store created with ``(kind, config.to_dict(), rng_seed)``. Resumed: the stored
    config and seed (:func:`resume_run`; ``config`` and ``rng_seed`` are ignored).

    Returns
    -------
    (run_dir, store, config, rng_seed, run_id)
    """
    if resume:
        store, config, rng_seed, run_id = resume_run(Path(run_dir), kind, config_class,
                                                     results_filename)
        return Path(run_dir), store, config, rng_seed, run_id
    rng_seed = check_int("seed", rng_seed, min_value=0, max_value=MAX_SEED)
    directory = new_run_dir(run_dir, kind, resumable=True)
    store = create(directory, (kind, config.to_dict(), rng_seed))
    return directory, store, config, rng_seed, int(store.run()["run_id"])
