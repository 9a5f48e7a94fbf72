"""Child processes that end with the process that made them.

A worker pool or a helper process outlives a parent killed by SIGKILL unless the kernel
is told otherwise: ``prctl(PR_SET_PDEATHSIG)`` (Linux) sends the child a signal when its
parent dies, whatever killed it. No maintained library exposes this one call, so it is
written here with :mod:`ctypes`.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import os
import signal
import sys
from collections.abc import Callable

__all__ = ["die_with_parent", "dies_with_this_process"]

logger = logging.getLogger(__name__)

_PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM, parent_pid: int | None = None
                    ) -> None:  # pragma: no cover (in the child)
    """Ask the kernel to send ``sig`` to this process when its parent dies (Linux only).

    Call it first thing in the child (a pool's initializer, a ``preexec_fn``), with the
    parent's ``parent_pid`` taken in the parent (:func:`dies_with_this_process`): where
    the parent died before the call took effect, the child ends at once. Elsewhere than
    Linux, or where the C library has no ``prctl``, it does nothing but log.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        # the process's own symbols (libc's among them): no library search, which in a
        # preexec_fn would run a program between fork and exec
        failed = ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig)) != 0
    except (OSError, AttributeError):
        failed = True
    if failed:
        logger.warning("prctl(PR_SET_PDEATHSIG) is not available: this child may outlive "
                       "its parent")
        return
    if parent_pid is not None and os.getppid() != parent_pid:  # the parent has ended
        os.kill(os.getpid(), sig)


def dies_with_this_process(sig: int = signal.SIGTERM) -> Callable[[], None]:
    """A child's start-up hook (``initializer``, ``preexec_fn``) that ties its life to the
    calling process: :func:`die_with_parent` with this process's pid."""
    return functools.partial(die_with_parent, sig, os.getpid())
