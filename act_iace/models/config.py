"""`ModelConfig`: every hyper-parameter of the five zoo members, validated once at construction.

These fields minus `state_dim` and `camera_names` (which come from the task config) are the schema of
`conf/model/`; a model YAML holds only what differs. Defaults are ACT's defaults (hidden 512,
feed-forward 3200, 8 heads, 4 encoder layers, chunk 100, KL weight 10).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from aloha_spec import ARM_DIM, CAMERAS, STATE_DIM

BACKBONES = ("resnet18",)
BACKBONE_TRAINABLE = ("layer2+", "all")
BACKBONE_NORMS = ("frozen_bn", "group_norm")
IACE_INPUTS = ("tokens", "cls", "none")
IACE_MEMORIES = ("all", "global")


@dataclass
class ModelConfig:
    """Architecture of one zoo member; `name` is the registry key, YAML file name and run tag."""

    name: str = "act"
    state_dim: int = STATE_DIM
    arm_dim: int = ARM_DIM  # left arm = state[:arm_dim], right arm = state[arm_dim:]
    camera_names: list[str] = field(default_factory=lambda: list(CAMERAS))
    left_wrist_camera: str = "cam_left_wrist"
    right_wrist_camera: str = "cam_right_wrist"
    hidden_dim: int = 512
    dim_feedforward: int = 3200
    nheads: int = 8
    enc_layers: int = 4  # ACT's encoder and the CVAE encoder (as in ACT)
    dec_layers: int = 1  # every layer feeds the output; 1 == the function of ACT's 7-layer stack
    local_enc_layers: int = 4  # per-arm local encoders (iace_* / noiace_*)
    iace_layers: int = 2  # Inter-Arm Coordinated transformer Encoder (iace_* only)
    iace_input: str = "tokens"  # local outputs entering the IACE: "tokens" all, "cls" CLS_L/CLS_R, "none"
    iace_memory: str = "all"  # "all": every IACE output token is decoder memory; "global": not arm copies
    dropout: float = 0.1
    fast_dropout: bool = True  # on CPUs, a 16-bit-lane dropout mask (models/attention.py); False: torch's
    pre_norm: bool = False
    activation: str = "relu"
    chunk_size: int = 100
    latent_dim: int = 32
    use_vae: bool = True
    kl_weight: float = 10.0
    backbone: str = "resnet18"
    pretrained_backbone: bool = True  # ImageNet weights from the local torch hub cache only
    backbone_weights: str | None = None  # explicit path to a resnet18 state dict (.pth or .safetensors)
    freeze_backbone: bool = False
    backbone_trainable: str = "layer2+"  # unless frozen: "layer2+" (ACT/DETR: conv1..layer1 fixed) | "all"
    backbone_norm: str = "frozen_bn"  # "frozen_bn" (ACT) | "group_norm" (for training from scratch)
    backbone_stages: int = 4  # residual stages kept: 4 (stride 32, ACT) | 3 (stride 16, 256 channels)

    def __post_init__(self) -> None:
        self.camera_names = list(self.camera_names)
        positive = ("state_dim", "arm_dim", "hidden_dim", "dim_feedforward", "nheads", "chunk_size")
        positive += ("latent_dim", "dec_layers")
        for key in positive:
            value = getattr(self, key)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"ModelConfig.{key}: must be a positive integer, got {value!r}")
        for key in ("enc_layers", "local_enc_layers", "iace_layers"):
            value = getattr(self, key)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                raise ValueError(f"ModelConfig.{key}: must be a non-negative integer, got {value!r}")
        if self.arm_dim >= self.state_dim:
            raise ValueError(
                f"ModelConfig.arm_dim: must be smaller than state_dim={self.state_dim}, got {self.arm_dim}"
            )
        if self.hidden_dim % self.nheads:
            raise ValueError(
                f"ModelConfig.hidden_dim: {self.hidden_dim} is not divisible by nheads={self.nheads}"
            )
        if self.hidden_dim % 4:
            raise ValueError(
                f"ModelConfig.hidden_dim: must be a multiple of 4 (2-D sine), got {self.hidden_dim}"
            )
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"ModelConfig.dropout: must be in [0, 1), got {self.dropout!r}")
        if self.kl_weight < 0:
            raise ValueError(f"ModelConfig.kl_weight: must be >= 0, got {self.kl_weight!r}")
        if not self.camera_names:
            raise ValueError("ModelConfig.camera_names: must name at least one camera")
        if len(set(self.camera_names)) != len(self.camera_names):
            raise ValueError(f"ModelConfig.camera_names: duplicate names in {self.camera_names}")
        choices = {
            "backbone": BACKBONES,
            "iace_input": IACE_INPUTS,
            "iace_memory": IACE_MEMORIES,
            "activation": ("relu", "gelu"),
            "backbone_trainable": BACKBONE_TRAINABLE,
            "backbone_norm": BACKBONE_NORMS,
            "backbone_stages": (3, 4),
        }
        for key, allowed in choices.items():
            if getattr(self, key) not in allowed:
                raise ValueError(
                    f"ModelConfig.{key}: unknown {getattr(self, key)!r}; known: {', '.join(allowed)}"
                )

    @property
    def right_dim(self) -> int:
        return self.state_dim - self.arm_dim

    def require_wrist_cameras(self) -> None:
        """Raise unless both wrist cameras are configured (models with per-arm encoders need them)."""
        for key in ("left_wrist_camera", "right_wrist_camera"):
            cam = getattr(self, key)
            if cam not in self.camera_names:
                raise ValueError(
                    f"ModelConfig.camera_names: model {self.name!r} needs {key}={cam!r}, "
                    f"but the task only has {self.camera_names}"
                )

    def scene_cameras(self) -> list[str]:
        """Cameras that are neither wrist camera, in config order."""
        wrists = {self.left_wrist_camera, self.right_wrist_camera}
        return [c for c in self.camera_names if c not in wrists]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_sections(cls, model: Mapping[str, Any], task: Mapping[str, Any]) -> ModelConfig:
        """From the composed `model` section (its `optim` block is ignored) and `task` section
        (`state_dim`, `cameras`), both as plain mappings (e.g. `OmegaConf.to_container(cfg.model)`)."""
        for key in ("state_dim", "cameras"):
            if key not in task:
                raise ValueError(f"task config: {key}: missing (needed by the model config)")
        data = {k: v for k, v in model.items() if k != "optim"}
        for key in ("state_dim", "camera_names"):
            if key in data:
                raise ValueError(f"model config: {key}: comes from the task config, not conf/model")
        return cls.from_dict({**data, "state_dim": task["state_dim"], "camera_names": list(task["cameras"])})

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ModelConfig:
        """Build from a plain mapping; unknown keys are an error naming them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"ModelConfig: unknown keys {unknown}; known: {', '.join(sorted(known))}")
        return cls(**data)


def tiny_config(name: str, **overrides: Any) -> ModelConfig:
    """Tiny transformer (hidden 32, 1-2 layers, chunk 6) on a random-init full ResNet18, for fast tests."""
    base: dict[str, Any] = dict(
        name=name, hidden_dim=32, dim_feedforward=64, nheads=2, enc_layers=1, dec_layers=2,
        local_enc_layers=1, iace_layers=1, chunk_size=6, dropout=0.0, pretrained_backbone=False,
    )  # fmt: skip
    base.update(overrides)
    return ModelConfig(**base)
