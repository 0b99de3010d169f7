"""The online ring-buffer ensembler equals ACT's offline formula over a whole episode."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from act_iace.policy.temporal_ensemble import TemporalEnsembler, offline_temporal_ensemble


@pytest.mark.parametrize("k", [0.0, 0.01, 0.5])
@pytest.mark.parametrize("chunk_size", [1, 4, 10])
def test_online_equals_offline(k: float, chunk_size: int) -> None:
    rng = np.random.default_rng(0)
    steps, dim = 37, 3
    chunks = rng.normal(size=(steps, chunk_size, dim))
    ens = TemporalEnsembler(chunk_size, dim, k)
    online = []
    for t in range(steps):
        ens.add(torch.from_numpy(chunks[t]))
        online.append(ens.pop().numpy())
    np.testing.assert_allclose(np.stack(online), offline_temporal_ensemble(chunks, k), rtol=1e-12, atol=1e-12)


def test_weights_favour_the_oldest_prediction() -> None:
    """Step 1 sees chunk_0[1] (oldest, weight 1) and chunk_1[0] (weight exp(-k))."""
    k = 0.7
    ens = TemporalEnsembler(3, 1, k)
    ens.add(torch.tensor([[0.0], [10.0], [0.0]], dtype=torch.float64))
    assert ens.pop().item() == 0.0
    ens.add(torch.tensor([[20.0], [0.0], [0.0]], dtype=torch.float64))
    expected = (10.0 + math.exp(-k) * 20.0) / (1 + math.exp(-k))
    assert ens.pop().item() == pytest.approx(expected, rel=1e-12)


def test_pop_without_prediction_and_bad_shapes_fail() -> None:
    ens = TemporalEnsembler(2, 3)
    with pytest.raises(RuntimeError, match="no prediction covers this step"):
        ens.pop()
    with pytest.raises(ValueError, match=r"chunk must be \(2, 3\)"):
        ens.add(torch.zeros(3, 3))
    ens.add(torch.ones(2, 3))
    ens.pop()
    ens.pop()
    with pytest.raises(RuntimeError):
        ens.pop()  # chunk exhausted
