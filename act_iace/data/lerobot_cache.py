"""Decode a LeRobot dataset once into an `EpisodeCache`, exactly as `EpisodeCache.build` does an HDF5 dir.

Rows are downsampled with the one rule of `downsample.py`, at the stride that takes the dataset's fps to
the policy rate (`LeRobotSource.data_stride`). Each video file is decoded once, front to back, on a
thread pool of ``workers`` (one job per camera and file); only the kept frames are converted to RGB and
area-resized into the cache. A frame that is missing from its video, or of another size, is an error.
"""

from __future__ import annotations

import bisect
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from act_iace.data.cache import DEFAULT_MEMORY_BUDGET, EpisodeCache
from act_iace.data.downsample import downsample_indices
from act_iace.data.errors import EpisodeFormatError
from act_iace.data.frames import resize_frame
from act_iace.data.lerobot_format import EpisodeRef, LeRobotSource
from act_iace.data.video_io import iter_frames
from aloha_spec import STATE_DIM


def episode_paths(source: LeRobotSource) -> list[Path]:
    """One name per episode in index order, ``<root>/episode_<index:06d>`` (what a split records)."""
    return [source.root / ep.name for ep in source.episodes]


def _decode_file(
    source: LeRobotSource,
    key: str,
    video: Path,
    slots: list[tuple[float, EpisodeRef, np.ndarray, int]],
    size: tuple[int, int],
    source_size: tuple[int, int],
    out: np.ndarray,
    filled: np.ndarray,
) -> None:
    """Decode ``video`` once; put episode frames at their cache rows. ``slots``: (from_timestamp, episode,
    kept frame indices, first cache row), sorted by from_timestamp."""
    starts = [s[0] for s in slots]
    for t, frame in iter_frames(video, key):
        i = bisect.bisect_right(starts, t + 0.5 / source.fps) - 1
        if i < 0:
            continue
        start, ep, kept, row0 = slots[i]
        j = int(round((t - start) * source.fps))
        if not 0 <= j < ep.length:
            continue
        r = int(np.searchsorted(kept, j))
        if r >= kept.size or kept[r] != j:
            continue  # a frame between two kept ones
        rgb = frame.to_ndarray(format="rgb24")
        if rgb.shape[:2] != source_size:
            raise EpisodeFormatError(
                video,
                key,
                f"episode {ep.index} frame {j} decodes to {rgb.shape[:2]}, info.json says {source_size}",
            )
        out[row0 + r] = resize_frame(rgb, size)
        filled[row0 + r] = True


def build_lerobot_cache(
    source: LeRobotSource,
    paths: Sequence[Path],
    cameras: Sequence[str],
    image_size: tuple[int, int],
    stride: int = 2,
    state_dim: int | None = STATE_DIM,
    memory_budget_bytes: int = DEFAULT_MEMORY_BUDGET,
    cache_dir: str | Path | None = None,
    workers: int = 2,
) -> EpisodeCache:
    """The episodes named by ``paths`` (from `episode_paths`) -> `EpisodeCache`; ``stride`` is the task's
    (control steps per policy step), turned into the dataset's own by `LeRobotSource.data_stride`."""
    start_time = time.perf_counter()
    by_name = {ep.name: ep for ep in source.episodes}
    episodes = [by_name[Path(p).name] for p in paths]
    cameras = list(cameras)
    if not cameras:
        raise ValueError("cameras: at least one camera is required")
    keys = [source.camera_key(c) for c in cameras]
    sizes = {source.frame_size(k) for k in keys}
    if len(sizes) != 1:
        raise EpisodeFormatError(
            source.info_path,
            "features",
            f"cameras {cameras} have different sizes {sorted(sizes)}: one policy needs one frame source",
        )
    source_size = sizes.pop()
    data_stride = source.data_stride(stride)
    lowdim = source.read_lowdim(episodes, state_dim)
    kept, qpos, action = [], [], []
    for ep, rows in zip(episodes, lowdim):
        obs_idx, act_idx = downsample_indices(ep.length, data_stride)
        if obs_idx.size == 0:
            raise EpisodeFormatError(
                ep.data_file, "episode_index", f"episode {ep.index}: {ep.length} rows < stride {data_stride}"
            )
        kept.append(obs_idx)
        qpos.append(rows["qpos"][obs_idx])
        action.append(rows["action"][act_idx])
    offsets = np.concatenate([[0], np.cumsum([k.size for k in kept])]).astype(np.int64)
    height, width = int(image_size[0]), int(image_size[1])
    shape = (int(offsets[-1]), len(cameras), height, width, 3)
    images, memmap_path = EpisodeCache._allocate(shape, memory_budget_bytes, cache_dir)
    filled = np.zeros((shape[0], len(cameras)), dtype=bool)
    jobs = []
    for c, key in enumerate(keys):
        files: dict[Path, list] = {}
        for e, ep in enumerate(episodes):
            video, from_ts = ep.videos[key]
            files.setdefault(video, []).append((from_ts, ep, kept[e], int(offsets[e])))
        jobs += [(c, key, video, sorted(slots, key=lambda s: s[0])) for video, slots in files.items()]

    def decode(job: tuple) -> None:
        c, key, video, slots = job
        _decode_file(source, key, video, slots, (height, width), source_size, images[:, c], filled[:, c])

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        for _ in pool.map(decode, jobs):  # re-raises the first decoding error
            pass
    for c, key in enumerate(keys):
        missing = np.flatnonzero(~filled[:, c])
        if missing.size:
            e = int(np.searchsorted(offsets, missing[0], side="right") - 1)
            ep, j = episodes[e], int(kept[e][missing[0] - offsets[e]])
            video, from_ts = ep.videos[key]
            raise EpisodeFormatError(
                video,
                key,
                f"episode {ep.index}: {missing.size} kept frame(s) not in the "
                f"video, first frame {j} at {from_ts + j / source.fps:.3f} s",
            )
    if isinstance(images, np.memmap):
        images.flush()
    cache = EpisodeCache(
        paths=[Path(p) for p in paths],
        cameras=cameras,
        image_size=(height, width),
        stride=data_stride,
        images=images,
        qpos=np.concatenate(qpos),
        action=np.concatenate(action),
        offsets=offsets,
        episode_attrs=[dict(ep.attrs) for ep in episodes],
        source_size=source_size,
        jpeg_quality=None,
        memmap_path=memmap_path,
        memmap_dir_owned=memmap_path is not None and cache_dir is None,
    )
    cache.build_seconds = time.perf_counter() - start_time
    return cache
