"""Worker processes that end with their parent.

A parent killed with SIGKILL runs no cleanup, so its `multiprocessing` workers (daemon or not) would live
on: recording or rolling out episodes nobody collects, or blocked for ever on a queue. On Linux the
kernel can deliver SIGKILL to a child when its parent dies (`prctl(PR_SET_PDEATHSIG)`); elsewhere this is
a no-op.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Call first thing in a worker process: SIGKILL this process when its parent ends."""
    if not sys.platform.startswith("linux"):
        return
    parent = os.getppid()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent ended before the request took effect
        os.kill(os.getpid(), signal.SIGKILL)
