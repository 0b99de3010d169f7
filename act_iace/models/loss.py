"""Training loss: L1 over valid (non-padded) chunk steps + kl_weight x KL(q(z|x) || N(0, I))."""

from __future__ import annotations

import torch


def masked_l1(pred: torch.Tensor, target: torch.Tensor, is_pad: torch.Tensor | None) -> torch.Tensor:
    """Mean |pred - target| over valid steps x dims. pred/target (B, K, D), is_pad (B, K) bool.

    Unlike ACT, padded steps are excluded from the denominator too, so a short episode's tail does not
    dilute its loss.
    """
    err = (pred.float() - target.float()).abs()  # float32 even under bf16 autocast
    if is_pad is None:
        return err.mean()
    valid = (~is_pad.bool()).unsqueeze(-1).to(err.dtype)
    count = valid.sum() * err.shape[-1]
    return (err * valid).sum() / count.clamp(min=1.0)


def gaussian_kl(mu: torch.Tensor, logvar: torch.Tensor) -> torch.Tensor:
    """KL(N(mu, exp(logvar)) || N(0, I)), summed over latent dims, averaged over the batch. (B, L) -> ()."""
    mu, logvar = mu.float(), logvar.float()
    per_dim = -0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp())
    return per_dim.sum(dim=-1).mean()
