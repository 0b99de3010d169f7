"""Rebuild the generated blocks of markdown files from the committed results.

    python -m act_iace.analysis.refresh README.md docs/results.md           # rewrite stale blocks
    python -m act_iace.analysis.refresh README.md docs/results.md --check   # exit 1 if one is stale

A generated block is the lines between a begin marker naming the command that prints it and an end
marker:

    <!-- generated: python -m act_iace.analysis.table results/cpu --summary chunk25,ensemble -->

    | model | ... |

    <!-- end generated -->

The command is one of the results tools (`table`, `paper_table`, `paired`, `seed_spread`, `seed_power`,
`costs`, `claims`, `power`, `curves`, `length`, `race`; TOOLS below), run in-process from the current
directory (the repository root), and the block holds exactly what it prints. Prose around a block stays
the author's; the numbers inside it cannot go stale without `--check` saying so (the test suite runs it
on README.md and docs/results.md). A file is rewritten atomically, and only when a block changed.
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import importlib
import io
import re
import shlex
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from act_iace.atomic import atomic_write
from act_iace.user_errors import UserError, run_main

TOOLS = (
    "claims",
    "costs",
    "curves",
    "length",
    "paired",
    "paper_table",
    "power",
    "race",
    "seed_power",
    "seed_spread",
    "table",
)
PREFIX = "act_iace.analysis."
BEGIN = re.compile(r"^<!-- generated: (?P<command>.*?) -->\s*$")
END = "<!-- end generated -->"


@dataclass(frozen=True)
class Block:
    path: Path
    line: int  # 1-based line of the begin marker
    command: str
    start: int  # index of the begin marker in the file's lines
    stop: int  # index of the end marker

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


@dataclass(frozen=True)
class Stale:
    block: Block
    old: list[str]  # the lines the file holds between the markers
    new: list[str]  # what the command prints now

    def diff(self, limit: int = 40) -> list[str]:
        """A unified diff of the block, at most `limit` lines (the rest counted)."""
        lines = list(difflib.unified_diff(self.old, self.new, "committed", "rebuilt", n=0, lineterm=""))
        more = len(lines) - limit
        return lines[:limit] + ([f"... {more} more diff lines"] if more > 0 else [])


def find_blocks(path: Path, lines: Sequence[str]) -> list[Block]:
    """The generated blocks of one file's lines; an unclosed or nested marker is a UserError."""
    blocks: list[Block] = []
    open_at: tuple[int, str] | None = None
    for i, line in enumerate(lines):
        begin = BEGIN.match(line)
        if begin:
            if open_at is not None:
                raise UserError(
                    f"{path}:{i + 1}: a generated block begins inside the one of line {open_at[0] + 1}"
                )
            open_at = (i, begin.group("command").strip())
        elif line.strip() == END:
            if open_at is None:
                raise UserError(f"{path}:{i + 1}: '{END}' without a '<!-- generated: ... -->' above it")
            blocks.append(Block(path, open_at[0] + 1, open_at[1], open_at[0], i))
            open_at = None
    if open_at is not None:
        raise UserError(f"{path}:{open_at[0] + 1}: generated block not closed (no '{END}' below it)")
    return blocks


def tool_argv(block: Block) -> tuple[str, list[str]]:
    """('table', [args...]) from `python -m act_iace.analysis.table args...`."""
    try:
        words = shlex.split(block.command)
    except ValueError as e:
        raise UserError(f"{block.where}: the command of the generated block does not parse: {e}") from None
    if len(words) < 3 or words[:2] != ["python", "-m"] or not words[2].startswith(PREFIX):
        raise UserError(
            f"{block.where}: a generated block's command is `python -m {PREFIX}<tool> ...`, "
            f"got {block.command!r}"
        )
    tool = words[2][len(PREFIX) :]
    if tool not in TOOLS:
        raise UserError(f"{block.where}: {words[2]} is not a results tool (one of: {', '.join(TOOLS)})")
    args = words[3:]
    if any(a == "--out" or a.startswith("--out=") for a in args):
        raise UserError(f"{block.where}: a generated block is what its command prints; drop --out")
    return tool, args


def render(block: Block) -> list[str]:
    """The lines the block's command prints, with one blank line above and below (Markdown needs them
    between an HTML comment and a table)."""
    tool, args = tool_argv(block)
    main = importlib.import_module(PREFIX + tool).main
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            code = main(args)
    except UserError as e:
        raise UserError(f"{block.where}: {block.command}: {e}") from None
    except SystemExit as e:  # argparse: it has printed its usage line on stderr
        raise UserError(
            f"{block.where}: {block.command}: the tool rejected its arguments (exit {e.code})"
        ) from None
    if code:
        raise UserError(f"{block.where}: {block.command}: exited with {code}")
    return ["", *out.getvalue().rstrip("\n").splitlines(), ""]


def refresh_file(path: Path, check: bool = False) -> list[Stale]:
    """Rebuild every generated block of `path`; returns the blocks whose text changed (stale ones). With
    `check`, the file is left as it is."""
    if not path.is_file():
        raise UserError(f"{path}: no such file")
    text = path.read_text()
    lines = text.splitlines()
    stale: list[Stale] = []
    new = list(lines)
    for block in reversed(find_blocks(path, lines)):  # bottom up: indices above stay valid
        body, old = render(block), lines[block.start + 1 : block.stop]
        if old != body:
            stale.append(Stale(block, old, body))
            new[block.start + 1 : block.stop] = body
    stale.reverse()
    if stale and not check:
        out = "\n".join(new) + ("\n" if text.endswith("\n") else "")
        atomic_write(path, lambda tmp: tmp.write_text(out))
    return stale


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.refresh", description=__doc__.splitlines()[0]
    )
    ap.add_argument("files", nargs="+", type=Path, help="markdown files holding generated blocks")
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 when a block is stale")
    args = ap.parse_args(argv)
    stale_any = False
    for path in args.files:
        total = len(find_blocks(path, path.read_text().splitlines())) if path.is_file() else 0
        stale = refresh_file(path, check=args.check)
        stale_any = stale_any or bool(stale)
        for st in stale:
            print(f"{st.block.where}: {'stale' if args.check else 'rebuilt'}: {st.block.command}")
            if args.check:
                print("\n".join(st.diff()))
        if not args.check:
            print(f"{path}: {len(stale)} of {total} generated blocks rebuilt")
    if args.check and stale_any:
        print(f"run `python -m act_iace.analysis.refresh {' '.join(map(str, args.files))}`", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "refresh"))
