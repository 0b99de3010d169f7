"""One cell of the ablation grid (model x task x seed): train, then evaluate, skipping what is done.

Each cell has a fixed run directory ``<outputs>/<model>_<task>_s<seed>`` so that a rerun of the grid
finds it without guessing. The steps run the repository's own entry points (``train.py``, ``eval.py``)
as subprocesses, which is why this lives in `experiments/` and not in the library (STYLE rule 12).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from act_iace.evaluation.runs import load_run

ACTIONS = ("skip", "eval", "resume", "train")


@dataclass
class Cell:
    model: str
    task: str
    seed: int
    outputs: Path
    train_overrides: list[str] = field(default_factory=list)  # e.g. ["train=cpu"]
    eval_overrides: list[str] = field(default_factory=list)  # e.g. ["eval=quick"]

    @property
    def run_dir(self) -> Path:
        return self.outputs / f"{self.model}_{self.task}_s{self.seed}"


def plan(cell: Cell) -> str:
    """What the cell still needs: skip (trained and evaluated), eval, resume (a started run), train."""
    if not (cell.run_dir / "run.json").is_file():
        return "train"
    rec = load_run(cell.run_dir)
    if rec.complete:
        return "skip"
    if rec.status == "complete":
        return "eval"
    return "resume"  # running (killed) or failed: continue from checkpoints/last


def commands(cell: Cell, action: str, python: str = sys.executable) -> list[list[str]]:
    """The subprocess command lines for ``action`` (run from the repository root)."""
    if action not in ACTIONS:
        raise ValueError(f"grid: unknown action {action!r}; known: {', '.join(ACTIONS)}")
    run_dir = str(cell.run_dir)
    train = [python, "train.py", f"model={cell.model}", f"task={cell.task}", f"seed={cell.seed}"]
    train += [*cell.train_overrides, f"hydra.run.dir={run_dir}"]
    evaluate = [python, "eval.py", f"run_dir={run_dir}", *cell.eval_overrides]
    return {
        "skip": [],
        "eval": [evaluate],
        "resume": [[*train, f"resume={run_dir}"], evaluate],
        "train": [train, evaluate],
    }[action]


def run_cell(cell: Cell, repo_root: Path, dry_run: bool = False, log=print) -> str:
    """Plan and run one cell; returns the action taken. A failing step raises CalledProcessError."""
    action = plan(cell)
    log(f"grid {cell.model}/{cell.task}/s{cell.seed}: {action} ({cell.run_dir})")
    for cmd in commands(cell, action):
        log("  $ " + " ".join(cmd))
        if not dry_run:
            subprocess.run(cmd, cwd=repo_root, check=True)
    return action


def parse_list(value: str | Sequence[str]) -> list[str]:
    """``"a,b"`` or ``["a", "b"]`` -> ``["a", "b"]``."""
    if isinstance(value, str):
        return [v.strip() for v in value.split(",") if v.strip()]
    return [str(v) for v in value]
