"""Per-arm models of Motoda et al. Sec. III: local encoders, optional IACE, single or split decoders.

Segments (E = hidden_dim; every segment has its own CLS, learned positions and segment embedding):
  left   [CLS_L, z, qpos_L (arm_dim), cam_left_wrist tokens (+ scene tokens when there is no IACE)]
  right  [CLS_R, z, qpos_R (state_dim - arm_dim), cam_right_wrist tokens (+ scene tokens, no IACE)]
  IACE   [left outputs, right outputs, CLS_G, qpos (state_dim), scene-camera tokens]
Decoder memory:
  single: [left, right, IACE] (no IACE: [left, right])            -> one decoder, state_dim outputs
  split:  left [left, IACE] -> arm_dim; right [right, IACE] -> rest (no IACE: [left] / [right])

The four registry members are the subclasses at the bottom; they differ only in two class flags.
"""

from __future__ import annotations

import torch
from torch import nn

from act_iace.models.base import CameraTokens, ChunkModel
from act_iace.models.config import ModelConfig
from act_iace.models.segments import Segment
from act_iace.models.transformer import Decoder, Encoder


class ArmCoordinatedModel(ChunkModel):
    needs_wrist_cameras = True
    use_iace = True
    split_decoder: bool = True

    def __init__(self, cfg: ModelConfig, load_pretrained: bool = True) -> None:
        cfg.require_wrist_cameras()
        super().__init__(cfg, load_pretrained)
        d = cfg.hidden_dim
        self.arm_dims = (cfg.arm_dim, cfg.right_dim)
        self.qpos_proj = nn.ModuleList(nn.Linear(n, d) for n in self.arm_dims)
        self.local_segments = nn.ModuleList(Segment(d, num_specials=2) for _ in range(2))
        self.local_encoders = nn.ModuleList(Encoder(cfg, cfg.local_enc_layers) for _ in range(2))
        if self.use_iace:
            self.global_qpos_proj = nn.Linear(cfg.state_dim, d)
            self.global_segment = Segment(d, num_specials=1)
            # Arm tokens keep their local positions; this marks which copy they are inside the IACE.
            self.iace_arm_embed = nn.Parameter(torch.zeros(2, 1, d))
            nn.init.normal_(self.iace_arm_embed, std=0.02)
            self.iace = Encoder(cfg, cfg.iace_layers)
        out_dims = self.arm_dims if self.split_decoder else (cfg.state_dim,)
        self.decoders = nn.ModuleList(Decoder(cfg, cfg.chunk_size) for _ in out_dims)
        self.heads = nn.ModuleList(nn.Linear(d, n) for n in out_dims)

    def decode(self, qpos: torch.Tensor, cams: CameraTokens, z_token: torch.Tensor) -> torch.Tensor:
        cfg = self.cfg
        scene = cfg.scene_cameras()
        arm_qpos = (qpos[:, : cfg.arm_dim], qpos[:, cfg.arm_dim :])
        wrists = (cfg.left_wrist_camera, cfg.right_wrist_camera)
        local = []  # per arm: (encoded tokens, positions)
        for arm in range(2):
            own_cams = [wrists[arm]] if self.use_iace else [wrists[arm], *scene]
            cam_tokens, cam_pos = cams.select(own_cams)
            specials = [z_token, self.qpos_proj[arm](arm_qpos[arm])]
            src, pos = self.local_segments[arm](specials, cam_tokens, cam_pos)
            local.append((self.local_encoders[arm](src, pos), pos))
        if not self.use_iace:
            memories = [local] if not self.split_decoder else [[local[0]], [local[1]]]
        else:
            iace_mem = self._iace(qpos, cams, scene, local)
            if self.split_decoder:
                memories = [[local[0], iace_mem], [local[1], iace_mem]]
            else:
                memories = [[local[0], local[1], iace_mem]]
        outs = []
        for decoder, head, parts in zip(self.decoders, self.heads, memories):
            memory = torch.cat([m for m, _ in parts], dim=1)
            pos = torch.cat([p.expand(memory.shape[0], -1, -1) for _, p in parts], dim=1)
            outs.append(head(decoder(memory, pos)))
        return torch.cat(outs, dim=-1)

    def _iace(
        self,
        qpos: torch.Tensor,
        cams: CameraTokens,
        scene: list[str],
        local: list[tuple[torch.Tensor, torch.Tensor]],
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Run the IACE; returns the (tokens, positions) it contributes to decoder memory."""
        arm_tokens, arm_pos = [], []
        # "none": the IACE runs beside the local encoders on [CLS_G, qpos, scene] alone (see architecture.md).
        for arm, (tokens, pos) in enumerate(local if self.cfg.iace_input != "none" else []):
            if self.cfg.iace_input == "cls":
                tokens, pos = tokens[:, :1], pos[:, :1]
            arm_tokens.append(tokens)
            arm_pos.append(pos + self.iace_arm_embed[arm])
        scene_tokens, scene_pos = cams.select(scene)
        g_tokens, g_pos = self.global_segment([self.global_qpos_proj(qpos)], scene_tokens, scene_pos)
        src = torch.cat((*arm_tokens, g_tokens), dim=1)
        pos = torch.cat((*arm_pos, g_pos), dim=1)
        out = self.iace(src, pos)
        if self.cfg.iace_memory == "global":
            n = g_tokens.shape[1]
            return out[:, -n:], g_pos
        return out, pos


class IACESingle(ArmCoordinatedModel):
    use_iace, split_decoder = True, False


class IACESplit(ArmCoordinatedModel):
    use_iace, split_decoder = True, True


class NoIACESingle(ArmCoordinatedModel):
    use_iace, split_decoder = False, False


class NoIACESplit(ArmCoordinatedModel):
    use_iace, split_decoder = False, True
