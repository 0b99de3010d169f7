"""What the per-checkpoint diagnostics (`sensitivity`, `consistency`) share on the command line: the
checkpoints and evaluation seeds they take, and one table or JSON object as output."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from act_iace.data.aloha import EVAL_SEED_START
from act_iace.user_errors import UserError


def parser(description: str, episodes: int, episodes_help: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("checkpoints", nargs="+", type=Path, help="checkpoint directories (with policy.json)")
    ap.add_argument("--episodes", type=int, default=episodes, help=episodes_help)
    ap.add_argument("--seed-start", type=int, default=EVAL_SEED_START)
    ap.add_argument("--format", choices=("md", "json"), default="md")
    return ap


def seeds_of(args: argparse.Namespace) -> list[int]:
    """The evaluation seeds asked for, after checking that every checkpoint is one."""
    for ck in args.checkpoints:
        if not (ck / "policy.json").is_file():
            raise UserError(f"{ck}: not a checkpoint directory (no policy.json)")
    return list(range(args.seed_start, args.seed_start + args.episodes))


def emit(
    args: argparse.Namespace,
    rows: dict[str, Any],
    seeds: list[int],
    caption: str,
    markdown: Callable[[dict[str, Any]], str],
    **meta: Any,
) -> None:
    """Print `rows` as JSON ({"seeds": [first, last], **meta, "rows": ...}) or as a caption and a table."""
    if args.format == "json":
        print(json.dumps({"seeds": [seeds[0], seeds[-1]], **meta, "rows": rows}, indent=1))
    else:
        print(f"{caption} (seeds {seeds[0]}-{seeds[-1]}):\n")
        print(markdown(rows))
