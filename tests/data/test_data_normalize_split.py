"""Norm stats (floored std, readable JSON) and the seeded split by episode."""

from __future__ import annotations

import json

import numpy as np
import pytest

from act_iace.data.normalize import NormStats
from act_iace.data.split import Split, split_episodes


def test_stats_values_and_floor():
    qpos = [np.array([[0.0, 5.0], [2.0, 5.0]]), np.array([[4.0, 5.0]])]
    action = [np.array([[1.0, 1.0], [3.0, 1.0]]), np.array([[5.0, 1.0]])]
    s = NormStats.compute(qpos, action, std_min=0.05)
    np.testing.assert_allclose(s.qpos_mean, [2.0, 5.0])
    np.testing.assert_allclose(s.qpos_std, [np.std([0, 2, 4]), 0.05], rtol=1e-6)  # constant joint floored
    np.testing.assert_allclose(s.action_mean, [3.0, 1.0])
    assert s.count == 3 and s.qpos_mean.dtype == np.float32


def test_stats_json_roundtrip(tmp_path):
    s = NormStats.compute([np.random.default_rng(0).normal(size=(20, 14))], [np.ones((20, 14))])
    d = json.loads(s.to_json())
    assert len(d["qpos_mean"]) == 14 and d["std_min"] == 0.01
    assert d["action_std"] == [0.01] * 14 or np.allclose(d["action_std"], 0.01)
    path = s.save(tmp_path / "norm_stats.json")
    assert NormStats.load(path) == s
    assert not list(tmp_path.glob("*.tmp"))
    with pytest.raises(ValueError, match="norm stats: missing keys"):
        NormStats.from_json('{"qpos_mean": [0]}')
    with pytest.raises(ValueError, match="norm stats: inconsistent shapes"):
        NormStats([0.0, 0.0], [1.0, 1.0], [0.0], [1.0])
    as_lists = NormStats([0.1] * 14, [1.0] * 14, [0.0] * 14, np.ones(14))  # float64 in, float32 stored
    assert as_lists.qpos_mean.dtype == np.float32 and NormStats.from_json(as_lists.to_json()) == as_lists


def test_split_deterministic_and_disjoint():
    train, val = split_episodes(20, 0.2, seed=3)
    assert (train, val) == split_episodes(20, 0.2, seed=3)
    assert len(val) == 4 and len(train) == 16
    assert sorted(train + val) == list(range(20))
    assert split_episodes(20, 0.2, seed=4) != (train, val)
    assert train == sorted(train)


@pytest.mark.parametrize("n, frac, n_val", [(1, 0.5, 0), (2, 0.1, 1), (5, 0.0, 0), (3, 0.9, 2)])
def test_split_sizes(n, frac, n_val):
    train, val = split_episodes(n, frac, seed=0)
    assert len(val) == n_val and len(train) == n - n_val


def test_split_save_load_check(tmp_path):
    s = Split.make([f"episode_{i}.hdf5" for i in range(6)], 0.34, seed=1)
    path = s.save(tmp_path / "split.json")
    assert Split.load(path) == s
    assert json.loads(path.read_text())["val"] == s.val
    s.check_files([f"episode_{i}.hdf5" for i in range(6)])
    with pytest.raises(ValueError, match="split.json: episode files differ"):
        s.check_files(["episode_0.hdf5"])
    with pytest.raises(ValueError, match="val_fraction: must be in"):
        split_episodes(4, 1.0, 0)
