"""ChunkExecutor: the stepping our Policy and the LeRobot race adapter share."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from act_iace.policy import ChunkExecutor, Execution, offline_temporal_ensemble
from act_iace.user_errors import UserError


def _run(executor: ChunkExecutor, chunks: torch.Tensor) -> tuple[list[int], np.ndarray]:
    """Step len(chunks) times; the steps at which a chunk was asked for, and the actions."""
    queried, actions = [], []
    for t in range(len(chunks)):

        def predict(t: int = t) -> torch.Tensor:
            queried.append(t)
            return chunks[t]

        actions.append(executor.next_action(predict).numpy())
    return queried, np.stack(actions)


def test_chunked_queries_every_chunk_steps_and_plays_the_chunk_open_loop():
    chunks = torch.randn(12, 5, 2, dtype=torch.float64)
    queried, actions = _run(ChunkExecutor(Execution("chunk", chunk_steps=4), 5, 2), chunks)
    assert queried == [0, 4, 8]
    expected = np.stack([chunks[t - t % 4, t % 4].numpy() for t in range(12)])
    np.testing.assert_array_equal(actions, expected)
    whole = ChunkExecutor(Execution("chunk", chunk_steps=None), 5, 2)  # null: the whole chunk
    assert _run(whole, chunks)[0] == [0, 5, 10]


def test_ensembled_queries_every_step_and_equals_the_offline_formula():
    chunks = torch.randn(9, 4, 3, dtype=torch.float64)
    queried, actions = _run(ChunkExecutor(Execution("ensemble", k=0.3), 4, 3), chunks)
    assert queried == list(range(9))
    np.testing.assert_allclose(actions, offline_temporal_ensemble(chunks.numpy(), k=0.3), rtol=1e-12)


def test_reset_starts_a_new_episode_and_a_too_long_chunk_steps_is_refused():
    chunks = torch.randn(3, 4, 1)
    executor = ChunkExecutor(Execution("chunk", chunk_steps=2), 4, 1)
    _run(executor, chunks)
    executor.reset()
    assert _run(executor, chunks)[0] == [0, 2]
    with pytest.raises(UserError, match="chunk_steps: 25 is longer than the model's chunk_size 8"):
        ChunkExecutor(Execution("chunk", chunk_steps=25), 8, 14)
