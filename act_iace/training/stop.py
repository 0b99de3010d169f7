"""Stop a training run cleanly on SIGTERM or SIGINT: finish the step, save `checkpoints/last`, exit.

A cluster's scheduler (SLURM at the time limit or on preemption, `scancel`), `kill`, a session that ends,
or Ctrl-C sends SIGTERM or SIGINT. Inside `Trainer.fit` the first of them only asks the run to stop: the
step in progress finishes, `checkpoints/last` is written at that step (so the resumed run repeats nothing,
instead of every step since the last periodic checkpoint), run.json says `interrupted`, and the process
exits with 128 + the signal number (143 for SIGTERM, 130 for SIGINT), as a shell reports a process that
the signal killed. A second signal acts at once, as it would without us (SIGTERM kills, SIGINT raises
KeyboardInterrupt): the run is then left as a SIGKILL leaves it, resumable from the previous checkpoint.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Any

from act_iace.user_errors import Stopped

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class StopRequested(Stopped):
    """Raised by the trainer after saving `checkpoints/last` at `step` because signal `signum` came."""

    def __init__(self, signum: int, step: int, run_dir: str) -> None:
        self.signum, self.step = signum, step
        name = signal.Signals(signum).name
        super().__init__(
            f"stopped by {name} after step {step}, saved in {run_dir}/checkpoints/last; continue with "
            f"python train.py resume={run_dir}",
            exit_code=128 + signum,
        )


class StopOnSignal:
    """`with StopOnSignal() as stop:` ... `stop.signum` is the first SIGTERM/SIGINT received, or None.

    Handlers are installed only in the main thread (Python allows no other) and the previous ones are put
    back on exit; elsewhere the context does nothing and `signum` stays None."""

    def __init__(self, message: str = "finishing the step in progress, then saving checkpoints/last") -> None:
        self.message = message
        self.signum: int | None = None
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for s in SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._previous.items():  # None: a handler not set from Python, i.e. the default
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        self._previous.clear()

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        name = signal.Signals(signum).name
        if self.signum is not None:  # the second one: what it would have done without us, now
            self.__exit__()
            print(f"{name} again: stopping at once", file=sys.stderr, flush=True)
            signal.raise_signal(signum)
            return
        self.signum = signum
        print(f"{name}: {self.message} (send it again to stop at once)", file=sys.stderr, flush=True)
