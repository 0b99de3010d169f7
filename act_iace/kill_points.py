"""Named kill points for the fault tests (tests/test_faults.py, docs/reliability.md).

`ACT_IACE_KILL_AT=<point>` or `<point>#<n>` makes this process SIGKILL itself the n-th time (default: the
first) it reaches `kill_point("<point>")`: a real kill -9 at an exact place, e.g. inside a file write,
which an outside timer can only hit by luck. `<point>#<n>@<SIGNAL>` sends that signal instead (e.g.
`train_step#5@SIGTERM`: what a scheduler sends, at the end of the 5th training step). Unset (always,
outside the tests), a kill point is one environment lookup. Points: `episode_write` (an HDF5 episode half
written), `checkpoint_write` (policy files written, training state not), `checkpoint_swap` (old
checkpoint renamed away, new one not yet in place), `train_step` (a training step done, its logging,
validation and checkpoint too), `write:<file name>` (an atomic write's temporary complete, not yet
renamed), `eval_episode` (an evaluation episode rolled out, its record not yet appended).
"""

from __future__ import annotations

import os
import signal

ENV = "ACT_IACE_KILL_AT"
_reached: dict[str, int] = {}  # per process: how often each armed point was reached


def kill_point(name: str) -> None:
    spec = os.environ.get(ENV)
    if not spec:
        return
    spec, _, signame = spec.partition("@")
    point, _, nth = spec.partition("#")
    if point != name:
        return
    _reached[name] = _reached.get(name, 0) + 1
    if _reached[name] == int(nth or 1):
        os.kill(os.getpid(), signal.Signals[signame] if signame else signal.SIGKILL)
