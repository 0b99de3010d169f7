"""act_iace.training.pause_clock: a process stopped with SIGSTOP and continued sees the pause, and only it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from act_iace.training import pause_clock
from act_iace.training.pause_clock import PauseClock

# the module alone, loaded from its file: the child need not import torch through act_iace.training
CHILD = """
import importlib.util, time
spec = importlib.util.spec_from_file_location("pause_clock", {path!r})
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
with module.PauseClock() as clock:
    print("ready", flush=True)
    start = time.monotonic()
    while time.monotonic() - start < {run_s}:
        time.sleep(0.05)
print(round(clock.paused_s, 3), flush=True)
"""


def _child(run_s: float) -> subprocess.Popen:
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(run_s=run_s, path=pause_clock.__file__)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None and proc.stdout.readline() == "ready\n"
    return proc


def test_a_stopped_process_counts_the_pause():
    proc = _child(run_s=2.0)
    time.sleep(0.3)
    stopped = time.monotonic()
    os.kill(proc.pid, signal.SIGSTOP)
    time.sleep(3.0)
    os.kill(proc.pid, signal.SIGCONT)
    pause = time.monotonic() - stopped  # at least 3 s; more if this process was late to wake
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0
    # the pause within a tick (0.25 s) either way, plus the child's wake-up; the 2 s of running not counted
    assert pause - 0.3 <= float(out) <= pause + 0.5


def test_a_running_process_has_no_pause():
    proc = _child(run_s=1.0)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0 and float(out) == 0.0


def test_the_tick_must_be_shorter_than_a_gap():
    with pytest.raises(ValueError, match="tick_s < gap_s"):
        PauseClock(tick_s=2.0, gap_s=1.0)
