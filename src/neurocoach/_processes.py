"""Child processes that end with the process that made them.

A worker pool or a helper process outlives a parent killed by SIGKILL unless the kernel
is told otherwise: ``prctl(PR_SET_PDEATHSIG)`` (Linux) sends the child a signal when its
parent dies, whatever killed it. No maintained library exposes this one call, so it is
written here with :mod:`ctypes`.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

__all__ = ["die_with_parent"]

_PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM) -> None:  # pragma: no cover (in the child)
    """Ask the kernel to send ``sig`` to this process when its parent dies (Linux only).

    Call it first thing in the child (a pool's initializer, a ``preexec_fn``). Where the
    parent died before the call, the child ends at once. Elsewhere than Linux it does
    nothing.
    """
    if not sys.platform.startswith("linux"):
        return
    parent = os.getppid()
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig))
    if os.getppid() != parent:  # the parent ended before the call took effect
        os.kill(os.getpid(), sig)
