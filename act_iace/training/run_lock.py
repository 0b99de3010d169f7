"""One process owns a run directory at a time: an exclusive `flock` on `<run_dir>/.lock`
(`act_iace.dir_lock`: dropped by the kernel when the owner dies, however it dies; the file is never deleted).
`train.py` takes it before it writes anything, and the grid's cells before they clear or export a run."""

from __future__ import annotations

from act_iace.dir_lock import LOCK_FILE, DirLock, DirLockedError

__all__ = ["LOCK_FILE", "RunLock", "RunLockedError"]


class RunLockedError(DirLockedError):
    """The run directory is owned by another live process."""


class RunLock(DirLock):
    what = "run directory"
    advice = "one process at a time (wait for it to end, or stop it, then resume)"
    error = RunLockedError
