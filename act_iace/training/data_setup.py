"""The data layer, configured from a `RunConfig`: datasets, normalisation stats, split, raw frames."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from act_iace.data.cache import DEFAULT_MEMORY_BUDGET
from act_iace.data.dataset import ChunkDataset, build_datasets
from act_iace.data.lerobot_format import is_lerobot_root
from act_iace.data.normalize import NormStats
from act_iace.data.observation import ObservationSpec
from act_iace.data.split import Split
from act_iace.training.run_config import RunConfig
from act_iace.user_errors import UserError


@dataclass
class TrainData:
    train: ChunkDataset
    val: ChunkDataset
    norm_stats: NormStats
    split: Split
    frames: np.ndarray  # (F, N_cam, H, W, 3) uint8, indexed by a sample's `frame`
    observation: ObservationSpec  # how these frames were made; saved with the policy
    demo_seeds: list[int] | None  # env seeds of every cached episode (None: some file has no `seed`)

    def skip_images(self) -> None:
        """Samples stop carrying `images` (once a feature cache replaces them): no per-sample frame copy."""
        self.train.with_images = self.val.with_images = False


def require_recorded(dataset_dir: str | Path, task: str) -> None:
    """A missing dataset directory, or one with neither HDF5 episodes nor a LeRobot dataset: say which
    command records it (the data layer explains what is wrong with files that are there)."""
    directory = Path(dataset_dir)
    if directory.is_dir() and (any(directory.glob("*.hdf5")) or is_lerobot_root(directory)):
        return
    state = "no .hdf5 files nor a LeRobot meta/info.json" if directory.is_dir() else "no such directory"
    out = "" if directory == Path("data") / task else f" out_dir={directory}"
    raise UserError(
        f"task.dataset_dir {directory}: {state}; record the demonstrations first: "
        f"python record.py task={task}{out}"
    )


def build_data(cfg: RunConfig, resume_root: Path | None = None) -> TrainData:
    """Episodes of `task.dataset_dir` -> cache -> split (reused from `resume_root/split.json`) -> datasets."""
    task, train = cfg.task, cfg.train
    require_recorded(task.dataset_dir, task.name)
    split = None
    if resume_root is not None and (Path(resume_root) / "split.json").exists():
        split = Split.load(Path(resume_root) / "split.json")
    budget = DEFAULT_MEMORY_BUDGET if train.max_cache_gb is None else int(train.max_cache_gb * 1024**3)
    bundle = build_datasets(
        task.dataset_dir,
        task.cameras,
        tuple(task.image_size),
        cfg.model.chunk_size,
        stride=task.stride,
        val_fraction=train.val_fraction,
        seed=cfg.seed if train.split_seed is None else train.split_seed,
        state_dim=task.state_dim,
        split=split,
        memory_budget_bytes=budget,
    )
    cache = bundle.cache
    observation = ObservationSpec(
        task=task.name,
        cameras=task.cameras,
        image_size=task.image_size,
        stride=task.stride,
        state_dim=task.state_dim,
        source_size=cache.source_size,
        jpeg_quality=cache.jpeg_quality,
    )
    seeds = [a.get("seed") for a in cache.episode_attrs]
    demo_seeds = None if None in seeds else sorted(int(s) for s in seeds)
    return TrainData(bundle.train, bundle.val, bundle.norm_stats, bundle.split, cache.images, observation,
                     demo_seeds)  # fmt: skip
