"""Token segments: a learned CLS token, learned positions for the non-image tokens, sine positions for
camera tokens, and one learned segment embedding added to the position of every token in the segment.
"""

from __future__ import annotations

import torch
from torch import nn


class Segment(nn.Module):
    """Builds `[CLS, *specials, *camera tokens]` and its positions for one encoder segment.

    `num_specials` counts the non-image tokens after CLS (e.g. z and qpos: 2).
    """

    def __init__(self, hidden_dim: int, num_specials: int, use_cls: bool = True) -> None:
        super().__init__()
        self.use_cls = use_cls
        self.cls = nn.Parameter(torch.zeros(1, 1, hidden_dim)) if use_cls else None
        self.special_pos = nn.Parameter(torch.zeros(1, num_specials + int(use_cls), hidden_dim))
        self.segment = nn.Parameter(torch.zeros(1, 1, hidden_dim))
        for p in (self.cls, self.special_pos, self.segment):
            if p is not None:
                nn.init.normal_(p, std=0.02)

    def forward(
        self, specials: list[torch.Tensor], cam_tokens: torch.Tensor, cam_pos: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """specials: list of (B, E); cam_tokens (B, M, E); cam_pos (1, M, E).

        Returns tokens (B, L, E) and pos (1, L, E), L = CLS + len(specials) + M.
        """
        b = cam_tokens.shape[0]
        head = [t.unsqueeze(1) for t in specials]
        if self.cls is not None:
            head.insert(0, self.cls.expand(b, -1, -1))
        tokens = torch.cat((*head, cam_tokens), dim=1)
        pos = torch.cat((self.special_pos, cam_pos), dim=1) + self.segment
        return tokens, pos
