"""Reading a run store from outside the process that writes it (the SIGKILL tests)."""

import sqlite3


def count_trials(path, table: str = "trials") -> int:
    """Rows committed to ``table`` of the store at ``path`` so far (trials by default);
    -1 while it cannot be read."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=0.1)
        try:
            return db.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return -1


def kill_after(child, store, n_trials: int, what: str, timeout_s: float = 120.0,
               table: str = "trials") -> None:
    """SIGKILL ``child`` once its store holds ``n_trials`` rows of ``table`` (trials by
    default); fail if it ended first."""
    import signal
    import time

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and child.poll() is None:
        if store.exists() and count_trials(store, table) >= n_trials:
            break
        time.sleep(0.01)
    assert child.poll() is None, f"the {what} ended before it could be killed"
    child.send_signal(signal.SIGKILL)
    child.wait()
