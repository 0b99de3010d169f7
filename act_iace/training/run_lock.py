"""One process owns a run directory at a time: an exclusive `flock` on `<run_dir>/.lock`.

The kernel drops the lock when its process ends, however it ends (SIGKILL, OOM, a lost node), so a lock
file left behind by a killed run never blocks a later `train.py resume=<run_dir>`; only a live owner does.
The file holds the owner's pid, host and start time, for the refusal message. It is never deleted:
unlinking a lock file lets a third process lock a new file while the second still holds the old one.
"""

from __future__ import annotations

import fcntl
import os
import socket
import time
from pathlib import Path

from act_iace.user_errors import UserError

LOCK_FILE = ".lock"


class RunLockedError(UserError):
    """The run directory is owned by another live process."""


class RunLock:
    def __init__(self, run_dir: str | os.PathLike) -> None:
        self.path = Path(run_dir) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> RunLock:
        """Take the lock or raise RunLockedError naming the directory and its owner."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown process"
            os.close(fd)
            raise RunLockedError(
                f"{self.path.parent}: run directory in use by {owner}; one process at a time "
                "(wait for it to end, or stop it, then resume)"
            ) from None
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
