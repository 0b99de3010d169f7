"""Normalisation statistics for state and actions: mean and (floored) std over the training episodes.

Applying them is the policy's job (`act_iace.policy.Policy.normalize_*`, on tensors); this module only
computes, saves and loads them.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from act_iace.atomic import atomic_write_text


@dataclass(frozen=True)
class NormStats:
    """Per-dimension ``(D,)`` float32 mean/std of qpos and action. ``std >= std_min`` everywhere."""

    qpos_mean: np.ndarray
    qpos_std: np.ndarray
    action_mean: np.ndarray
    action_std: np.ndarray
    std_min: float = 1e-2
    count: int = 0  # samples the statistics were computed from

    def __post_init__(self) -> None:  # accept lists, float64 or tensors; store float32 (D,) arrays
        names = ("qpos_mean", "qpos_std", "action_mean", "action_std")
        for name in names:
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float32).reshape(-1))
        shapes = {name: getattr(self, name).shape for name in names}
        if len(set(shapes.values())) != 1:
            raise ValueError(f"norm stats: inconsistent shapes {shapes}")

    @classmethod
    def compute(
        cls, qpos: Sequence[np.ndarray], action: Sequence[np.ndarray], std_min: float = 1e-2
    ) -> NormStats:
        """From per-episode ``(T_e, D)`` arrays (training episodes only), pooled over all their steps."""
        if not qpos or not action:
            raise ValueError("NormStats.compute: no episodes given")
        if std_min <= 0:
            raise ValueError(f"std_min: must be > 0, got {std_min}")
        q = np.concatenate([np.asarray(a, dtype=np.float64) for a in qpos])
        a = np.concatenate([np.asarray(x, dtype=np.float64) for x in action])
        return cls(
            qpos_mean=q.mean(0).astype(np.float32),
            qpos_std=np.maximum(q.std(0), std_min).astype(np.float32),
            action_mean=a.mean(0).astype(np.float32),
            action_std=np.maximum(a.std(0), std_min).astype(np.float32),
            std_min=float(std_min),
            count=int(q.shape[0]),
        )

    def to_dict(self) -> dict:
        return {
            "qpos_mean": self.qpos_mean.tolist(),
            "qpos_std": self.qpos_std.tolist(),
            "action_mean": self.action_mean.tolist(),
            "action_std": self.action_std.tolist(),
            "std_min": self.std_min,
            "count": self.count,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def from_dict(cls, d: dict) -> NormStats:
        keys = ("qpos_mean", "qpos_std", "action_mean", "action_std")
        missing = [k for k in keys if k not in d]
        if missing:
            raise ValueError(f"norm stats: missing keys {missing}")
        arrays = {k: np.asarray(d[k], dtype=np.float32) for k in keys}
        return cls(**arrays, std_min=float(d.get("std_min", 1e-2)), count=int(d.get("count", 0)))

    @classmethod
    def from_json(cls, text: str) -> NormStats:
        return cls.from_dict(json.loads(text))

    def save(self, path: str | Path) -> Path:
        """Write readable JSON atomically (``<path>.tmp`` then ``os.replace``)."""
        return atomic_write_text(path, self.to_json() + "\n")

    @classmethod
    def load(cls, path: str | Path) -> NormStats:
        path = Path(path)
        try:
            return cls.from_json(path.read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"{path}: {err}") from None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, NormStats):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]
