"""Dispatch `python -m act_iace.bench <name> [args]` to `act_iace.bench.<name>.main(args)`."""

from __future__ import annotations

import importlib
import sys

from act_iace.user_errors import UserError, run_main

BENCHMARKS = ("data", "model", "train", "sim", "eval", "gpu", "capacity")


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in BENCHMARKS:
        given = argv[0] if argv else "(none)"
        raise UserError(f"unknown benchmark {given!r}; known: {', '.join(BENCHMARKS)}")
    module = importlib.import_module(f"act_iace.bench.{argv[0]}")
    module.main(argv[1:])


if __name__ == "__main__":
    run_main(main, "act_iace.bench")
