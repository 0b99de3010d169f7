"""`act`: ACT (Zhao et al. 2023). One encoder over `[z, qpos, all camera tokens]`, one decoder, D-dim chunk.

As in ACT there is no CLS token and no segment structure; z and qpos get learned positions and camera
tokens the 2-D sine positions of their own feature map.
"""

from __future__ import annotations

import torch
from torch import nn

from act_iace.models.base import CameraTokens, ChunkModel
from act_iace.models.config import ModelConfig
from act_iace.models.segments import Segment
from act_iace.models.transformer import Decoder, Encoder


class ACT(ChunkModel):
    def __init__(self, cfg: ModelConfig, load_pretrained: bool = True) -> None:
        super().__init__(cfg, load_pretrained)
        self.qpos_proj = nn.Linear(cfg.state_dim, cfg.hidden_dim)
        self.segment = Segment(cfg.hidden_dim, num_specials=2, use_cls=False)
        self.encoder = Encoder(cfg, cfg.enc_layers)
        self.decoders = nn.ModuleList([Decoder(cfg, cfg.chunk_size)])
        self.heads = nn.ModuleList([nn.Linear(cfg.hidden_dim, cfg.state_dim)])

    def decode(self, qpos: torch.Tensor, cams: CameraTokens, z_token: torch.Tensor) -> torch.Tensor:
        cam_tokens, cam_pos = cams.select(cams.names)
        src, pos = self.segment([z_token, self.qpos_proj(qpos)], cam_tokens, cam_pos)
        memory = self.encoder(src, pos)
        return self.heads[0](self.decoders[0](memory, pos))
