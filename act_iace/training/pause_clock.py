"""Time a stopped process did not train: SIGSTOP, Ctrl-Z (SIGTSTP), a debugger's halt, a frozen container.

A run that is paused and continued later (`kill -STOP`, then `kill -CONT`; Ctrl-Z, then `fg`) sees the
wall clock jump over the pause. Left alone, that jump would count as training time in run.json's
`train_wall_s` and make the interval's `train/samples_per_s` a fraction of the real speed. A stopped
process gets no signal when it is stopped (SIGSTOP cannot be caught), so the pause is seen afterwards: a
thread wakes every `tick_s` seconds of the monotonic clock, which keeps running while the process is
stopped; a wake-up later than `gap_s` seconds after the previous one was a pause, and what it overran by
is added to `paused_s`. On a loaded machine a sleeping thread is late by milliseconds, not seconds, so
load is not counted as a pause.

    with PauseClock() as pauses:
        ...
        active = time.perf_counter() - start - pauses.paused_s
"""

from __future__ import annotations

import threading
import time
from types import TracebackType


class PauseClock:
    def __init__(self, tick_s: float = 0.25, gap_s: float = 2.0) -> None:
        if not 0 < tick_s < gap_s:
            raise ValueError(f"PauseClock: need 0 < tick_s < gap_s, got tick_s={tick_s}, gap_s={gap_s}")
        self.tick_s, self.gap_s = tick_s, gap_s
        self._paused = 0.0
        self._last = time.monotonic()  # the last time the thread or a reader looked
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._thread: threading.Thread | None = None

    @property
    def paused_s(self) -> float:
        """Seconds of pause so far, up to now: a pause that has just ended counts even if the thread has not
        woken up since (the caller may run first after SIGCONT)."""
        return self._observe()

    def _observe(self) -> float:
        with self._lock:
            now = time.monotonic()
            if now - self._last > self.gap_s:
                self._paused += now - self._last - self.tick_s
            self._last = now
            return self._paused

    def _run(self) -> None:
        while not self._done.wait(self.tick_s):
            self._observe()
        self._observe()

    def __enter__(self) -> PauseClock:
        self._last = time.monotonic()
        self._thread = threading.Thread(target=self._run, name="pause-clock", daemon=True)
        self._thread.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self._done.set()
        if self._thread is not None:
            self._thread.join()
