"""CVAE encoder (ACT's "style" encoder): [CLS, qpos, action chunk] -> (mu, logvar) of the latent z.

Used only in training; at inference z = 0 (the prior mean). Padded action steps are masked out of the
attention, so their values cannot reach mu/logvar; trailing steps padded in every sample of the batch are
not computed at all, and the last layer computes only the CLS output (both exact: same function).
"""

from __future__ import annotations

import torch
from torch import nn

from act_iace.models.config import ModelConfig
from act_iace.models.position import sine_1d
from act_iace.models.transformer import Encoder


class CVAEEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.hidden_dim
        self.cls = nn.Parameter(torch.zeros(1, 1, d))
        nn.init.normal_(self.cls, std=0.02)
        self.qpos_proj = nn.Linear(cfg.state_dim, d)
        self.action_proj = nn.Linear(cfg.state_dim, d)
        self.encoder = Encoder(cfg, cfg.enc_layers)
        self.to_latent = nn.Linear(d, 2 * cfg.latent_dim)
        self.register_buffer("pos", sine_1d(cfg.chunk_size + 2, d).unsqueeze(0), persistent=False)
        self.latent_dim = cfg.latent_dim

    def forward(
        self, qpos: torch.Tensor, actions: torch.Tensor, is_pad: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """qpos (B, D), actions (B, K, D), is_pad (B, K) bool or None -> mu, logvar (B, latent)."""
        b = qpos.shape[0]
        if is_pad is not None and is_pad.device.type != "meta":  # (meta: FLOP tables, no data to look at)
            # steps padded in every sample are masked keys in every layer: dropping them changes nothing
            valid_steps = (~is_pad.bool()).any(dim=0).nonzero()
            keep = int(valid_steps[-1]) + 1 if len(valid_steps) else 0
            actions, is_pad = actions[:, :keep], is_pad[:, :keep]
        tokens = torch.cat(
            (self.cls.expand(b, -1, -1), self.qpos_proj(qpos).unsqueeze(1), self.action_proj(actions)), dim=1
        )
        mask = None
        if is_pad is not None:
            mask = torch.cat(
                (torch.zeros(b, 2, dtype=torch.bool, device=is_pad.device), is_pad.bool()), dim=1
            )
        # only the CLS output is used: the last layer computes it alone (same function, fewer FLOPs)
        cls_out = self.encoder.forward_first(tokens, self.pos[:, : tokens.shape[1]], key_padding_mask=mask)
        mu, logvar = self.to_latent(cls_out).chunk(2, dim=-1)
        return mu, logvar
