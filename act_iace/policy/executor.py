"""From predicted chunks to one action a step, as an `Execution` says: the stepping every policy shares.

`ChunkExecutor.next_action(predict)` asks `predict()` for a new chunk (K, D) when the execution queries
the model at this step (every step when ensembling, every `chunk_steps` when chunked) and returns the
action (D,) to execute now: the chunk's entry for this step, or the temporal ensemble of every chunk
that predicted it. Our `Policy` and the adapter that runs LeRobot's ACT in our sim
(`experiments/race_lerobot.py`) both step through it, so a race between them compares the networks,
not two copies of the stepping.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from act_iace.policy.execution import Execution
from act_iace.policy.temporal_ensemble import TemporalEnsembler


class ChunkExecutor:
    def __init__(self, execution: Execution, chunk_size: int, action_dim: int) -> None:
        self.execution = execution
        # refused here, not capped: a chunk_steps longer than the model's chunk is one line at load
        self.steps_per_query = execution.steps_per_query(chunk_size)
        self.ensembler = TemporalEnsembler(chunk_size, action_dim, execution.k)
        self.step = 0
        self.chunk: torch.Tensor | None = None

    def reset(self) -> None:
        """Forget the episode: call at every episode start."""
        self.ensembler.reset()
        self.step = 0
        self.chunk = None

    def next_action(self, predict: Callable[[], torch.Tensor]) -> torch.Tensor:
        """The action (D,) for this step; `predict()` -> (K, D) is called only when a query is due."""
        n = self.steps_per_query
        if self.step % n == 0:
            self.chunk = predict()
        if self.execution.mode == "ensemble":
            self.ensembler.add(self.chunk)
            action = self.ensembler.pop()
        else:
            action = self.chunk[self.step % n]
        self.step += 1
        return action
