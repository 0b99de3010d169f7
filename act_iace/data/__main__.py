"""``python -m act_iace.data {inspect,validate} PATH``: describe or check ALOHA HDF5 episodes.

``validate`` decodes every frame; it exits 0 with a one-line summary, or 2 with the error line on stderr.
``export-lerobot SRC OUT`` writes SRC's episodes as a LeRobot v3.0 dataset (`lerobot_export.py`).
"""

from __future__ import annotations

import argparse
import json
import sys

from act_iace.data.errors import EpisodeFormatError
from act_iace.data.lerobot_cli import add_export_parser, run_export
from act_iace.data.summary import format_summary, summarize


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m act_iace.data", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for name, help_text in (("inspect", "describe episodes"), ("validate", "check every key and frame")):
        p = sub.add_parser(name, help=help_text)
        p.add_argument("path", help="an episode_*.hdf5 file or a directory of them")
        p.add_argument("--cameras", nargs="+", default=None, help="cameras that must be present")
        p.add_argument("--state-dim", type=int, default=14, help="expected state dimension (0: any)")
        if name == "inspect":
            p.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_export_parser(sub)
    args = parser.parse_args(argv)
    state_dim = args.state_dim or None
    if args.command == "export-lerobot":
        return run_export(args)
    try:
        summary = summarize(args.path, args.cameras, state_dim, decode=args.command == "validate")
    except EpisodeFormatError as err:
        print(err, file=sys.stderr)
        return 2
    if args.command == "validate":
        print(
            f"ok: {summary['path']}: {summary['episodes']} episode(s), {summary['steps']} steps, "
            f"cameras {', '.join(summary['cameras'])}, every frame decodes"
        )
    elif args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    return 0


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "act_iace.data"))
