"""Temporal ensembling of overlapping action chunks (ACT, Zhao et al. 2023, Sec. III-B).

At step t every chunk predicted at s in (t - K, t] has a prediction for t: chunk_s[t - s]. They are
averaged with weights w_i = exp(-k * i), i = 0 for the OLDEST prediction (as ACT's code does), so a
small k > 0 favours older predictions and k = 0 is a plain mean.

`TemporalEnsembler` does this online in O(K * D) per step: a ring buffer of K slots (one per future
step) holds running sums sum_i w_i * a_i and sum_i w_i and the count of predictions so far. A new
chunk adds one prediction to every slot; since predictions reach a slot oldest first, the count is
exactly the rank i that the offline formula uses.
"""

from __future__ import annotations

import math

import numpy as np
import torch


class TemporalEnsembler:
    def __init__(self, chunk_size: int, action_dim: int, k: float = 0.01) -> None:
        if chunk_size < 1 or action_dim < 1:
            raise ValueError(
                f"TemporalEnsembler: chunk_size and action_dim must be >= 1, got {chunk_size}, {action_dim}"
            )
        self.chunk_size, self.action_dim, self.k = chunk_size, action_dim, float(k)
        self._weighted_sum: torch.Tensor | None = None
        self._weight_sum: torch.Tensor | None = None
        self._count: torch.Tensor | None = None
        self._head = 0

    def reset(self) -> None:
        self._weighted_sum = self._weight_sum = self._count = None
        self._head = 0

    def _allocate(self, like: torch.Tensor) -> None:
        kw = {"dtype": torch.float64 if like.dtype == torch.float64 else torch.float32, "device": like.device}
        self._weighted_sum = torch.zeros(self.chunk_size, self.action_dim, **kw)
        self._weight_sum = torch.zeros(self.chunk_size, **kw)
        self._count = torch.zeros(self.chunk_size, **kw)

    def add(self, chunk: torch.Tensor) -> None:
        """Register a chunk (K, D) predicted at the current step: chunk[j] is for step now + j."""
        if tuple(chunk.shape) != (self.chunk_size, self.action_dim):
            raise ValueError(
                f"TemporalEnsembler.add: chunk must be ({self.chunk_size}, {self.action_dim}), "
                f"got {tuple(chunk.shape)}"
            )
        if self._weighted_sum is None:
            self._allocate(chunk)
        slots = (self._head + torch.arange(self.chunk_size, device=chunk.device)) % self.chunk_size
        weights = torch.exp(-self.k * self._count[slots])
        self._weighted_sum[slots] += weights[:, None] * chunk.to(self._weighted_sum.dtype)
        self._weight_sum[slots] += weights
        self._count[slots] += 1

    def pop(self) -> torch.Tensor:
        """The ensembled action (D,) for the current step; then advance one step."""
        if self._count is None or self._count[self._head] == 0:
            raise RuntimeError("TemporalEnsembler.pop: no prediction covers this step; call add() first")
        h = self._head
        action = self._weighted_sum[h] / self._weight_sum[h]
        self._weighted_sum[h] = 0
        self._weight_sum[h] = 0
        self._count[h] = 0
        self._head = (h + 1) % self.chunk_size
        return action


def offline_temporal_ensemble(chunks: np.ndarray, k: float = 0.01) -> np.ndarray:
    """Reference formula. chunks (T, K, D): the chunk predicted at every step -> actions (T, D)."""
    steps, chunk_size, _ = chunks.shape
    out = np.zeros((steps, chunks.shape[2]), dtype=np.float64)
    for t in range(steps):
        preds = [chunks[s, t - s] for s in range(max(0, t - chunk_size + 1), t + 1)]  # oldest first
        weights = np.array([math.exp(-k * i) for i in range(len(preds))])
        out[t] = (weights[:, None] * np.stack(preds)).sum(0) / weights.sum()
    return out
