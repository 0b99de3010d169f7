"""Data-loading benchmark: the decoded-once cache vs. an original-ACT-style loader, same files, same process.

``python -m act_iace.bench data [--episodes 4 --length 100 ...]`` writes JPEG-compressed 4-camera 480x640
episodes to a temporary directory, then measures samples/s at batch 8 with 2 workers, frames resized to
240x320, shuffled, at steady state, for
(a) this project's loader, the one the trainer uses: `BatchLoader` (2 worker threads) over `ChunkDataset`
    on the `EpisodeCache` (cache build time reported separately);
(b) a naive dataset that opens the HDF5 file in ``__getitem__`` and reads and decodes one frame per camera
    per sample, as ACT's ``EpisodicDataset`` does, through `torch.utils.data.DataLoader` (2 worker
    processes);
and, to show where the time goes, (c) the same cached `ChunkDataset` through DataLoader's 2 worker
processes (``cached_dataloader_*``) and (d) `BatchLoader` with no worker threads, each batch made inline
(``cached_inline_*``, the `cpu` training profile's setting). The headline ratio is (a) / (b). Prints one
JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import cv2
import h5py
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, RandomSampler

from act_iace.data.cache import EpisodeCache
from act_iace.data.dataset import ChunkDataset
from act_iace.data.downsample import downsample_indices
from act_iace.data.episode import list_episodes, write_episode
from act_iace.data.loader import BatchLoader
from aloha_spec import CAMERAS as ALOHA_CAMERAS

CAMERAS = list(ALOHA_CAMERAS)


def _camera_frames(rng: np.random.Generator, length: int, height: int, width: int) -> np.ndarray:
    """Synthetic video ``(T, H, W, 3) uint8``: a smooth scene drifting sideways, a moving box, noise."""
    coarse = rng.integers(0, 255, (height // 8, width // 8, 3), dtype=np.uint8)
    scene = cv2.resize(coarse, (width + length * 2, height), interpolation=cv2.INTER_CUBIC)
    noise = [rng.integers(-3, 4, (height, width, 3)).astype(np.int16) for _ in range(4)]
    out = np.empty((length, height, width, 3), dtype=np.uint8)
    for t in range(length):
        frame = scene[:, 2 * t : 2 * t + width].astype(np.int16) + noise[t % 4]
        y, x = (height // 3 + t) % (height - 60), (width // 4 + 3 * t) % (width - 80)
        frame[y : y + 60, x : x + 80] = (200, 60, 30)
        out[t] = np.clip(frame, 0, 255).astype(np.uint8)
    return out


def generate(directory: Path, episodes: int, length: int, height: int, width: int, seed: int = 0) -> None:
    """Write ``episodes`` JPEG-compressed episodes with the four ALOHA cameras."""
    rng = np.random.default_rng(seed)
    for i in range(episodes):
        t = np.linspace(0, 1, length, dtype=np.float32)[:, None]
        qpos = np.sin(t * (1 + np.arange(14, dtype=np.float32)) + i).astype(np.float32)
        images = {cam: _camera_frames(rng, length, height, width) for cam in CAMERAS}
        write_episode(
            directory / f"episode_{i}.hdf5",
            qpos=qpos,
            qvel=np.gradient(qpos, axis=0),
            action=np.roll(qpos, -1, 0),
            images=images,
            sim=True,
            compress=True,
            jpeg_quality=50,
            attrs={"fps": 50, "task": "bench", "seed": i},
        )


class NaiveEpisodeDataset(Dataset):
    """ACT-style loading: every sample opens the file, reads one frame per camera, decodes and resizes."""

    def __init__(
        self, paths: list[Path], cameras: list[str], image_size: tuple[int, int], chunk: int, stride: int
    ) -> None:
        self.paths, self.cameras, self.image_size = paths, cameras, image_size
        self.chunk, self.stride = chunk, stride
        self.index = []  # (episode, obs step, episode length): the same sample space as ChunkDataset
        for e, path in enumerate(paths):
            with h5py.File(path, "r") as f:
                length = f["/action"].shape[0]
            self.index += [(e, int(t), length) for t in downsample_indices(length, stride)[0]]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        e, t, length = self.index[i]
        height, width = self.image_size
        with h5py.File(self.paths[e], "r") as root:
            qpos = root["/observations/qpos"][t]
            act_idx = np.arange(t + self.stride - 1, length, self.stride)[: self.chunk]
            actions = root["/action"][t + self.stride - 1 :: self.stride][: self.chunk]
            images = []
            for cam in self.cameras:
                frame = cv2.imdecode(root[f"/observations/images/{cam}"][t], cv2.IMREAD_COLOR)
                images.append(cv2.resize(frame, (width, height), interpolation=cv2.INTER_AREA))
        action = np.zeros((self.chunk, qpos.shape[0]), dtype=np.float32)
        action[: len(act_idx)] = actions
        return {
            "qpos": torch.from_numpy(qpos.astype(np.float32)),
            "images": torch.from_numpy(np.stack(images).transpose(0, 3, 1, 2).copy()),
            "action": torch.from_numpy(action),
            "is_pad": torch.from_numpy(np.arange(self.chunk) >= len(act_idx)),
            "frame": torch.tensor(i, dtype=torch.int64),
        }


def dataloader(dataset: Dataset, batch_size: int, workers: int) -> DataLoader:
    return DataLoader(
        dataset, batch_size=batch_size, shuffle=True, num_workers=workers, persistent_workers=workers > 0
    )


def batch_loader(dataset: ChunkDataset, batch_size: int, workers: int) -> BatchLoader:
    return BatchLoader(dataset, batch_size, RandomSampler(dataset), workers=workers)


def measure(loader: DataLoader | BatchLoader, warmup: int, batches: int) -> float:
    """Samples/s over ``batches`` batches after ``warmup`` batches (workers started, caches warm)."""
    seen, done, start = 0, 0, time.perf_counter()
    while done <= warmup + batches:  # as many epochs as needed (persistent workers: no re-fork)
        for batch in loader:
            if done == warmup:
                start = time.perf_counter()  # clock starts when the last warm-up batch has arrived
            elif done > warmup:
                seen += batch["images"].shape[0]
            done += 1
            if done > warmup + batches:
                break
    return seen / (time.perf_counter() - start)


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench data", description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=4)
    p.add_argument("--length", type=int, default=100, help="50 Hz steps per episode")
    p.add_argument("--height", type=int, default=480)
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--image-size", type=int, nargs=2, default=(240, 320), metavar=("H", "W"))
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--chunk-size", type=int, default=50)
    p.add_argument("--stride", type=int, default=2)
    p.add_argument("--warmup", type=int, default=5, help="batches excluded from timing")
    p.add_argument("--batches", type=int, default=100, help="timed batches, cached loader")
    p.add_argument("--naive-batches", type=int, default=25, help="timed batches, naive loader")
    p.add_argument("--rounds", type=int, default=3, help="interleaved measurement rounds (medians reported)")
    p.add_argument("--dir", type=Path, default=None, help="write episodes here (default: a temporary dir)")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory(prefix="act_iace_bench_") as tmp:
        directory = args.dir or Path(tmp)
        directory.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        generate(directory, args.episodes, args.length, args.height, args.width)
        generate_s = time.perf_counter() - t0
        paths = list_episodes(directory)[: args.episodes]
        with h5py.File(paths[0], "r") as f:
            jpeg_kb = float(np.mean(f["/compress_len"][()])) / 1024
        size = tuple(args.image_size)
        cache = EpisodeCache.build(paths, CAMERAS, size, args.stride, workers=args.workers)
        cached_ds = ChunkDataset(cache, None, args.chunk_size)
        naive_ds = NaiveEpisodeDataset(paths, CAMERAS, size, args.chunk_size, args.stride)
        cached_runs, naive_runs, processes_runs, inline_runs = [], [], [], []
        bs, w = args.batch_size, args.workers
        for _ in range(args.rounds):  # interleaved, so a load change on a shared machine hits all alike
            cached_runs.append(measure(batch_loader(cached_ds, bs, w), args.warmup, args.batches))
            naive_runs.append(measure(dataloader(naive_ds, bs, w), 2, args.naive_batches))
            processes_runs.append(measure(dataloader(cached_ds, bs, w), args.warmup, args.batches))
            inline_runs.append(measure(batch_loader(cached_ds, bs, 0), args.warmup, args.batches))
        cached, naive = float(np.median(cached_runs)), float(np.median(naive_runs))
        processes, inline = float(np.median(processes_runs)), float(np.median(inline_runs))
    print(
        json.dumps(
            {
                "benchmark": "data",
                "setting": {
                    "episodes": args.episodes,
                    "length_50hz": args.length,
                    "cameras": len(CAMERAS),
                    "source_resolution": [args.height, args.width],
                    "image_size": list(size),
                    "jpeg_kb_per_frame": round(jpeg_kb, 1),
                    "batch_size": args.batch_size,
                    "workers": args.workers,
                    "stride": args.stride,
                    "chunk_size": args.chunk_size,
                    "cpu_count": os.cpu_count(),
                },
                "cached_samples_per_s": round(cached, 1),
                "naive_samples_per_s": round(naive, 1),
                "ratio": round(cached / naive, 2),
                "cached_runs": [round(x, 1) for x in cached_runs],
                "naive_runs": [round(x, 1) for x in naive_runs],
                "cached_loader": f"BatchLoader, {w} threads",
                "naive_loader": f"torch DataLoader, {w} worker processes",
                "cached_dataloader_processes_samples_per_s": round(processes, 1),
                "cached_dataloader_processes_ratio": round(processes / naive, 2),
                "cached_dataloader_processes_runs": [round(x, 1) for x in processes_runs],
                "cached_inline_samples_per_s": round(inline, 1),
                "cached_inline_ratio": round(inline / naive, 2),
                "cached_inline_runs": [round(x, 1) for x in inline_runs],
                "cache_build_s": round(cache.build_seconds, 2),
                "cache_frames": cache.n_frames,
                "cache_mb": round(cache.nbytes / 1e6, 1),
                "generate_s": round(generate_s, 2),
            }
        )
    )
