"""ResNet18 image backbone with ImageNet normalisation inside.

Normalisation layers (`backbone_norm`): "frozen_bn" (ACT/DETR: batch-norm statistics fixed, the right
choice on ImageNet weights; on a random init it is the identity) or "group_norm" (GroupNorm, 16 channels a
group, the Diffusion Policy choice when a backbone is trained from scratch). `backbone_stages` 3 stops
after layer3: 256 channels at total stride 16, so a 96x128 frame is 6x8 tokens instead of 3x4.

Weights: an explicit `backbone_weights` path, else torchvision's ImageNet file in the local torch hub
cache (`torch.hub.get_dir()/checkpoints/resnet18-f37072fd.pth`). Nothing is ever downloaded: when no
file is found the backbone keeps its random init and a warning says so.
"""

from __future__ import annotations

import contextlib
import os
import warnings
from pathlib import Path

import torch
import torchvision
from torch import nn
from torchvision.ops.misc import FrozenBatchNorm2d

from act_iace.models.config import ModelConfig

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
RESNET18_CHANNELS = {3: 256, 4: 512}  # output channels by the number of residual stages kept


def _is_norm_key(key: str) -> bool:
    """A normalisation-layer entry of a torchvision resnet18 state dict (bn*, downsample.1)."""
    return ".bn" in key or key.startswith("bn") or ".downsample.1." in key


def _group_norm(channels: int) -> nn.GroupNorm:
    return nn.GroupNorm(max(1, channels // 16), channels)


def hub_cache_weights_path() -> Path:
    """Where torchvision would have cached the ImageNet resnet18 weights (no download)."""
    url = torchvision.models.ResNet18_Weights.IMAGENET1K_V1.url
    return Path(torch.hub.get_dir()) / "checkpoints" / os.path.basename(url)


def _read_state_dict(path: Path) -> dict[str, torch.Tensor]:
    if path.suffix == ".safetensors":
        from safetensors.torch import load_file

        return load_file(str(path))
    return torch.load(path, map_location="cpu", weights_only=True)


class ResNet18Backbone(nn.Module):
    """(B, 3, H, W) float in [0, 1] -> (B, C, h, w) features of the last kept stage: layer4 (C 512,
    h = ceil(H/32)) or layer3 (C 256, h = ceil(H/16))."""

    def __init__(self, cfg: ModelConfig, load_pretrained: bool = True) -> None:
        super().__init__()
        norm = FrozenBatchNorm2d if cfg.backbone_norm == "frozen_bn" else _group_norm
        net = torchvision.models.resnet18(weights=None, norm_layer=norm)
        self.num_channels = RESNET18_CHANNELS[cfg.backbone_stages]
        self.pretrained_loaded = False
        if cfg.pretrained_backbone and load_pretrained:
            self.pretrained_loaded = self._load_pretrained(net, cfg.backbone_weights)
        stages = [net.layer1, net.layer2, net.layer3, net.layer4][: cfg.backbone_stages]
        self.body = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool, *stages)
        # Constants, not weights: kept out of the checkpoint so it carries only learned state.
        self.register_buffer("mean", torch.tensor(IMAGENET_MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(IMAGENET_STD).view(1, 3, 1, 1), persistent=False)
        if cfg.freeze_backbone:
            self.body.requires_grad_(False)
        elif cfg.backbone_trainable == "layer2+":  # ACT/DETR's BackboneBase: conv1, bn1, layer1 stay fixed
            self.stem.requires_grad_(False)

    @property
    def stem(self) -> nn.Sequential:
        """conv1, bn1, relu, maxpool, layer1: the part ACT never trains."""
        return self.body[:5]

    def stem_frozen(self) -> bool:
        return not any(p.requires_grad for p in self.stem.parameters())

    @staticmethod
    def _load_pretrained(net: nn.Module, explicit: str | None) -> bool:
        path = Path(explicit) if explicit else hub_cache_weights_path()
        if explicit and not path.is_file():
            raise FileNotFoundError(f"ModelConfig.backbone_weights: no such file {path}")
        if not path.is_file():
            warnings.warn(
                f"resnet18 ImageNet weights not found at {path} (no download is attempted); "
                "the backbone starts from random init. Set pretrained_backbone=false to silence this.",
                stacklevel=3,
            )
            return False
        state = {k: v for k, v in _read_state_dict(path).items() if not k.startswith("fc.")}
        group_norm = isinstance(net.bn1, nn.GroupNorm)
        if group_norm:  # ImageNet batch-norm statistics have no GroupNorm counterpart: the convs only
            state = {k: v for k, v in state.items() if not _is_norm_key(k)}
        missing, unexpected = net.load_state_dict(state, strict=False)
        missing = [k for k in missing if not k.startswith("fc.") and not (group_norm and _is_norm_key(k))]
        if missing or unexpected:
            raise ValueError(
                f"{path}: not a resnet18 state dict (missing {missing[:3]}, unexpected {unexpected[:3]})"
            )
        return True

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        # A frozen stem on inputs that need no gradient: no autograd graph (saved activations) for it.
        skip_grad = torch.is_grad_enabled() and not images.requires_grad and self.stem_frozen()
        with torch.no_grad() if skip_grad else contextlib.nullcontext():
            x = self.stem((images - self.mean) / self.std)
        return self.body[5:](x)
