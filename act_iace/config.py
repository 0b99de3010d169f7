"""Typed, validated task, training and optimizer configuration (`task:`, `train:`, `model.optim:` of `conf/`).

Entry points turn the composed Hydra config into these objects once (CONTRIBUTING.md §3); nothing below them
reads Hydra. `from_dict` helpers accept plain dicts (e.g. `OmegaConf.to_container(cfg, resolve=True)`)
and refuse unknown or missing keys with one line naming the section and key. `register_configs` stores
these dataclasses (and `ModelConfig` and `EvalSettings`) in Hydra's ConfigStore as the schemas of the
config groups, so a YAML file holds only what differs from them and `--cfg job` still shows every
resolved key.
"""

from __future__ import annotations

import dataclasses
import os
import typing
from dataclasses import dataclass, fields
from typing import Any, TypeVar

from omegaconf import OmegaConf

from aloha_spec import CAMERAS, STATE_DIM

SCHEDULERS = ("constant", "cosine")
DEVICES = ("auto", "cpu", "cuda")
CACHE_DTYPES = ("float32", "float16", "bfloat16")

T = TypeVar("T")


@dataclass(frozen=True)
class TaskConfig:
    """What a user chooses about one task's data: where its episodes are and what the policy observes.

    The task's facts (kind, stages, episode length) belong to the sim task (`sim_envs.TASKS[name]`)."""

    name: str
    dataset_dir: str
    cameras: tuple[str, ...] = CAMERAS
    image_size: tuple[int, int] = (480, 640)  # (H, W) frames are resized to (ALOHA native)
    state_dim: int = STATE_DIM
    stride: int = 2  # 50 Hz recording -> 25 Hz training (the paper)

    def __post_init__(self) -> None:
        if not self.cameras:
            raise ValueError(f"task.cameras: task {self.name!r} needs at least one camera")
        if len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"task.cameras: duplicate camera names in {list(self.cameras)}")
        if len(self.image_size) != 2 or min(self.image_size) < 1:
            raise ValueError(f"task.image_size: expected [H, W] > 0, got {list(self.image_size)}")
        for key in ("state_dim", "stride"):
            if getattr(self, key) < 1:
                raise ValueError(f"task.{key}: must be >= 1, got {getattr(self, key)}")


@dataclass(frozen=True)
class TrainConfig:
    """A training profile (`conf/train/<name>.yaml`). Steps are optimizer steps; epochs are full passes
    over every (downsampled) timestep of every training episode."""

    profile: str = "custom"
    batch_size: int = 8
    epochs: int | None = 100
    max_steps: int | None = None  # stop after this many steps (whichever of epochs/max_steps comes first)
    val_fraction: float = 0.2  # episodes held out for the validation loss (seeded split by episode)
    split_seed: int | None = None  # seed of that split; None: the run's `seed` (which then moves it too)
    val_every_steps: int = 0  # 0: once per epoch
    val_max_batches: int | None = None  # cap validation cost on big datasets
    ckpt_every_steps: int = 0  # 0: once per epoch; always at the end
    log_every_steps: int = 10
    num_workers: int = 0  # loader threads (act_iace.data.loader.BatchLoader); 0: batches made inline
    lr: float | None = None  # None: model.optim.lr
    lr_backbone: float | None = None  # None: model.optim.lr_backbone
    weight_decay: float | None = None  # None: model.optim.weight_decay
    scheduler: str = "constant"
    warmup_steps: int = 0
    grad_clip: float | None = None
    device: str = "auto"
    amp: bool = True  # bf16 autocast: on CUDA, and on CPUs with bf16 units (training/precision.py)
    compile: bool = False  # torch.compile, CUDA only
    channels_last: bool = True  # NHWC backbone (same function, faster convolutions)
    pin_memory: bool = True  # CUDA only
    feature_cache: bool = False  # needs model.freeze_backbone; see act_iace/training/feature_cache.py
    feature_cache_dtype: str = "float32"
    augment_shift: int = 0  # random shift of every training image by up to this many pixels (0: off)
    keep_every_steps: int = 0  # > 0: also keep checkpoints/step_<N>/ every N steps (learning curves)
    deterministic: bool = True
    flush_denormal: bool = True  # CPU: treat denormal floats as 0 (Adam's tiny moments are 10-100x slower)
    progress: bool = True
    ddp_find_unused_parameters: bool = False
    max_cache_gb: float | None = None  # passed to the data layer (None: its default)
    # rank by success: > 0 rolls every `success_every`-th `checkpoints/last` out in sim for this many
    # episodes (seeds from `success_seed_start`, disjoint from eval's 100000+) and keeps the
    # `success_top_k` best under checkpoints/top/ (`eval.py checkpoint=top`); train.py wires it
    success_episodes: int = 0
    success_every: int = 1
    success_top_k: int = 3
    success_workers: int = 2
    success_seed_start: int = 200000
    # exponential moving average of the weights (docs/training.md, "EMA"), null: off. Kept beside the raw
    # weights, never mixed into their training; every policy checkpoint then also holds <checkpoint>/ema/.
    # The k-th update (k = 0, 1, ...) uses min(ema_decay, 1 - (1 + k)^-ema_power), Diffusion Policy's
    # warmup; ema_power null: ema_decay from the first update
    ema_decay: float | None = None
    ema_power: float | None = 0.75

    def __post_init__(self) -> None:
        if self.batch_size < 1:
            raise ValueError(f"train.batch_size: must be >= 1, got {self.batch_size}")
        if self.epochs is None and self.max_steps is None:
            raise ValueError("train.epochs / train.max_steps: set at least one of them")
        if not 0.0 <= self.val_fraction < 1.0:
            raise ValueError(f"train.val_fraction: must be in [0, 1), got {self.val_fraction}")
        if self.split_seed is not None and self.split_seed < 0:
            raise ValueError(f"train.split_seed: must be >= 0 or null, got {self.split_seed}")
        if self.scheduler not in SCHEDULERS:
            raise ValueError(f"train.scheduler: {self.scheduler!r} is not one of {', '.join(SCHEDULERS)}")
        if self.device not in DEVICES:
            raise ValueError(f"train.device: {self.device!r} is not one of {', '.join(DEVICES)}")
        if self.feature_cache_dtype not in CACHE_DTYPES:
            known = ", ".join(CACHE_DTYPES)
            raise ValueError(f"train.feature_cache_dtype: {self.feature_cache_dtype!r} is not one of {known}")
        for key in ("success_every", "success_top_k", "success_workers"):
            if getattr(self, key) < 1:
                raise ValueError(f"train.{key}: must be >= 1, got {getattr(self, key)}")
        for key in (
            "val_every_steps",
            "ckpt_every_steps",
            "warmup_steps",
            "num_workers",
            "success_episodes",
            "success_seed_start",
            "augment_shift",
            "keep_every_steps",
        ):
            if getattr(self, key) < 0:
                raise ValueError(f"train.{key}: must be >= 0, got {getattr(self, key)}")
        if self.ema_decay is not None and not 0.0 < self.ema_decay < 1.0:
            raise ValueError(f"train.ema_decay: must be in (0, 1) (null: no EMA), got {self.ema_decay}")
        if self.ema_power is not None and not 0.0 < self.ema_power <= 1.0:
            raise ValueError(f"train.ema_power: must be in (0, 1] (null: no warmup), got {self.ema_power}")
        if self.log_every_steps < 1:
            raise ValueError(f"train.log_every_steps: must be >= 1, got {self.log_every_steps}")


@dataclass(frozen=True)
class OptimConfig:
    lr: float = 1e-5
    lr_backbone: float = 1e-5
    weight_decay: float = 1e-4
    betas: tuple[float, float] = (0.9, 0.999)

    @classmethod
    def from_sections(cls, optim: dict[str, Any] | None, train: TrainConfig) -> OptimConfig:
        """Merge the model's `optim:` block with the profile's overrides; unknown keys fail."""
        values = dict(optim or {})
        known = {"lr", "lr_backbone", "weight_decay", "betas"}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"model.optim.{unknown[0]}: unknown key; known keys: {', '.join(sorted(known))}")
        for key in ("lr", "lr_backbone", "weight_decay"):
            override = getattr(train, key)
            if override is not None:
                values[key] = override
        if "betas" in values:
            values["betas"] = tuple(values["betas"])
        cfg = cls(**values)
        if cfg.lr <= 0 or cfg.lr_backbone < 0 or cfg.weight_decay < 0:
            raise ValueError(f"model.optim: lr must be > 0, lr_backbone and weight_decay >= 0, got {cfg}")
        return cfg


def from_dict(cls: type[T], section: str, values: dict[str, Any]) -> T:
    """Build dataclass `cls` from `values`; unknown or missing keys fail naming `section.key`."""
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(f"{section}.{unknown[0]}: unknown key; known keys: {', '.join(sorted(known))}")
    missing = [
        n
        for n, f in known.items()
        if n not in values and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ValueError(f"{section}.{missing[0]}: missing key")
    converted = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
    return cls(**converted)


def task_from_dict(values: dict[str, Any]) -> TaskConfig:
    return from_dict(TaskConfig, "task", values)


def train_from_dict(values: dict[str, Any]) -> TrainConfig:
    return from_dict(TrainConfig, "train", values)


def _first_set(*values: Any) -> Any:
    """`${first_set:a,b}`: the first argument that is not None/empty (used for the Hydra run dir)."""
    return next((v for v in values if v not in (None, "")), None)


def _rank_output_subdir() -> str | None:
    """`${rank_output_subdir:}`: `.hydra` in the first process of a `torchrun` job (or a plain run),
    None (Hydra writes nothing) in the others, whose own run directories then stay empty (train.py)."""
    return ".hydra" if os.environ.get("RANK", "0") == "0" else None


def register_resolvers() -> None:
    """Register the OmegaConf resolvers and the schemas `conf/` uses. Idempotent; call before composing."""
    OmegaConf.register_new_resolver("first_set", _first_set, replace=True)
    OmegaConf.register_new_resolver("rank_output_subdir", _rank_output_subdir, replace=True)
    register_configs()


def _schema(cls: type, drop: tuple[str, ...] = (), extra: tuple = ()) -> type:
    """A plain (writable, unvalidated) copy of dataclass `cls` for Hydra's ConfigStore; validation stays
    in `cls` itself, which the entry point builds from the composed config."""
    hints = typing.get_type_hints(cls)
    specs = [
        (f.name, hints[f.name], dataclasses.field(default=f.default, default_factory=f.default_factory))
        for f in fields(cls)
        if f.name not in drop
    ]
    return dataclasses.make_dataclass(f"{cls.__name__}Schema", [*specs, *extra])


def register_configs() -> None:
    """Store the schemas `conf/` extends (`schema/model`, `schema/task`, `schema/train`, `schema/eval`).
    Idempotent."""
    from hydra.core.config_store import ConfigStore

    from act_iace.evaluation.rollout import EvalSettings  # here: both load torch
    from act_iace.models.config import ModelConfig

    store = ConfigStore.instance()
    optim_schema = _schema(OptimConfig)
    optim = ("optim", optim_schema, dataclasses.field(default_factory=optim_schema))
    # state_dim and camera_names of the model come from the task section
    model = _schema(ModelConfig, drop=("state_dim", "camera_names"), extra=(optim,))
    for name, node in (
        ("model", model),
        ("task", _schema(TaskConfig)),
        ("train", _schema(TrainConfig)),
        ("eval", _schema(EvalSettings)),
    ):
        store.store(group="schema", name=name, node=node, package=name)
