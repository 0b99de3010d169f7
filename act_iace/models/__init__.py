"""The model zoo: ACT and the per-arm IACE family (Motoda et al.), sharing every part they can.

from act_iace.models import MODELS, ModelConfig, build_model
model = build_model(ModelConfig(name="iace_split"))
out = model(qpos, images=images)          # out.actions (B, K, D)
"""

from __future__ import annotations

from torch import nn

from act_iace.models.act import ACT
from act_iace.models.arm_coordinated import IACESingle, IACESplit, NoIACESingle, NoIACESplit
from act_iace.models.base import ChunkModel, ModelOutput
from act_iace.models.config import ModelConfig
from act_iace.models.loss import gaussian_kl, masked_l1

MODELS: dict[str, type[ChunkModel]] = {
    "act": ACT,
    "iace_single": IACESingle,
    "iace_split": IACESplit,
    "noiace_single": NoIACESingle,
    "noiace_split": NoIACESplit,
}


def build_model(cfg: ModelConfig, load_pretrained: bool = True) -> ChunkModel:
    """Instantiate `cfg.name` from the registry. `load_pretrained=False` skips ImageNet weights (used when
    a checkpoint will overwrite them anyway)."""
    if cfg.name not in MODELS:
        raise ValueError(f"ModelConfig.name: unknown model {cfg.name!r}; known: {', '.join(MODELS)}")
    return MODELS[cfg.name](cfg, load_pretrained=load_pretrained)


def count_parameters(model: nn.Module, trainable_only: bool = False) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad or not trainable_only)


__all__ = [
    "MODELS",
    "ChunkModel",
    "ModelConfig",
    "ModelOutput",
    "build_model",
    "count_parameters",
    "gaussian_kl",
    "masked_l1",
]
