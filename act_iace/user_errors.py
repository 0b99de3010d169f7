"""User errors at the entry points: one line on stderr and exit code 2; a bug keeps its traceback.

Every script (`train.py`, `eval.py`, `record.py`, `experiments/*.py`) and every `python -m` tool ends in

    run_main(main, "train.py")

A *user error* is a mistake in what the user asked for or gave us: missing data or run directory, an
unknown name, a bad config value, a malformed file (`UserError`, `EpisodeFormatError`, a missing file,
Hydra's and OmegaConf's config errors, a failed step of a driver). Anything else is a bug and is
re-raised untouched, so Python prints its traceback (exit code 1). A job that *stopped on request*
(`Stopped`: training after SIGTERM/SIGINT, its checkpoint saved) prints one line and exits 128 + the signal.

`--debug` anywhere on the command line, or `HYDRA_FULL_ERROR=1` set by the user, shows the full
traceback of user errors too. To see Hydra's errors as exceptions (not its own printed report), `run_main`
sets `HYDRA_FULL_ERROR=1` itself and marks it as its own, so that child processes (the grid's
`train.py`) still tell the user's setting from ours.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from typing import Any

from act_iace.data.errors import EpisodeFormatError

EXIT_USER_ERROR = 2
DEBUG_FLAG = "--debug"
_FULL_ERROR = "HYDRA_FULL_ERROR"
_OURS = "ACT_IACE_SET_HYDRA_FULL_ERROR"  # marks HYDRA_FULL_ERROR as set by run_main, not by the user


class UserError(ValueError):
    """A problem with the user's input; `str(err)` is the one line that is shown. A ValueError, so that
    callers that catch bad values keep working."""


class Stopped(BaseException):
    """A job that stopped on request (a signal) after saving what a rerun continues from. `run_main` prints
    `<prog>: <message>` and exits with `exit_code` (128 + the signal number, as a shell reports it). Not an
    Exception, like KeyboardInterrupt: a Hydra sweep records an Exception as a failed job and goes on to the
    next one, where a stop must end the sweep."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def _hydra_message(err: Exception) -> str:
    """Hydra's multi-line reports as one line; 'Available options' become a comma list."""
    text = str(err)
    options = re.search(r"Available options in '([^']*)':\n((?:\t.*\n?)+)", text)
    head = one_line(text.split("\n\n")[0].split("\nAvailable options")[0])
    if options:
        names = ", ".join(line.strip() for line in options.group(2).splitlines() if line.strip())
        head += f"; available options in '{options.group(1)}': {names}"
    cause = err.__cause__
    if cause is not None:
        head += f" ({one_line(str(cause).splitlines()[0] if str(cause) else type(cause).__name__)})"
    return head


def user_message(err: BaseException) -> str | None:
    """The one line for a user error, or None when `err` is a bug."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(err, (UserError, EpisodeFormatError)):
        return one_line(str(err))
    if isinstance(err, (FileNotFoundError, NotADirectoryError, IsADirectoryError)):
        return one_line(str(err))
    if isinstance(err, HydraException):
        return _hydra_message(err)
    if isinstance(err, OmegaConfBaseException):
        key = getattr(err, "full_key", None)
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        return one_line(f"{key}: {first}" if key and key not in first else first)
    if isinstance(err, subprocess.CalledProcessError):  # the child has printed its own error above
        cmd = err.cmd if isinstance(err.cmd, str) else " ".join(map(str, err.cmd))
        return f"step failed with exit code {err.returncode}: {cmd}"
    return None


def refuse_renamed_keys(overrides: Sequence[str], renamed: Mapping[str, str], note: str = "") -> None:
    """Refuse a command-line override of a renamed key (`old=...`, `+old=...`, `~old`) with one line that
    names the new key (`renamed`: old -> new), where Hydra would only say that it cannot override `old`."""
    for arg in overrides:
        key = arg.lstrip("+~").split("=", 1)[0]
        if key in renamed:
            raise UserError(f"{key}: renamed to {renamed[key]}" + (f"; {note}" if note else ""))


@contextmanager
def config_values(section: str = "config") -> Iterator[None]:
    """Turn the ValueError/TypeError/KeyError of converting the config to typed objects into a UserError:
    at that point they can only come from what the user wrote."""
    try:
        yield
    except UserError:
        raise
    except (ValueError, TypeError, KeyError) as err:
        text = err.args[0] if isinstance(err, KeyError) and err.args else err
        raise UserError(f"{section}: {one_line(str(text))}") from err


class _WithoutHydraJobLine:
    """sys.stderr minus Hydra's "Error executing job with overrides: [...]" (it writes that line itself
    before re-raising; the user typed the overrides, and the one line we print is the error)."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        if text.startswith("Error executing job with overrides:"):
            return len(text)
        return self._stream.write(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _user_wants_traceback(argv: list[str]) -> bool:
    debug = DEBUG_FLAG in argv[1:]
    while DEBUG_FLAG in argv[1:]:
        argv.remove(DEBUG_FLAG)
    return debug or (os.environ.get(_FULL_ERROR) == "1" and _OURS not in os.environ)


def run_main(main: Callable[[], Any], prog: str, argv: list[str] | None = None) -> Any:
    """Call `main()` (a `@hydra.main` function, or an argparse `main` returning an exit code) and report
    user errors as one line, `<prog>: error: <message>`, exit code 2. Removes `--debug` from `argv`."""
    argv = sys.argv if argv is None else argv
    if _user_wants_traceback(argv):
        os.environ[_FULL_ERROR] = "1"
        os.environ.pop(_OURS, None)  # children show tracebacks too
        return main()
    os.environ[_FULL_ERROR] = os.environ[_OURS] = "1"
    stderr, sys.stderr = sys.stderr, _WithoutHydraJobLine(sys.stderr)
    try:
        return main()
    except Stopped as err:
        print(f"{prog}: {one_line(str(err))}", file=stderr)
        raise SystemExit(err.exit_code) from None
    except Exception as err:
        message = user_message(err)
        if message is None:
            raise
        print(f"{prog}: error: {message}", file=stderr)
        raise SystemExit(EXIT_USER_ERROR) from None
    finally:
        sys.stderr = stderr
