"""50 Hz -> 25 Hz (any stride) downsampling with the action-alignment rule of docs/interfaces.md.

Rule, stride ``s``: keep observations ``t = 0, s, 2s, ...`` and pair the observation at ``t`` with
``action[t + s - 1]``, the last command of the window ``[t, t + s)``, i.e. the target that is reached at
the next kept observation ``t + s``. Only complete windows are kept, so ``T`` steps give ``T // s``
samples (a trailing partial window has no defined action and is dropped).

Example, ``T = 7, s = 2``: observations ``[0, 2, 4]``, actions ``[1, 3, 5]``; step 6 is dropped.
"""

from __future__ import annotations

import numpy as np


def downsample_indices(length: int, stride: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays ``(obs_idx, act_idx)``, each ``(length // stride,)`` int64, into a length-T episode."""
    if stride < 1:
        raise ValueError(f"stride: must be >= 1, got {stride}")
    if length < 0:
        raise ValueError(f"length: must be >= 0, got {length}")
    obs_idx = np.arange(length // stride, dtype=np.int64) * stride
    return obs_idx, obs_idx + (stride - 1)


def downsample(qpos: np.ndarray, action: np.ndarray, stride: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """``qpos (T, D), action (T, D) -> (T // s, D), (T // s, D)`` with the alignment rule above."""
    if qpos.shape[0] != action.shape[0]:
        raise ValueError(f"action: length {action.shape[0]} does not match qpos length {qpos.shape[0]}")
    obs_idx, act_idx = downsample_indices(qpos.shape[0], stride)
    return qpos[obs_idx], action[act_idx]
