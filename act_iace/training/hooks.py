"""Optional checkpoint hooks, called by the trainer on rank 0 after each `checkpoints/last` write.

The default is no hook (a no-op). A hook is any callable `hook(step, checkpoint_dir) -> float | None`;
`TopKBySuccess` wraps a scorer (e.g. an evaluation function that loads `Policy.load(checkpoint_dir)`,
rolls it out and returns its success rate) and keeps the k best-scoring policies under
`checkpoints/top/step_<n>/` with their scores in `checkpoints/top.json` (higher is better). Evaluation
can fill this in without training importing evaluation: the entry point passes the hook to `run(...)`
(train.py does, with `act_iace.evaluation.rollout.success_rate`, when `train.success_episodes > 0`).
The RNG streams are restored after scoring, so a run with the hook draws the same batches and dropout
masks as one without it, and a resumed run stays bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

from act_iace.atomic import atomic_write_json
from act_iace.training.state_io import rng_state, set_rng_state


class CheckpointHook(Protocol):
    def __call__(self, step: int, checkpoint_dir: Path) -> float | None: ...


class TopKBySuccess:
    """Keep the `k` checkpoints with the highest `score(checkpoint_dir)` (policy files only)."""

    def __init__(self, score: Callable[[Path], float], k: int = 3, every: int = 1) -> None:
        if k < 1 or every < 1:
            raise ValueError(f"TopKBySuccess: k and every must be >= 1, got k={k}, every={every}")
        self.score, self.k, self.every = score, k, every
        self._calls = 0

    def __call__(self, step: int, checkpoint_dir: Path) -> float | None:
        self._calls += 1
        if (self._calls - 1) % self.every:
            return None
        saved = rng_state()
        try:
            value = float(self.score(checkpoint_dir))
        finally:
            set_rng_state(saved)
        top_root = checkpoint_dir.parent / "top"
        index_path = checkpoint_dir.parent / "top.json"
        ranked = json.loads(index_path.read_text()) if index_path.exists() else []
        ranked = [r for r in ranked if r["step"] != step] + [{"step": step, "score": value}]
        ranked.sort(key=lambda r: (-r["score"], r["step"]))
        keep, drop = ranked[: self.k], ranked[self.k :]
        if any(r["step"] == step for r in keep):
            dest = top_root / f"step_{step}"
            shutil.rmtree(dest, ignore_errors=True)
            dest.mkdir(parents=True)
            for name in ("policy.safetensors", "policy.json"):
                shutil.copy2(checkpoint_dir / name, dest / name)
        for r in drop:
            shutil.rmtree(top_root / f"step_{r['step']}", ignore_errors=True)
        atomic_write_json(index_path, keep)
        return value
