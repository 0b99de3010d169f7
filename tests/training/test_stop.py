"""act_iace.training.stop: the first SIGTERM/SIGINT asks the run to stop, a second acts at once."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Callable, Iterator

import pytest

from act_iace.training.stop import StopOnSignal, StopRequested
from act_iace.user_errors import Stopped, run_main


@contextlib.contextmanager
def sigint_handler(handler: Callable[..., object]) -> Iterator[None]:
    """SIGINT goes to `handler` inside the block; whatever was there before is put back after it."""
    outer = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, outer if outer is not None else signal.SIG_DFL)


def test_the_first_signal_is_recorded_and_the_process_lives_on(capsys):
    before = signal.getsignal(signal.SIGTERM)
    with StopOnSignal() as stop:
        assert stop.signum is None
        os.kill(os.getpid(), signal.SIGTERM)  # the handler runs before kill returns to Python code
        assert stop.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before  # put back
    assert "SIGTERM: finishing the step in progress" in capsys.readouterr().err


def test_a_second_signal_acts_as_it_would_without_the_handler(capsys):
    # Start from Python's own SIGINT handler: a process started in the background by a non-interactive
    # shell (`nohup make test &`) begins with SIGINT ignored, and Python then keeps SIG_IGN, so there
    # "as it would without the handler" is to ignore the second signal too (the next test: any handler
    # that was there before gets the second signal).
    with sigint_handler(signal.default_int_handler):
        with pytest.raises(KeyboardInterrupt), StopOnSignal() as stop:
            signal.raise_signal(signal.SIGINT)
            assert stop.signum == signal.SIGINT
            signal.raise_signal(signal.SIGINT)  # Python's own SIGINT handler: KeyboardInterrupt
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert "SIGINT again: stopping at once" in capsys.readouterr().err


def test_a_second_signal_goes_to_the_handler_that_was_there_before():
    fired: list[int] = []
    with sigint_handler(lambda signum, frame: fired.append(signum)):
        with StopOnSignal() as stop:
            signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGINT)
            assert stop.signum == signal.SIGINT
        assert fired == [signal.SIGINT]


def test_outside_the_main_thread_it_installs_nothing():
    before, seen = signal.getsignal(signal.SIGTERM), []

    def body():
        with StopOnSignal() as stop:
            seen.append((signal.getsignal(signal.SIGTERM), stop.signum))

    thread = threading.Thread(target=body)
    thread.start()
    thread.join()
    assert seen == [(before, None)]


def test_run_main_prints_one_line_and_exits_128_plus_the_signal(capsys):
    def main():
        raise StopRequested(signal.SIGTERM, 1234, "outputs/x")

    with pytest.raises(SystemExit) as exit_info:
        run_main(main, "train.py", argv=["train.py"])
    assert exit_info.value.code == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "train.py: stopped by SIGTERM after step 1234, saved in outputs/x/checkpoints/last; continue with "
        "python train.py resume=outputs/x"
    ]
    assert issubclass(StopRequested, Stopped)
