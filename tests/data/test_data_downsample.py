"""The 50 -> 25 Hz alignment rule on hand-written indices."""

from __future__ import annotations

import numpy as np
import pytest

from act_iace.data.downsample import downsample, downsample_indices


@pytest.mark.parametrize(
    "length, stride, obs, act",
    [
        (8, 2, [0, 2, 4, 6], [1, 3, 5, 7]),
        (7, 2, [0, 2, 4], [1, 3, 5]),  # trailing partial window (step 6) dropped
        (10, 3, [0, 3, 6], [2, 5, 8]),
        (4, 1, [0, 1, 2, 3], [0, 1, 2, 3]),  # stride 1: identity, action[t] with observation t
        (1, 2, [], []),
    ],
)
def test_indices(length, stride, obs, act):
    obs_idx, act_idx = downsample_indices(length, stride)
    assert obs_idx.tolist() == obs and act_idx.tolist() == act
    assert obs_idx.dtype == np.int64


def test_arrays_follow_rule():
    qpos = np.arange(9 * 2, dtype=np.float32).reshape(9, 2)  # row t = [2t, 2t + 1]
    action = 100 + np.arange(9 * 2, dtype=np.float32).reshape(9, 2)
    q, a = downsample(qpos, action)
    assert q.shape == (4, 2) and a.shape == (4, 2)
    np.testing.assert_array_equal(q[:, 0], [0, 4, 8, 12])  # observations t = 0, 2, 4, 6
    np.testing.assert_array_equal(a[:, 0], [102, 106, 110, 114])  # actions t = 1, 3, 5, 7


def test_default_stride_is_two():
    assert downsample_indices(6)[0].tolist() == [0, 2, 4]


def test_bad_arguments():
    with pytest.raises(ValueError, match="stride: must be >= 1"):
        downsample_indices(10, 0)
    with pytest.raises(ValueError, match="action: length 4 does not match qpos length 5"):
        downsample(np.zeros((5, 2)), np.zeros((4, 2)))
