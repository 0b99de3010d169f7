"""The one error type the data layer raises for bad input."""

from __future__ import annotations

from pathlib import Path


class EpisodeFormatError(ValueError):
    """An episode file (or directory) that cannot be used as it is.

    ``str(err)`` is one line: ``"<file>: <key>: <problem>"``. The parts are kept as attributes so that
    callers (the CLI, tests) can inspect them without parsing the message.
    """

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file = str(file)
        self.key = key
        self.problem = " ".join(str(problem).split())  # keep it on one line
        super().__init__(f"{self.file}: {self.key}: {self.problem}")
