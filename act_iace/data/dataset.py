"""`ChunkDataset`: every downsampled timestep of every selected episode, with its next K actions.

Sample (see docs/interfaces.md): ``qpos (D,)`` float32, ``images (N_cam, 3, H, W)`` uint8, ``action (K, D)``
float32 (zero past the episode end), ``is_pad (K,)`` bool, ``frame ()`` int64 (global cache index).
With ``with_images=False`` there is no ``images`` key (a feature-cache run looks frames up by ``frame``).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import NamedTuple

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from act_iace.data import lerobot_cache
from act_iace.data.cache import DEFAULT_MEMORY_BUDGET, EpisodeCache
from act_iace.data.episode import list_episodes, no_episodes_error
from act_iace.data.lerobot_format import LeRobotSource, is_lerobot_root
from act_iace.data.normalize import NormStats
from act_iace.data.split import Split
from aloha_spec import STATE_DIM


def hwc_to_chw(frames: np.ndarray) -> np.ndarray:
    """``(N, H, W, 3) -> (N, 3, H, W)`` uint8, a new contiguous array (cv2.split: ~2.5x numpy's transpose)."""
    out = np.empty((frames.shape[0], frames.shape[3], frames.shape[1], frames.shape[2]), dtype=frames.dtype)
    for n, frame in enumerate(frames):
        for c, channel in enumerate(cv2.split(np.ascontiguousarray(frame))):
            out[n, c] = channel
    return out


class ChunkDataset(Dataset):
    """Samples over the frames of ``episodes`` (all when None) of an `EpisodeCache`."""

    def __init__(
        self, cache: EpisodeCache, episodes: Sequence[int] | None, chunk_size: int, with_images: bool = True
    ) -> None:
        if chunk_size < 1:
            raise ValueError(f"chunk_size: must be >= 1, got {chunk_size}")
        self.cache = cache
        self.episodes = list(range(cache.n_episodes)) if episodes is None else [int(e) for e in episodes]
        self.chunk_size = int(chunk_size)
        self.with_images = bool(with_images)
        frames = [cache.episode_frames(e) for e in self.episodes]
        ends = [np.full(len(f), cache.offsets[e + 1], dtype=np.int64) for f, e in zip(frames, self.episodes)]
        self.frames = np.concatenate(frames) if frames else np.zeros(0, dtype=np.int64)
        self.ends = np.concatenate(ends) if ends else np.zeros(0, dtype=np.int64)

    def __len__(self) -> int:
        return int(self.frames.size)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        frame, end = int(self.frames[index]), int(self.ends[index])
        cache, k = self.cache, self.chunk_size
        n = min(k, end - frame)
        action = np.zeros((k, cache.action.shape[1]), dtype=np.float32)
        action[:n] = cache.action[frame : frame + n]
        is_pad = np.arange(k) >= n
        sample = {
            "qpos": torch.from_numpy(cache.qpos[frame].copy()),
            "action": torch.from_numpy(action),
            "is_pad": torch.from_numpy(is_pad),
            "frame": torch.tensor(frame, dtype=torch.int64),
        }
        if self.with_images:  # (N, 3, H, W), a copy: samples never alias the cache
            sample["images"] = torch.from_numpy(hwc_to_chw(cache.images[frame]))
        return sample

    def gather(self, indices: Sequence[int]) -> dict[str, torch.Tensor]:
        """The samples at `indices` as one batch (the values of stacking `self[i]`), in a few array ops.

        ``images`` is ``(B, N, 3, H, W)`` with channels-last strides: a permuted view of one `np.take` of
        the cache's HWC frames (a copy; batches never alias the cache).
        """
        index = np.asarray(indices, dtype=np.int64)
        frames, ends = self.frames[index], self.ends[index]
        cache, k = self.cache, self.chunk_size
        offsets = np.arange(k, dtype=np.int64)
        is_pad = offsets[None] >= (ends - frames)[:, None]  # (B, K)
        action = cache.action[np.where(is_pad, frames[:, None], frames[:, None] + offsets[None])]
        action[is_pad] = 0.0
        batch = {
            "qpos": torch.from_numpy(cache.qpos[frames]),
            "action": torch.from_numpy(action),
            "is_pad": torch.from_numpy(is_pad),
            "frame": torch.from_numpy(frames),
        }
        if self.with_images:
            batch["images"] = torch.from_numpy(np.take(cache.images, frames, axis=0)).permute(0, 1, 4, 2, 3)
        return batch


class DataBundle(NamedTuple):
    train: ChunkDataset
    val: ChunkDataset
    norm_stats: NormStats
    split: Split
    cache: EpisodeCache


def build_datasets(
    data_dir: str | Path,
    cameras: Sequence[str],
    image_size: tuple[int, int],
    chunk_size: int,
    stride: int = 2,
    val_fraction: float = 0.1,
    seed: int = 0,
    *,
    state_dim: int | None = STATE_DIM,
    std_min: float = 1e-2,
    split: Split | None = None,
    max_episodes: int | None = None,
    memory_budget_bytes: int = DEFAULT_MEMORY_BUDGET,
    cache_dir: str | Path | None = None,
    workers: int = 2,
    with_images: bool = True,
) -> DataBundle:
    """Episodes of ``data_dir`` -> cache -> seeded split -> train/val `ChunkDataset` + `NormStats`.

    ``split`` reuses a saved split (resume); it must name the same files. ``max_episodes`` keeps the first
    N episodes (numeric order). Norm stats come from the training episodes only (downsampled steps).
    Save ``bundle.norm_stats`` and ``bundle.split`` with the run (``norm_stats.json``, ``split.json``).
    ``with_images=False``: samples carry no ``images`` (the frames stay in ``bundle.cache.images``).
    """
    # a LeRobot dataset root (meta/info.json; docs/data.md, "LeRobot datasets") or a directory of HDF5 files
    lerobot = LeRobotSource(data_dir) if is_lerobot_root(data_dir) else None
    paths = list_episodes(data_dir) if lerobot is None else lerobot_cache.episode_paths(lerobot)
    if max_episodes is not None:
        paths = paths[: int(max_episodes)]
    if not paths:
        raise no_episodes_error(data_dir)
    names = [p.name for p in paths]
    if split is None:
        split = Split.make(names, val_fraction, seed)
    else:
        split.check_files(names)
    build = EpisodeCache.build if lerobot is None else partial(lerobot_cache.build_lerobot_cache, lerobot)
    cache = build(paths, cameras, image_size, stride, state_dim, memory_budget_bytes, cache_dir, workers)
    stats = NormStats.compute(cache.qpos_of(split.train), cache.action_of(split.train), std_min)
    train = ChunkDataset(cache, split.train, chunk_size, with_images)
    val = ChunkDataset(cache, split.val, chunk_size, with_images)
    return DataBundle(train, val, stats, split, cache)
