"""Decode every episode once into one uint8 frame array (in memory, or a memory-mapped .npy file).

After `EpisodeCache.build` an epoch does no HDF5 reads and no JPEG decodes: samples are slices of
``images (F, N_cam, H, W, 3) uint8``, ``qpos (F, D)`` and ``action (F, D)`` float32, where F is the number
of downsampled frames over all episodes and episode ``e`` owns frames ``offsets[e]:offsets[e + 1]``.

DataLoader workers: with the ``fork`` start method (Linux default) the arrays are shared copy-on-write and
never written, so nothing is copied per worker. When the cache is pickled (``spawn``/``forkserver``), a
memory-mapped cache travels as its file name and an in-memory one moves once into torch shared memory.
"""

from __future__ import annotations

import logging
import os
import tempfile
import time
import weakref
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.downsample import downsample_indices
from act_iace.data.episode import EpisodeReader
from act_iace.data.errors import EpisodeFormatError
from aloha_spec import STATE_DIM

log = logging.getLogger(__name__)
DEFAULT_MEMORY_BUDGET = 8 * 1024**3  # bytes of frames kept in RAM before switching to a memmap file


def _unlink_if_owner(path: Path, owner_pid: int, remove_dir: bool) -> None:
    if os.getpid() == owner_pid:
        path.unlink(missing_ok=True)
        if remove_dir:
            path.parent.rmdir()


@dataclass(eq=False)
class EpisodeCache:
    """Downsampled, resized, decoded episodes. Build with `EpisodeCache.build`."""

    paths: list[Path]
    cameras: list[str]
    image_size: tuple[int, int]
    stride: int
    images: np.ndarray  # (F, N_cam, H, W, 3) uint8
    qpos: np.ndarray  # (F, D) float32, observation at each kept frame
    action: np.ndarray  # (F, D) float32, aligned action (downsample rule)
    offsets: np.ndarray  # (E + 1,) int64
    episode_attrs: list[dict[str, Any]] = field(default_factory=list)
    source_size: tuple[int, int] | None = None  # (H, W) every camera of every episode was recorded at
    jpeg_quality: int | None = None  # the files' JPEG quality; None: raw frames
    memmap_path: Path | None = None
    memmap_dir_owned: bool = False  # the memmap's directory is a temporary one made by `build`
    build_seconds: float = 0.0

    @property
    def n_episodes(self) -> int:
        return len(self.paths)

    @property
    def n_frames(self) -> int:
        return int(self.offsets[-1])

    @property
    def nbytes(self) -> int:
        """Bytes held by the cache arrays (frames dominate; a memmap's bytes live in its file)."""
        return int(self.images.nbytes + self.qpos.nbytes + self.action.nbytes + self.offsets.nbytes)

    def episode_frames(self, episode: int) -> np.ndarray:
        """Global frame indices ``(T_e // stride,)`` of episode ``episode``."""
        return np.arange(self.offsets[episode], self.offsets[episode + 1], dtype=np.int64)

    def qpos_of(self, episodes: Sequence[int]) -> list[np.ndarray]:
        return [self.qpos[self.offsets[e] : self.offsets[e + 1]] for e in episodes]

    def action_of(self, episodes: Sequence[int]) -> list[np.ndarray]:
        return [self.action[self.offsets[e] : self.offsets[e + 1]] for e in episodes]

    @classmethod
    def build(
        cls,
        paths: Sequence[str | Path],
        cameras: Sequence[str],
        image_size: tuple[int, int],
        stride: int = 2,
        state_dim: int | None = STATE_DIM,
        memory_budget_bytes: int = DEFAULT_MEMORY_BUDGET,
        cache_dir: str | Path | None = None,
        workers: int = 2,
    ) -> EpisodeCache:
        """Validate all episodes, then decode + resize (``cv2.INTER_AREA``) the kept frames once.

        Frames go to RAM when they fit in ``memory_budget_bytes``, else to ``<cache_dir>/frames-*.npy``
        (a temporary directory when ``cache_dir`` is None; deleted with the cache). Any bad file raises
        `EpisodeFormatError` before or while decoding; nothing is skipped.
        """
        start = time.perf_counter()
        paths = [Path(p) for p in paths]
        cameras = list(cameras)
        if not paths:
            raise EpisodeFormatError("(no files)", "/", "no episodes to cache")
        if not cameras:
            raise ValueError("cameras: at least one camera is required")
        height, width = (int(image_size[0]), int(image_size[1]))
        qpos, action, attrs, obs_indices = [], [], [], []
        recipe: tuple | None = None  # (source (H, W), JPEG quality): how the frames were made
        for path in paths:  # pass 1: low-dim data and structure of every file, before any big allocation
            with EpisodeReader(path, cameras, state_dim) as ep:
                for cam in cameras:
                    made = (ep.image_shape(cam)[:2], ep.jpeg_quality(cam))
                    if recipe is not None and made != recipe:
                        raise EpisodeFormatError(
                            path, f"/observations/images/{cam}", f"frames are (size, JPEG quality) {made}, "
                            f"earlier ones {recipe}: one policy needs one frame source"
                        )  # fmt: skip
                    recipe = made
                obs_idx, act_idx = downsample_indices(ep.length, stride)
                if obs_idx.size == 0:
                    raise EpisodeFormatError(
                        path, "/observations/qpos", f"{ep.length} steps < stride {stride}"
                    )
                qpos.append(ep.qpos[obs_idx])
                action.append(ep.action[act_idx])
                attrs.append(dict(ep.attrs))
                obs_indices.append(obs_idx)
        offsets = np.concatenate([[0], np.cumsum([len(i) for i in obs_indices])]).astype(np.int64)
        shape = (int(offsets[-1]), len(cameras), height, width, 3)
        images, memmap_path = cls._allocate(shape, memory_budget_bytes, cache_dir)
        memmap_dir_owned = memmap_path is not None and cache_dir is None
        jobs = [(e, c) for e in range(len(paths)) for c in range(len(cameras))]

        def decode(job: tuple[int, int]) -> None:
            e, c = job
            with EpisodeReader(paths[e], [cameras[c]], state_dim) as ep:
                ep.frames(
                    cameras[c], obs_indices[e], (height, width), out=images[offsets[e] : offsets[e + 1], c]
                )

        with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            for _ in pool.map(decode, jobs):  # re-raises the first decoding error
                pass
        if isinstance(images, np.memmap):
            images.flush()
        cache = cls(
            paths=paths,
            cameras=cameras,
            image_size=(height, width),
            stride=stride,
            images=images,
            qpos=np.concatenate(qpos),
            action=np.concatenate(action),
            offsets=offsets,
            episode_attrs=attrs,
            source_size=recipe[0],
            jpeg_quality=recipe[1],
            memmap_path=memmap_path,
            memmap_dir_owned=memmap_dir_owned,
        )
        cache.build_seconds = time.perf_counter() - start
        return cache

    @staticmethod
    def _allocate(
        shape: tuple[int, ...], budget: int, cache_dir: str | Path | None
    ) -> tuple[np.ndarray, Path | None]:
        nbytes = int(np.prod(shape))
        if nbytes <= budget:
            return np.empty(shape, dtype=np.uint8), None
        directory = (
            Path(cache_dir) if cache_dir is not None else Path(tempfile.mkdtemp(prefix="act_iace_cache_"))
        )
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"frames-{os.getpid()}-{time.time_ns()}.npy"
        log.info("frame cache %.1f MB > budget %.1f MB: memory-mapping %s", nbytes / 1e6, budget / 1e6, path)
        images = np.lib.format.open_memmap(path, mode="w+", dtype=np.uint8, shape=shape)
        return images, path

    def __post_init__(self) -> None:
        if self.memmap_path is not None:  # the file lives as long as the cache object of the building process
            weakref.finalize(self, _unlink_if_owner, self.memmap_path, os.getpid(), self.memmap_dir_owned)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        if self.memmap_path is not None:
            state["images"] = None  # reopened from the file
        else:
            import torch  # only when pickled for a spawned worker

            tensor = torch.from_numpy(self.images)
            tensor.share_memory_()  # once; later pickles reuse the shared storage
            self.images = tensor.numpy()
            state["images"] = tensor
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        images = state["images"]
        if images is None:
            images = np.load(state["memmap_path"], mmap_mode="r")
        elif not isinstance(images, np.ndarray):
            images = images.numpy()
        state["images"] = images
        self.__dict__.update(state)
