"""`Policy`: a zoo model plus its normalisation and execution mode; the unit that is saved and loaded.

Raw units in, raw units out: `compute_loss` takes dataset batches, `predict_chunk`/`select_action` take
observations (qpos in joint units, uint8 images). Checkpoints are `policy.safetensors` (weights; or
shards `policy-00001-of-00003.safetensors`, ... listed in `policy.json`, for a repository's file limit) plus
`policy.json` (model config, norm stats, execution config, the observation spec and what the policy was
trained on); loading never unpickles anything. A checkpoint is self-describing: evaluation needs nothing
else (docs/interfaces.md, "Policy checkpoints"). A training run with `train.ema_decay` also writes the
exponential moving average of its weights as a policy checkpoint of its own, `<checkpoint>/ema/`, whose
`policy.json` says so (`"averaging"`).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors.torch import load_file, save_file
from torch import nn

from act_iace import checksum
from act_iace.atomic import atomic_write, atomic_write_text
from act_iace.data.normalize import NormStats
from act_iace.data.observation import ObservationSpec
from act_iace.models import ModelConfig, build_model, gaussian_kl, masked_l1
from act_iace.policy.execution import PAPER_EXECUTION, Execution
from act_iace.policy.executor import ChunkExecutor
from act_iace.user_errors import UserError

WEIGHTS_FILE = "policy.safetensors"
CONFIG_FILE = "policy.json"
FORMAT_VERSION = 1
NORM_FIELDS = ("qpos_mean", "qpos_std", "action_mean", "action_std")
# Weights only training reads: the CVAE encoder q(z | qpos, actions). Inference decodes with z = 0, so an
# inference-only export leaves them out (a third of `act`'s parameters at the cpu profile).
TRAINING_ONLY_PREFIXES = ("cvae.",)
WEIGHT_DTYPES = {"float32": torch.float32, "float16": torch.float16, "bfloat16": torch.bfloat16}
EMA_DIR = "ema"  # <checkpoint>/ema/: the averaged weights (train.ema_decay) beside the raw ones


def shard_names(n: int) -> list[str]:
    """The weight files of a checkpoint saved in `n` shards (1: the single `policy.safetensors`)."""
    return [WEIGHTS_FILE] if n == 1 else [f"policy-{i:05d}-of-{n:05d}.safetensors" for i in range(1, n + 1)]


def split_state(state: dict[str, torch.Tensor], max_bytes: int | None) -> list[dict[str, torch.Tensor]]:
    """`state` cut, in key order, into groups of at most `max_bytes` of tensor data (None: one group). A
    tensor larger than `max_bytes` alone is refused: a shard could not keep to the limit."""
    if max_bytes is None:
        return [state]
    shards: list[dict[str, torch.Tensor]] = [{}]
    used = 0
    for key, tensor in state.items():
        size = tensor.numel() * tensor.element_size()
        if size > max_bytes:
            raise UserError(f"shard size: {max_bytes} bytes is smaller than the tensor {key} ({size} bytes)")
        if used + size > max_bytes and shards[-1]:
            shards.append({})
            used = 0
        shards[-1][key] = tensor
        used += size
    return shards


def _as_tensor(x: Any, device: torch.device) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x) if not isinstance(x, torch.Tensor) else x, device=device)


class Policy(nn.Module):
    def __init__(
        self,
        model_cfg: ModelConfig,
        norm_stats: NormStats,
        execution: Execution | None = None,
        load_pretrained: bool = True,
        observation: ObservationSpec | None = None,
        trained_on: dict[str, Any] | None = None,
    ) -> None:
        super().__init__()
        self.model_cfg = model_cfg
        self.norm_stats = norm_stats
        self.execution = execution or PAPER_EXECUTION
        # refused here, not capped: a chunk_steps longer than the model's chunk is one line at load
        self.executor = ChunkExecutor(self.execution, model_cfg.chunk_size, model_cfg.state_dim)
        # None only for a checkpoint written before specs existed (evaluation then asks for its run)
        self.observation = observation
        self.trained_on = dict(trained_on or {})  # {"seed": training seed, "demo_seeds": [env seeds]}
        self.model = build_model(model_cfg, load_pretrained=load_pretrained)
        for name in NORM_FIELDS:
            value = torch.as_tensor(np.asarray(getattr(norm_stats, name), dtype=np.float32))
            if value.shape != (model_cfg.state_dim,):
                raise ValueError(
                    f"NormStats.{name}: shape {tuple(value.shape)}, expected ({model_cfg.state_dim},)"
                )
            # Non-persistent: policy.json is the single source of the statistics.
            self.register_buffer(name, value, persistent=False)
        self.inference_only = False  # set by `load` of an inference-only export: no CVAE encoder
        self.averaging: dict[str, Any] | None = None  # the weights are an average ({"kind": "ema", ...})

    @property
    def device(self) -> torch.device:
        return self.qpos_mean.device

    # ---- normalisation -------------------------------------------------------------------------
    def normalize_qpos(self, qpos: torch.Tensor) -> torch.Tensor:
        return (qpos - self.qpos_mean) / self.qpos_std

    def normalize_action(self, action: torch.Tensor) -> torch.Tensor:
        return (action - self.action_mean) / self.action_std

    def unnormalize_action(self, action: torch.Tensor) -> torch.Tensor:
        return action * self.action_std + self.action_mean

    @staticmethod
    def _images_to_float(images: torch.Tensor) -> torch.Tensor:
        return images.float() / 255.0 if images.dtype == torch.uint8 else images.float()

    def _model_inputs(self, data: dict[str, Any]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        qpos = self.normalize_qpos(_as_tensor(data["qpos"], self.device).float())
        if data.get("features") is not None:
            return qpos, {"features": _as_tensor(data["features"], self.device).float()}
        return qpos, {"images": self._images_to_float(_as_tensor(data["images"], self.device))}

    # ---- training -------------------------------------------------------------------------------
    def compute_loss(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Batch as ChunkDataset emits it (raw units, uint8 images or cached `features`).

        Returns (loss, parts) with parts {"l1", "kl", "loss"} as detached 0-d tensors.
        """
        if self.inference_only:
            raise UserError(
                "Policy.compute_loss: this policy was loaded from an inference-only export (no CVAE "
                "encoder); train or fine-tune from the full training checkpoint instead"
            )
        qpos, vis = self._model_inputs(batch)
        action = self.normalize_action(_as_tensor(batch["action"], self.device).float())
        is_pad = batch.get("is_pad")
        is_pad = None if is_pad is None else _as_tensor(is_pad, self.device).bool()
        out = self.model(qpos, actions=action, is_pad=is_pad, **vis)
        l1 = masked_l1(out.actions, action, is_pad)
        kl = gaussian_kl(out.mu, out.logvar) if out.mu is not None else l1.new_zeros(())
        loss = l1 + self.model_cfg.kl_weight * kl
        return loss, {"l1": l1.detach(), "kl": kl.detach(), "loss": loss.detach()}

    # ---- inference ------------------------------------------------------------------------------
    @torch.no_grad()
    def predict_chunk(self, obs: dict[str, Any]) -> torch.Tensor:
        """obs {"qpos": (B, D) raw, "images": (B, N, 3, H, W) uint8} (batch dim optional) -> (B, K, D) raw.

        Runs in eval mode (z = 0, no dropout) and restores the previous mode.
        """
        qpos, vis = self._model_inputs(obs)
        if qpos.ndim == 1:
            qpos = qpos.unsqueeze(0)
            vis = {k: v.unsqueeze(0) for k, v in vis.items()}
        was_training = self.training
        self.eval()
        try:
            out = self.model(qpos, **vis)
        finally:
            self.train(was_training)
        return self.unnormalize_action(out.actions)

    def select_action(self, obs: dict[str, Any]) -> np.ndarray:
        """One observation (batch of 1) -> the action (D,) float32 to execute now, in raw units."""

        def predict() -> torch.Tensor:
            chunk = self.predict_chunk(obs)
            if chunk.shape[0] != 1:
                raise ValueError(
                    f"Policy.select_action: obs must hold one observation, got a batch of {chunk.shape[0]}"
                )
            return chunk[0]

        return self.executor.next_action(predict).float().cpu().numpy()

    def reset(self) -> None:
        """Forget the execution state; call at every episode start."""
        self.executor.reset()

    # ---- checkpoints ----------------------------------------------------------------------------
    def save(
        self,
        directory: str | os.PathLike,
        inference_only: bool = False,
        weights_dtype: str = "float32",
        shard_bytes: int | None = None,
        state: dict[str, torch.Tensor] | None = None,
        averaging: dict[str, Any] | None = None,
    ) -> Path:
        """Write policy.safetensors + policy.json. `inference_only` leaves out the training-only weights
        (TRAINING_ONLY_PREFIXES); `weights_dtype` ("float16", "bfloat16") stores floating tensors at that
        precision: both make a small artifact to ship. Loading casts back to the model's float32.
        `shard_bytes` splits the weights into files of at most that much tensor data (`shard_names`; the
        safetensors header adds a few kB), for a repository that keeps no large file. `state` writes these
        weights instead of the model's own (same keys: an average of them), described by `averaging`,
        which policy.json keeps (default: the policy's own `averaging`, None for raw weights)."""
        if weights_dtype not in WEIGHT_DTYPES:
            raise UserError(f"weights_dtype: unknown {weights_dtype!r}; known: {', '.join(WEIGHT_DTYPES)}")
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        dtype = WEIGHT_DTYPES[weights_dtype]
        weights, state = self.model.state_dict() if state is None else state, {}
        for k, v in weights.items():
            if (inference_only or self.inference_only) and k.startswith(TRAINING_ONLY_PREFIXES):
                continue
            v = v.detach().contiguous().cpu()
            state[k] = v.to(dtype) if v.is_floating_point() else v
        shards = split_state(state, shard_bytes)
        names = shard_names(len(shards))
        for stale in (*directory.glob("policy-*-of-*.safetensors"), directory / WEIGHTS_FILE):
            if stale.name not in names:
                stale.unlink(missing_ok=True)  # a re-save with other sharding leaves no orphan
        for name, part in zip(names, shards):
            atomic_write(directory / name, lambda p, t=part: save_file(t, str(p), metadata={"format": "pt"}))
        meta = {
            "format_version": FORMAT_VERSION,
            "model": self.model_cfg.to_dict(),
            "norm_stats": self.norm_stats.to_dict(),
            "execution": self.execution.to_dict(),
            "observation": None if self.observation is None else self.observation.to_dict(),
            "trained_on": self.trained_on,
            "inference_only": bool(inference_only or self.inference_only),
            "weights_dtype": weights_dtype,
            "sha256": checksum.record(directory, *names),
        }
        averaging = self.averaging if averaging is None else averaging
        if averaging is not None:
            meta["averaging"] = averaging
        if len(names) > 1:
            meta["weights_files"] = names
        atomic_write_text(directory / CONFIG_FILE, json.dumps(meta, indent=2) + "\n")
        return directory

    @classmethod
    def load(
        cls,
        directory: str | os.PathLike,
        map_location: str | torch.device = "cpu",
        execution: Execution | None = None,
    ) -> Policy:
        """Rebuild from `save`; `execution` overrides the saved one (its `chunk_steps` must fit the saved
        model's chunk: UserError). `policy.observation` is the saved ObservationSpec (None in a checkpoint
        older than it)."""
        meta_path = Path(directory) / CONFIG_FILE
        meta = _read_meta(directory)
        names = weight_files(meta)
        weights_path = Path(directory) / names[0]
        cfg = ModelConfig.from_dict(meta["model"])
        try:
            stats = NormStats.from_dict(meta["norm_stats"])
        except ValueError as e:
            raise UserError(f"{meta_path}: norm_stats: {e}") from None
        obs = _observation(meta, meta_path)
        try:
            ex = execution or Execution.from_dict(meta["execution"])
            ex.steps_per_query(cfg.chunk_size)
        except UserError as e:
            raise UserError(f"{meta_path}: execution: {e}") from None
        policy = cls(cfg, stats, ex, False, obs, meta.get("trained_on"))
        policy.averaging = meta.get("averaging")
        checksum.verify(directory, meta.get("sha256"), meta_path)
        state = {}  # load_state_dict casts float16/bfloat16 back to float32
        for name in names:
            state.update(load_file(str(Path(directory) / name)))
        if not meta.get("inference_only"):
            policy.model.load_state_dict(state, strict=True)
            return policy.to(map_location)
        missing, unexpected = policy.model.load_state_dict(state, strict=False)
        missing = [k for k in missing if not k.startswith(TRAINING_ONLY_PREFIXES)]
        if missing or unexpected:
            raise UserError(
                f"{weights_path}: inference-only weights do not fit the model in {meta_path.name} "
                f"(missing {missing[:3]}, unexpected {unexpected[:3]})"
            )
        policy.model.cvae = None  # training-only, and its weights were not shipped
        policy.inference_only = True
        return policy.to(map_location)


def weight_files(meta: dict[str, Any]) -> list[str]:
    """The weight files a checkpoint's policy.json names: its shards, or the single policy.safetensors."""
    return list(meta.get("weights_files") or [WEIGHTS_FILE])


def has_weights(directory: str | os.PathLike) -> bool:
    """Whether a checkpoint directory holds policy.json and every weight file it names."""
    directory = Path(directory)
    try:
        meta = json.loads((directory / CONFIG_FILE).read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return all((directory / name).is_file() for name in weight_files(meta))


def _read_meta(directory: str | os.PathLike) -> dict[str, Any]:
    directory = Path(directory)
    meta_path = directory / CONFIG_FILE
    if not meta_path.is_file():
        raise FileNotFoundError(f"{meta_path}: missing (not a policy checkpoint directory)")
    try:
        meta = json.loads(meta_path.read_text())
    except json.JSONDecodeError as e:
        raise UserError(f"{meta_path}: not valid JSON ({e})") from None
    for name in weight_files(meta):
        if not (directory / name).is_file():
            raise FileNotFoundError(f"{directory / name}: missing (not a policy checkpoint directory)")
    for key in ("model", "norm_stats", "execution"):
        if key not in meta:
            raise UserError(f"{meta_path}: {key}: missing")
    return meta


def check_execution(directory: str | os.PathLike, execution: Execution) -> None:
    """Refuse what `Policy.load(directory, execution=execution)` would refuse of `execution` (a
    `chunk_steps` longer than the model's chunk), without building the model: no RNG draw, no weights."""
    meta_path = Path(directory) / CONFIG_FILE
    chunk_size = ModelConfig.from_dict(_read_meta(directory)["model"]).chunk_size
    try:
        execution.steps_per_query(chunk_size)
    except UserError as e:
        raise UserError(f"{meta_path}: execution: {e}") from None


def _observation(meta: dict[str, Any], meta_path: Path) -> ObservationSpec | None:
    try:
        obs = meta.get("observation")
        return None if obs is None else ObservationSpec.from_dict(obs)
    except (TypeError, ValueError) as e:
        raise UserError(f"{meta_path}: observation: {e}") from None


def describe(directory: str | os.PathLike) -> tuple[str, ObservationSpec | None, dict[str, Any]]:
    """(model name, observation spec or None, trained_on) of a checkpoint, without building the model."""
    meta = _read_meta(directory)
    return (
        str(meta["model"].get("name")),
        _observation(meta, Path(directory) / CONFIG_FILE),
        meta.get("trained_on") or {},
    )
