"""One process writes a directory at a time: an exclusive, non-blocking `flock` on `<directory>/.lock`.

The kernel drops the lock when its process ends, however it ends (SIGKILL, OOM, a lost node), so a lock
file left behind by a killed writer never blocks the next run; only a live owner does. The file holds the
owner's pid, host and start time, for the refusal message. It is never deleted: unlinking a lock file lets
a third process lock a new file while the second still holds the old one.

Owners: a training run's directory (`act_iace.training.run_lock.RunLock`) and a demonstration directory
while `record.py` writes it (`act_iace.recording`).
"""

from __future__ import annotations

import fcntl
import os
import socket
import time
from pathlib import Path

from act_iace.user_errors import UserError

LOCK_FILE = ".lock"


class DirLockedError(UserError):
    """The directory is owned by another live process."""


class DirLock:
    """`with DirLock(directory): ...`; a live owner elsewhere raises `error` naming the directory, what it
    is (`what`), its owner and `advice`."""

    what = "directory"
    advice = "one process at a time (wait for it to end, or stop it)"
    error: type[DirLockedError] = DirLockedError

    def __init__(self, directory: str | os.PathLike) -> None:
        self.path = Path(directory) / LOCK_FILE
        self._fd: int | None = None

    def acquire(self) -> DirLock:
        """Take the lock or raise `self.error` naming the directory and its owner."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown process"
            os.close(fd)
            raise self.error(f"{self.path.parent}: {self.what} in use by {owner}; {self.advice}") from None
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()} since {stamp}\n".encode(), 0)
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> DirLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
