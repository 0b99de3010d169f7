"""Multi-head attention and dropout, written so that dropout costs little on CPUs.

On a CPU, `torch.nn.functional.dropout` draws one 32-bit Mersenne-Twister number per element
(`bernoulli_`): about 4 ns an element, single-threaded, a fifth of a feature-cache training step at the
`bench train` config. `dropout` here draws 64-bit words instead and uses each as four 16-bit lanes, one
per element, kept when the lane is below a threshold: the same Bernoulli mask at a quarter of the draws
(about 3x faster forward + backward). The keep probability is quantised to 1/65536 (0.9 becomes
58982/65536 = 0.899994) and the scale is its exact inverse, so the expectation is unchanged. The draws
come from torch's default generator, so seeding and checkpointed RNG state cover them as before. On
other devices (CUDA's dropout is fused and cheap) it is `F.dropout`.

`ModelConfig.fast_dropout=False` selects torch's dropout everywhere (`bench train`'s original-ACT
baseline uses it). `MultiheadAttention` computes what `torch.nn.MultiheadAttention(batch_first=True)`
computes, with the same parameter names (`in_proj_weight`, `in_proj_bias`, `out_proj`) and
initialisation, but drops the attention weights with `dropout`. It returns the head-averaged attention
weights before dropout, by default only in eval mode (training has no use for them).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

_LANES = 65536  # 16-bit lanes


def keep_mask(like: torch.Tensor, p: float) -> torch.Tensor:
    """A Bernoulli(1 - p) mask shaped like `like`, already scaled by 1 / keep (dtype of `like`)."""
    keep = round((1.0 - p) * _LANES)
    n = like.numel()
    words = torch.empty((n + 3) // 4, dtype=torch.int64, device=like.device)
    words.random_(-(2**63), None)  # the full 64-bit range: all four 16-bit lanes uniform
    lanes = words.view(torch.int16)[:n].view(like.shape)
    return (lanes < keep - _LANES // 2).to(like.dtype).mul_(_LANES / keep)


def dropout(x: torch.Tensor, p: float, training: bool, fast: bool = True) -> torch.Tensor:
    """`F.dropout(x, p, training)` in distribution; `fast` on a CPU: the 16-bit-lane mask above."""
    if not training or p == 0.0:
        return x
    if not fast or x.device.type != "cpu":
        return F.dropout(x, p, True)
    return x * keep_mask(x, p)


class Dropout(nn.Module):
    """`nn.Dropout` with `dropout` above (no parameters, so state dicts are unchanged)."""

    def __init__(self, p: float, fast: bool = True) -> None:
        super().__init__()
        if not 0.0 <= p < 1.0:
            raise ValueError(f"Dropout: p must be in [0, 1), got {p!r}")
        self.p, self.fast = p, fast

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return dropout(x, self.p, self.training, self.fast)

    def extra_repr(self) -> str:
        return f"p={self.p}, fast={self.fast}"


class MultiheadAttention(nn.Module):
    """Batch-first multi-head attention: (B, Lq, E), (B, Lk, E), (B, Lk, E) -> (B, Lq, E), (B, Lq, Lk)."""

    def __init__(
        self, embed_dim: int, num_heads: int, dropout: float = 0.0, fast_dropout: bool = True
    ) -> None:
        super().__init__()
        if embed_dim % num_heads:
            raise ValueError(f"MultiheadAttention: embed_dim {embed_dim} not divisible by {num_heads} heads")
        self.embed_dim, self.num_heads = embed_dim, num_heads
        self.dropout, self.fast_dropout = dropout, fast_dropout
        self.in_proj_weight = nn.Parameter(torch.empty(3 * embed_dim, embed_dim))
        self.in_proj_bias = nn.Parameter(torch.empty(3 * embed_dim))
        self.out_proj = nn.Linear(embed_dim, embed_dim)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        """As torch.nn.MultiheadAttention: Xavier-uniform packed projection, zero biases."""
        nn.init.xavier_uniform_(self.in_proj_weight)
        nn.init.zeros_(self.in_proj_bias)
        nn.init.zeros_(self.out_proj.bias)

    def _heads(self, x: torch.Tensor) -> torch.Tensor:
        b, n, _ = x.shape
        return x.view(b, n, self.num_heads, -1).transpose(1, 2)  # (B, H, L, E/H)

    @staticmethod
    def _scores(q: torch.Tensor, k: torch.Tensor) -> torch.Tensor:
        """Scaled dot products of per-head queries and keys: (B, H, Lq, Lk)."""
        return torch.matmul(q * (1.0 / math.sqrt(q.shape[-1])), k.transpose(-2, -1))

    def forward(
        self,
        query: torch.Tensor,
        key: torch.Tensor,
        value: torch.Tensor,
        key_padding_mask: torch.Tensor | None = None,
        need_weights: bool | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """`need_weights=None`: the head-averaged weights in eval mode (for hooks), None in training."""
        e = self.embed_dim
        w, b = self.in_proj_weight, self.in_proj_bias
        if query is key:  # self-attention with positions on both: one projection for q and k
            q, k = F.linear(query, w[: 2 * e], b[: 2 * e]).chunk(2, dim=-1)
        else:
            q, k = F.linear(query, w[:e], b[:e]), F.linear(key, w[e : 2 * e], b[e : 2 * e])
        v = F.linear(value, w[2 * e :], b[2 * e :])
        q, k, v = self._heads(q), self._heads(k), self._heads(v)
        scores = self._scores(q, k)
        if key_padding_mask is not None:
            scores = scores.masked_fill(key_padding_mask[:, None, None, :], float("-inf"))
        attn = scores.softmax(dim=-1)
        kept = dropout(attn, self.dropout, self.training, self.fast_dropout)
        out = torch.matmul(kept, v)  # (B, H, Lq, E/H)
        out = self.out_proj(out.transpose(1, 2).reshape(query.shape[0], query.shape[1], e))
        if need_weights is None:
            need_weights = not self.training
        return out, (attn.mean(dim=1) if need_weights else None)

    def forward_constant_value(
        self, query: torch.Tensor, value_row: torch.Tensor, batch: int
    ) -> torch.Tensor:
        """`forward(q, q, v)[0]` when q = `query` (1, L, E) is shared by the batch and every value token is
        `value_row` (1, 1, E): the first self-attention of a DETR/ACT decoder, whose target is zero.

        Every value projects to the same vector, so the output is that vector scaled by each query's
        attention mass: 1 without dropout (no scores needed), the mass the dropout mask keeps with it
        (scores computed once, not per batch element; the mask is the same draw as `forward`'s). Returns
        (batch, L, E) when dropping, else (1, L, E) for the caller to broadcast.
        """
        e, w, b, h = self.embed_dim, self.in_proj_weight, self.in_proj_bias, self.num_heads
        v = F.linear(value_row.reshape(1, e), w[2 * e :], b[2 * e :])  # (1, E): every value token
        if not (self.training and self.dropout > 0.0):
            return self.out_proj(v).view(1, 1, e).expand(1, query.shape[1], e)
        q, k = (self._heads(t) for t in F.linear(query, w[: 2 * e], b[: 2 * e]).chunk(2, dim=-1))
        attn = self._scores(q, k).softmax(dim=-1)
        kept = dropout(attn.expand(batch, -1, -1, -1), self.dropout, True, self.fast_dropout).sum(-1)
        # out_proj(concat_h kept_h * v_h) = sum_h kept_h * (W_out[:, head h] @ v_h) + bias
        per_head = (self.out_proj.weight.view(e, h, -1) * v.view(1, h, -1)).sum(-1)  # (E, H)
        return torch.matmul(kept.transpose(1, 2), per_head.t()) + self.out_proj.bias  # (B, L, E)
