"""A run's progress hook that stands for a kill: the run stops where a SIGKILL would,
between two steps, with its last checkpoint on disk and no result written."""

from __future__ import annotations

from collections.abc import Callable


class Killed(Exception):
    """Raised by :func:`kill_after`'s hook: the run was "killed"."""


def kill_after(n_steps: int) -> Callable[[int], None]:
    """An ``advance(n)`` hook that raises :class:`Killed` once more than ``n_steps``
    steps were told."""
    seen = [0]

    def advance(n: int) -> None:
        seen[0] += n
        if seen[0] > n_steps:
            raise Killed

    return advance
