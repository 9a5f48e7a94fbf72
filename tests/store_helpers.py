"""Reading a run store from outside the process that writes it (the SIGKILL tests)."""

import sqlite3


def count_trials(path) -> int:
    """Trials committed in the store at ``path`` so far; -1 while it cannot be read."""
    try:
        db = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=0.1)
        try:
            return db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return -1
