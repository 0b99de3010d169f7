"""DETR-style transformer blocks: positional embeddings are added to queries and keys in every layer.

Post-norm by default (as ACT/DETR), pre-norm as an option. Every decoder layer feeds the next and the
last one feeds the output, so no configured layer is dead weight (unlike ACT, whose 7-layer decoder
returns the first layer's output). Tensors are batch-first: (B, L, E). Attention and dropout are
`act_iace.models.attention`'s (torch's function, a cheaper dropout mask on CPUs).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from act_iace.models.attention import Dropout, MultiheadAttention
from act_iace.models.config import ModelConfig


def _activation(name: str):
    return {"relu": F.relu, "gelu": F.gelu}[name]


def _with_pos(x: torch.Tensor, pos: torch.Tensor | None) -> torch.Tensor:
    return x if pos is None else x + pos


class EncoderLayer(nn.Module):
    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        d = cfg.hidden_dim
        self.self_attn = MultiheadAttention(d, cfg.nheads, cfg.dropout, cfg.fast_dropout)
        self.linear1 = nn.Linear(d, cfg.dim_feedforward)
        self.linear2 = nn.Linear(cfg.dim_feedforward, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.dropout = Dropout(cfg.dropout, cfg.fast_dropout)
        self.dropout1 = Dropout(cfg.dropout, cfg.fast_dropout)
        self.dropout2 = Dropout(cfg.dropout, cfg.fast_dropout)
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
        self.self_attn = MultiheadAttention(d, cfg.nheads, cfg.dropout, cfg.fast_dropout)
        self.cross_attn = MultiheadAttention(d, cfg.nheads, cfg.dropout, cfg.fast_dropout)
        self.linear1 = nn.Linear(d, cfg.dim_feedforward)
        self.linear2 = nn.Linear(cfg.dim_feedforward, d)
        self.norm1 = nn.LayerNorm(d)
        self.norm2 = nn.LayerNorm(d)
        self.norm3 = nn.LayerNorm(d)
        self.dropout = Dropout(cfg.dropout, cfg.fast_dropout)
        self.dropout1 = Dropout(cfg.dropout, cfg.fast_dropout)
        self.dropout2 = Dropout(cfg.dropout, cfg.fast_dropout)
        self.dropout3 = Dropout(cfg.dropout, cfg.fast_dropout)
        self.act = _activation(cfg.activation)
        self.pre_norm = cfg.pre_norm

    def forward(
        self,
        tgt: torch.Tensor | None,
        memory: torch.Tensor,
        pos: torch.Tensor | None,
        query_pos: torch.Tensor,
    ) -> torch.Tensor:
        """(B, K, E) target (None: zero, see below), (B, S, E) memory, (1 or B, K, E) query positions.

        A zero target (the first layer: DETR/ACT start from zeros) makes every self-attention value the
        same vector, so that attention is computed in closed form (`forward_constant_value`): the same
        function without the per-sample Q/K/V projections and score products. It needs `query_pos`
        shared by the batch, shape (1, K, E).
        """
        key = _with_pos(memory, pos)
        batch = memory.shape[0]
        if tgt is None and query_pos.shape[0] != 1:
            raise ValueError("DecoderLayer: a zero target needs query_pos of shape (1, K, E)")
        if self.pre_norm:
            if tgt is None:
                zero = query_pos.new_zeros(1, 1, query_pos.shape[-1])
                x = self.norm1(zero)
                attn = self.self_attn.forward_constant_value(x + query_pos, x, batch)
                tgt = zero + self.dropout1(attn.expand(batch, -1, -1))
            else:
                x = self.norm1(tgt)
                q = x + query_pos
                tgt = tgt + self.dropout1(self.self_attn(q, q, x)[0])
            x = self.norm2(tgt)
            tgt = tgt + self.dropout2(self.cross_attn(x + query_pos, key, memory)[0])
            x = self.norm3(tgt)
            return tgt + self.dropout3(self.linear2(self.dropout(self.act(self.linear1(x)))))
        if tgt is None:
            zero = query_pos.new_zeros(1, 1, query_pos.shape[-1])
            attn = self.self_attn.forward_constant_value(query_pos, zero, batch)
            tgt = self.norm1(self.dropout1(attn.expand(batch, -1, -1)))
        else:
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
    (then the final LayerNorm that DETR/ACT apply in both norm modes). The first layer's target is zero
    (as DETR/ACT); `zero_target_shortcut` (default on) lets it skip the work a zero target makes
    redundant (`DecoderLayer.forward`); off, it is handed a zero tensor like the original.
    """

    def __init__(self, cfg: ModelConfig, num_queries: int) -> None:
        super().__init__()
        self.queries = nn.Embedding(num_queries, cfg.hidden_dim)
        self.layers = nn.ModuleList(DecoderLayer(cfg) for _ in range(cfg.dec_layers))
        self.norm = nn.LayerNorm(cfg.hidden_dim)
        self.zero_target_shortcut = True

    def forward(self, memory: torch.Tensor, pos: torch.Tensor) -> torch.Tensor:
        query_pos = self.queries.weight.unsqueeze(0)  # (1, K, E): the same for every sample
        tgt = None
        if not self.zero_target_shortcut:
            tgt = torch.zeros(memory.shape[0], *query_pos.shape[1:], dtype=memory.dtype, device=memory.device)
        for layer in self.layers:
            tgt = layer(tgt, memory, pos, query_pos)
        return self.norm(tgt)
