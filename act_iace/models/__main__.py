"""`python -m act_iace.models summary [--json]`: parameter / forward-FLOP table at the paper config."""

from __future__ import annotations

import json
import sys

from act_iace.models.summary import format_table, summary_table
from act_iace.user_errors import UserError, run_main


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "summary" or set(argv[1:]) - {"--json"}:
        raise UserError("usage: python -m act_iace.models summary [--json]")
    rows = summary_table()
    if "--json" in argv:
        print(json.dumps(rows, indent=2))
        return
    print("Default (paper) config, 4 cameras 480x640, batch 1; FLOPs = 2 x MACs (torch FlopCounterMode).")
    print(format_table(rows))


if __name__ == "__main__":
    run_main(main, "act_iace.models")
