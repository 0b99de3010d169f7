"""`ChunkModel`: what every zoo member shares (backbone, projection, camera positions, CVAE, latent).

A subclass only arranges tokens into encoder segments and decoders, in `decode(...)`. Inputs are
normalised state/actions and float images in [0, 1]; ImageNet normalisation happens in the backbone.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from act_iace.models.backbone import ResNet18Backbone
from act_iace.models.config import ModelConfig
from act_iace.models.cvae import CVAEEncoder
from act_iace.models.position import sine_2d


@dataclass
class ModelOutput:
    actions: torch.Tensor  # (B, K, D) normalised action chunk
    mu: torch.Tensor | None = None  # (B, latent) when actions were given and use_vae
    logvar: torch.Tensor | None = None


@dataclass
class CameraTokens:
    """Projected feature tokens of every camera: tokens (B, N_cam, h*w, E), pos (1, h*w, E)."""

    tokens: torch.Tensor
    pos: torch.Tensor
    names: list[str]

    def select(self, names: list[str]) -> tuple[torch.Tensor, torch.Tensor]:
        """Tokens (B, len(names)*h*w, E) and pos (1, same, E) of the named cameras, in the given order."""
        b, _, hw, e = self.tokens.shape
        if not names:
            return self.tokens.new_zeros(b, 0, e), self.pos.new_zeros(1, 0, e)
        idx = [self.names.index(n) for n in names]
        return self.tokens[:, idx].reshape(b, len(idx) * hw, e), self.pos.repeat(1, len(idx), 1)


class ChunkModel(nn.Module):
    needs_wrist_cameras: bool = False  # per-arm encoders read each arm's wrist camera
    use_iace: bool = False  # has an Inter-Arm Coordinated Encoder (`self.iace`)

    def __init__(self, cfg: ModelConfig, load_pretrained: bool = True) -> None:
        super().__init__()
        self.cfg = cfg
        self.backbone = ResNet18Backbone(cfg, load_pretrained=load_pretrained)
        self.input_proj = nn.Conv2d(self.backbone.num_channels, cfg.hidden_dim, kernel_size=1)
        self.cvae = CVAEEncoder(cfg) if cfg.use_vae else None
        self.latent_proj = nn.Linear(cfg.latent_dim, cfg.hidden_dim)

    def image_features(self, images: torch.Tensor) -> torch.Tensor:
        """(B, N_cam, 3, H, W) float in [0, 1] -> backbone features (B, N_cam, C, h, w)."""
        b, n = images.shape[:2]
        feats = self.backbone(images.flatten(0, 1))
        return feats.unflatten(0, (b, n))

    def camera_tokens(self, features: torch.Tensor) -> CameraTokens:
        b, n, _, h, w = features.shape
        tokens = self.input_proj(features.flatten(0, 1)).flatten(2).transpose(1, 2)  # (B*N, hw, E)
        pos = sine_2d(h, w, self.cfg.hidden_dim).to(device=tokens.device, dtype=tokens.dtype)
        return CameraTokens(tokens.unflatten(0, (b, n)), pos.unsqueeze(0), list(self.cfg.camera_names))

    def forward(
        self,
        qpos: torch.Tensor,
        images: torch.Tensor | None = None,
        actions: torch.Tensor | None = None,
        is_pad: torch.Tensor | None = None,
        features: torch.Tensor | None = None,
    ) -> ModelOutput:
        """qpos (B, D); images (B, N_cam, 3, H, W) or features (B, N_cam, C, h, w); actions (B, K, D).

        z: sampled from q(z | qpos, actions) in training mode, its mean in eval mode, 0 without actions
        (inference) or with use_vae=False.
        """
        self._check_inputs(qpos, images, actions, features)
        if features is None:
            features = self.image_features(images)
        mu = logvar = None
        z = qpos.new_zeros(qpos.shape[0], self.cfg.latent_dim)
        if self.cvae is not None and actions is not None:
            mu, logvar = self.cvae(qpos, actions, is_pad)
            z = mu + (0.5 * logvar).exp() * torch.randn_like(mu) if self.training else mu
        out = self.decode(qpos, self.camera_tokens(features), self.latent_proj(z))
        return ModelOutput(out, mu, logvar)

    def decode(self, qpos: torch.Tensor, cams: CameraTokens, z_token: torch.Tensor) -> torch.Tensor:
        """qpos (B, D), camera tokens, latent token (B, E) -> normalised action chunk (B, K, D)."""
        raise NotImplementedError

    def _check_inputs(
        self,
        qpos: torch.Tensor,
        images: torch.Tensor | None,
        actions: torch.Tensor | None,
        features: torch.Tensor | None,
    ) -> None:
        cfg = self.cfg
        if (images is None) == (features is None):
            raise ValueError(f"{cfg.name}.forward: pass exactly one of images= or features=")
        if qpos.ndim != 2 or qpos.shape[1] != cfg.state_dim:
            raise ValueError(
                f"{cfg.name}.forward: qpos must be (B, {cfg.state_dim}), got {tuple(qpos.shape)}"
            )
        vis = images if images is not None else features
        name = "images" if images is not None else "features"
        if vis.ndim != 5 or vis.shape[:2] != (qpos.shape[0], len(cfg.camera_names)):
            raise ValueError(
                f"{cfg.name}.forward: {name} must be (B={qpos.shape[0]}, N_cam={len(cfg.camera_names)}, "
                f"C, H, W), got {tuple(vis.shape)}"
            )
        if actions is not None and tuple(actions.shape) != (qpos.shape[0], cfg.chunk_size, cfg.state_dim):
            raise ValueError(
                f"{cfg.name}.forward: actions must be (B, {cfg.chunk_size}, {cfg.state_dim}), "
                f"got {tuple(actions.shape)}"
            )
