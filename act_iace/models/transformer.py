"""DETR-style transformer blocks: positional embeddings are added to queries and keys in every layer.

Post-norm by default (as ACT/DETR), pre-norm as an option. Every decoder layer feeds the next and the
last one feeds the output, so no configured layer is dead weight (unlike ACT, whose 7-layer decoder
returns the first layer's output). Tensors are batch-first: (B, L, E).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from act_iace.models.config import ModelConfig


def _activation(name: str):
    return {"relu": F.relu, "gelu": F.gelu}[name]


def _with_pos(x: torch.Tensor, pos: torch.Tensor | None) -> torch.Tensor:
    return x if pos is None else x + pos


class EncoderLayer(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.hidden_dim
        self.self_attn = nn.MultiheadAttention(d, cfg.nheads, dropout=cfg.dropout, batch_first=True)
        self.linear1 = nn.Linear(d, cfg.dim_feedforward)
        self.linear2 = nn.Linear(cfg.dim_feedforward, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.dropout = nn.Dropout(cfg.dropout)
        self.dropout1 = nn.Dropout(cfg.dropout)
        self.dropout2 = nn.Dropout(cfg.dropout)
        self.act = _activation(cfg.activation)
        self.pre_norm = cfg.pre_norm

    def _ff(self, x: torch.Tensor) -> torch.Tensor:
        return self.linear2(self.dropout(self.act(self.linear1(x))))

    def forward(
        self, src: torch.Tensor, pos: torch.Tensor | None, key_padding_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        if self.pre_norm:
            x = self.norm1(src)
            q = _with_pos(x, pos)
            src = src + self.dropout1(self.self_attn(q, q, x, key_padding_mask=key_padding_mask)[0])
            return src + self.dropout2(self._ff(self.norm2(src)))
        q = _with_pos(src, pos)
        src = self.norm1(src + self.dropout1(self.self_attn(q, q, src, key_padding_mask=key_padding_mask)[0]))
        return self.norm2(src + self.dropout2(self._ff(src)))

    def forward_first(
        self, src: torch.Tensor, pos: torch.Tensor | None, key_padding_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        """`forward(...)[:, :1]` computed for that token alone: (B, L, E) -> (B, 1, E).

        Attention, norms and feed-forward act per query, so only the first query needs them; keys and
        values still cover every token.
        """
        head = slice(0, 1)
        if self.pre_norm:
            x = self.norm1(src)
            k = _with_pos(x, pos)
            out = self.self_attn(k[:, head], k, x, key_padding_mask=key_padding_mask)[0]
            first = src[:, head] + self.dropout1(out)
            return first + self.dropout2(self._ff(self.norm2(first)))
        k = _with_pos(src, pos)
        out = self.self_attn(k[:, head], k, src, key_padding_mask=key_padding_mask)[0]
        first = self.norm1(src[:, head] + self.dropout1(out))
        return self.norm2(first + self.dropout2(self._ff(first)))


class DecoderLayer(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.hidden_dim
        self.self_attn = nn.MultiheadAttention(d, cfg.nheads, dropout=cfg.dropout, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(d, cfg.nheads, dropout=cfg.dropout, batch_first=True)
        self.linear1 = nn.Linear(d, cfg.dim_feedforward)
        self.linear2 = nn.Linear(cfg.dim_feedforward, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.norm3 = nn.LayerNorm(d)
        self.dropout = nn.Dropout(cfg.dropout)
        self.dropout1 = nn.Dropout(cfg.dropout)
        self.dropout2 = nn.Dropout(cfg.dropout)
        self.dropout3 = nn.Dropout(cfg.dropout)
        self.act = _activation(cfg.activation)
        self.pre_norm = cfg.pre_norm

    def forward(
        self, tgt: torch.Tensor, memory: torch.Tensor, pos: torch.Tensor | None, query_pos: torch.Tensor
    ) -> torch.Tensor:
        key = _with_pos(memory, pos)
        if self.pre_norm:
            x = self.norm1(tgt)
            q = x + query_pos
            tgt = tgt + self.dropout1(self.self_attn(q, q, x)[0])
            x = self.norm2(tgt)
            tgt = tgt + self.dropout2(self.cross_attn(x + query_pos, key, memory)[0])
            x = self.norm3(tgt)
            return tgt + self.dropout3(self.linear2(self.dropout(self.act(self.linear1(x)))))
        q = tgt + query_pos
        tgt = self.norm1(tgt + self.dropout1(self.self_attn(q, q, tgt)[0]))
        tgt = self.norm2(tgt + self.dropout2(self.cross_attn(tgt + query_pos, key, memory)[0]))
        ff = self.linear2(self.dropout(self.act(self.linear1(tgt))))
        return self.norm3(tgt + self.dropout3(ff))


class Encoder(nn.Module):
    """Stack of `num_layers` encoder layers (a final LayerNorm in pre-norm mode, as DETR)."""

    def __init__(self, cfg: ModelConfig, num_layers: int) -> None:
        super().__init__()
        self.layers = nn.ModuleList(EncoderLayer(cfg) for _ in range(num_layers))
        self.norm = nn.LayerNorm(cfg.hidden_dim) if cfg.pre_norm and num_layers else nn.Identity()

    def forward(
        self, src: torch.Tensor, pos: torch.Tensor | None, key_padding_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        for layer in self.layers:
            src = layer(src, pos, key_padding_mask)
        return self.norm(src)

    def forward_first(
        self, src: torch.Tensor, pos: torch.Tensor | None, key_padding_mask: torch.Tensor | None = None
    ) -> torch.Tensor:
        """`forward(...)[:, 0]` without computing the other tokens' outputs in the last layer: (B, E)."""
        if not self.layers:
            return self.norm(src[:, 0])
        for layer in self.layers[:-1]:
            src = layer(src, pos, key_padding_mask)
        return self.norm(self.layers[-1].forward_first(src, pos, key_padding_mask)[:, 0])


class Decoder(nn.Module):
    """Learned queries cross-attending to a memory; (B, S, E) memory -> (B, K, E) action tokens.

    `layers` is a ModuleList so callers can hook each layer's output; the output is the last layer's
    (then the final LayerNorm that DETR/ACT apply in both norm modes).
    """

    def __init__(self, cfg: ModelConfig, num_queries: int) -> None:
        super().__init__()
        self.queries = nn.Embedding(num_queries, cfg.hidden_dim)
        self.layers = nn.ModuleList(DecoderLayer(cfg) for _ in range(cfg.dec_layers))
        self.norm = nn.LayerNorm(cfg.hidden_dim)

    def forward(self, memory: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
        query_pos = self.queries.weight.unsqueeze(0).expand(memory.shape[0], -1, -1)
        tgt = torch.zeros_like(query_pos)
        for layer in self.layers:
            tgt = layer(tgt, memory, pos, query_pos)
        return self.norm(tgt)
