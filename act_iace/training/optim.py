"""AdamW with a separate backbone learning rate (as ACT), and a step-wise learning-rate schedule.

`OptimConfig` (act_iace/config.py) gives lr / lr_backbone / weight_decay; a training profile may override
each (`train.lr`, ...). Schedules are LambdaLR factors so their state is plain numbers.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from act_iace.config import OptimConfig, TrainConfig

__all__ = ["OptimConfig", "build_optimizer", "build_scheduler", "load_optimizer_state"]


def build_optimizer(module: nn.Module, cfg: OptimConfig) -> torch.optim.AdamW:
    """Two parameter groups: everything under a `backbone` module, and the rest. Frozen params excluded."""
    backbone, rest = [], []
    for name, p in module.named_parameters():
        if not p.requires_grad:
            continue
        (backbone if "backbone" in name.split(".") else rest).append(p)
    groups = [{"params": rest, "lr": cfg.lr}]
    if backbone:
        groups.append({"params": backbone, "lr": cfg.lr_backbone})
    # The fused kernel (CPU and CUDA) does the same update in one pass instead of a dozen small ops per
    # tensor: ~4x faster on CPU here, parameters equal to ~1e-8. It needs each state tensor laid out like
    # its parameter, which `load_optimizer_state` restores after a resume (channels-last conv weights).
    devices = {p.device.type for g in groups for p in g["params"]}
    fused = True if devices <= {"cpu", "cuda"} else None
    return torch.optim.AdamW(groups, lr=cfg.lr, betas=cfg.betas, weight_decay=cfg.weight_decay, fused=fused)


def load_optimizer_state(optimizer: torch.optim.Optimizer, state: dict) -> None:
    """`optimizer.load_state_dict(state)`, then give every per-parameter tensor its parameter's strides.

    Checkpoints store tensors contiguous; a channels-last parameter would otherwise get a contiguous
    `exp_avg`, which a fused kernel walks in the parameter's memory order: silently wrong moments.
    """
    optimizer.load_state_dict(state)
    for param, slots in optimizer.state.items():
        for key, value in slots.items():
            if torch.is_tensor(value) and value.shape == param.shape and value.stride() != param.stride():
                slots[key] = torch.empty_like(param, dtype=value.dtype).copy_(value)


class WarmupCosine:
    """Factor for LambdaLR: linear warmup over `warmup` steps, then cosine to 0 at `total` (or constant)."""

    def __init__(self, kind: str, warmup: int, total: int) -> None:
        self.kind, self.warmup, self.total = kind, warmup, max(total, 1)

    def __call__(self, step: int) -> float:
        if self.warmup and step < self.warmup:
            return (step + 1) / self.warmup
        if self.kind == "constant":
            return 1.0
        progress = min(1.0, (step - self.warmup) / max(1, self.total - self.warmup))
        return 0.5 * (1.0 + math.cos(math.pi * progress))


def build_scheduler(optimizer: torch.optim.Optimizer, train: TrainConfig, total_steps: int):
    factor = WarmupCosine(train.scheduler, train.warmup_steps, total_steps)
    return torch.optim.lr_scheduler.LambdaLR(optimizer, lr_lambda=factor)
