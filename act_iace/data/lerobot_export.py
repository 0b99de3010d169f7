"""``export-lerobot``: ALOHA HDF5 episodes -> a LeRobot v3.0 dataset that lerobot's `LeRobotDataset` loads.

Layout written (docs/data.md, "LeRobot datasets"): ``meta/info.json``, ``meta/stats.json``,
``meta/tasks.parquet``, ``meta/episodes/chunk-000/file-000.parquet``, ``data/chunk-000/file-000.parquet``
and one MP4 per camera, ``videos/observation.images.<cam>/chunk-000/file-000.mp4``, all episodes in one
file each, back to back. ``stride`` > 1 downsamples with the one rule of `downsample.py` (fps becomes
fps / stride). The dataset is written into ``.<out>.tmp<pid>`` beside ``out`` and renamed into place at
the end: a failure or a kill never leaves a half-written ``out``.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.downsample import downsample_indices
from act_iace.data.episode import EpisodeReader, list_episodes, no_episodes_error
from act_iace.data.errors import EpisodeFormatError
from act_iace.data.lerobot_export_meta import FeatureStats, write_meta
from act_iace.data.lerobot_format import ACTION, EFFORT, IMAGE_PREFIX, STATE, VELOCITY
from act_iace.data.video_io import VideoWriter, video_info
from act_iace.kill_points import kill_point
from aloha_spec import CONTROL_HZ, STATE_DIM

_BLOCK = 64  # frames read, resized and encoded at a time (bounded memory)
VIDEO_PATH = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale(out: Path) -> None:
    """Temporary directories a killed export of ``out`` left behind (its pid no longer runs)."""
    for tmp in out.parent.glob(f".{out.name}.tmp*"):
        pid = tmp.name[len(f".{out.name}.tmp") :]
        if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)) and tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)


def export_lerobot(
    src: str | Path,
    out: str | Path,
    *,
    cameras: Sequence[str] | None = None,
    image_size: tuple[int, int] | None = None,
    stride: int = 1,
    vcodec: str = "libsvtav1",
    crf: int = 30,
    task: str | None = None,
    state_dim: int | None = STATE_DIM,
    force: bool = False,
) -> dict[str, Any]:
    """Export every ``episode_*.hdf5`` of ``src`` to a LeRobot v3.0 dataset at ``out``; returns its summary.

    ``cameras``: the first episode's when None; ``image_size=(H, W)``: area-resize frames (None: as
    recorded); ``task``: the task string (default: each file's ``task`` attribute, else ``src``'s name).
    An existing ``out`` is refused unless ``force`` (then replaced only once the new one is complete).
    """
    src, out = Path(src), Path(out)
    if stride < 1:
        raise ValueError(f"stride: must be >= 1, got {stride}")
    paths = list_episodes(src)
    if not paths:
        raise no_episodes_error(src)
    if out.exists() and not force:
        raise EpisodeFormatError(out, "/", "exists already; pass --force to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(out)
    tmp = out.parent / f".{out.name}.tmp{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        summary = _write(paths, tmp, cameras, image_size, stride, vcodec, crf, task or None, state_dim, src)
        kill_point("lerobot_export")
        old = out.parent / f".{out.name}.old{os.getpid()}"
        if out.exists():
            os.replace(out, old)
        os.replace(tmp, out)
        shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {**summary, "path": str(out)}


def _write(
    paths: list[Path],
    root: Path,
    cameras: Sequence[str] | None,
    image_size: tuple[int, int] | None,
    stride: int,
    vcodec: str,
    crf: int,
    task: str | None,
    state_dim: int | None,
    src: Path,
) -> dict[str, Any]:
    writers: dict[str, VideoWriter] = {}
    columns: dict[str, list[np.ndarray]] = {}
    stats: dict[str, FeatureStats] = {}
    episodes: list[dict[str, Any]] = []
    tasks: list[str] = []
    fps = frame_size = None
    total = 0
    try:
        for path in paths:
            with EpisodeReader(path, cameras, state_dim) as ep:
                cameras = list(ep.cameras)
                src_fps = ep.attrs.get("fps") or CONTROL_HZ
                if src_fps % stride:
                    raise EpisodeFormatError(
                        path, "attrs/fps", f"{src_fps} Hz is not divisible by stride {stride}"
                    )
                if fps is not None and src_fps // stride != fps:
                    raise EpisodeFormatError(
                        path, "attrs/fps", f"{src_fps} Hz, earlier episodes {fps * stride} Hz"
                    )
                fps = int(src_fps // stride)
                obs_idx, act_idx = downsample_indices(ep.length, stride)
                n = int(obs_idx.size)
                if n == 0:
                    raise EpisodeFormatError(
                        path, "/observations/qpos", f"{ep.length} steps < stride {stride}"
                    )
                size = tuple(image_size) if image_size is not None else ep.image_shape(cameras[0])[:2]
                if frame_size is not None and size != frame_size:
                    raise EpisodeFormatError(
                        path, "/observations/images", f"frames {size}, earlier {frame_size}"
                    )
                frame_size = size
                video_meta: dict[str, Any] = {}
                for cam in cameras:
                    key = IMAGE_PREFIX + cam
                    if key not in writers:
                        writers[key] = VideoWriter(
                            root / VIDEO_PATH.format(video_key=key, chunk_index=0, file_index=0),
                            fps,
                            size[0],
                            size[1],
                            vcodec,
                            crf,
                        )
                    w = writers[key]
                    start = w.frames_written / fps
                    for b in range(0, n, _BLOCK):
                        block = ep.frames(cam, obs_idx[b : b + _BLOCK], size)
                        stats.setdefault(key, FeatureStats()).add_images(block)
                        for frame in block:
                            w.add(frame)
                    video_meta |= {
                        f"videos/{key}/chunk_index": 0,
                        f"videos/{key}/file_index": 0,
                        f"videos/{key}/from_timestamp": start,
                        f"videos/{key}/to_timestamp": w.frames_written / fps,
                    }
                arrays = {STATE: ep.qpos[obs_idx], ACTION: ep.action[act_idx], VELOCITY: ep.qvel[obs_idx]}
                if ep.effort is not None:
                    arrays[EFFORT] = ep.effort[obs_idx]
                elif EFFORT in columns:
                    raise EpisodeFormatError(
                        path, "/observations/effort", "missing; earlier episodes have it"
                    )
                name = task or ep.attrs.get("task") or src.name
                if name not in tasks:
                    tasks.append(name)
                e = len(episodes)
                frame_index = np.arange(n, dtype=np.int64)
                arrays |= {
                    "timestamp": (frame_index / fps).astype(np.float32),
                    "frame_index": frame_index,
                    "episode_index": np.full(n, e, dtype=np.int64),
                    "index": np.arange(total, total + n, dtype=np.int64),
                    "task_index": np.full(n, tasks.index(name), dtype=np.int64),
                }
                for key, value in arrays.items():
                    columns.setdefault(key, []).append(value)
                    stats.setdefault(key, FeatureStats()).add(value)
                episodes.append(
                    {
                        "episode_index": e,
                        "tasks": [name],
                        "length": n,
                        "data/chunk_index": 0,
                        "data/file_index": 0,
                        "dataset_from_index": total,
                        "dataset_to_index": total + n,
                        **video_meta,
                        "meta/episodes/chunk_index": 0,
                        "meta/episodes/file_index": 0,
                        "act_iace/source": path.name,
                        "act_iace/seed": ep.attrs.get("seed"),
                        "act_iace/success": ep.attrs.get("success"),
                        "act_iace/stages": json.dumps(ep.attrs["stages"]) if ep.attrs.get("stages") else None,
                    }
                )
                total += n
    finally:
        for w in writers.values():
            w.close()
    infos = {key: video_info(w.path) for key, w in writers.items()}
    write_meta(root, fps, columns, stats, episodes, tasks, infos, frame_size, DATA_PATH, VIDEO_PATH)
    return {
        "episodes": len(episodes),
        "frames": total,
        "fps": fps,
        "cameras": cameras,
        "tasks": tasks,
        "frame_size": list(frame_size),
        "vcodec": vcodec,
    }
