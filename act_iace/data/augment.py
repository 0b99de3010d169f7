"""Image augmentation for training batches (pure functions on tensors).

`random_shift` is DrQ's random shift (Kostrikov et al. 2020; also Diffusion Policy's crop): pad each image
by `pad` pixels, replicating its border, and crop back to the original size at a random offset. It is the
same as indexing with clamped row/column indices, which is what it does, so no padded copy is made.
"""

from __future__ import annotations

import torch


def random_shift(images: torch.Tensor, pad: int, generator: torch.Generator | None = None) -> torch.Tensor:
    """images (B, N, C, H, W), any dtype -> (B, N, C, H, W), each of the B*N images shifted by its own
    offset (dy, dx), each uniform in [-pad, pad]; border pixels are repeated into the vacated area.

    The result is laid out channels-last (a (B, N, H, W, C) tensor permuted), as the loader's batches are.
    `pad` 0 returns `images` itself.
    """
    if pad < 0:
        raise ValueError(f"random_shift: pad must be >= 0, got {pad}")
    if pad == 0:
        return images
    b, n, c, h, w = images.shape
    flat = images.reshape(b * n, c, h, w)
    shifts = torch.randint(-pad, pad + 1, (b * n, 2), generator=generator, device=images.device)
    rows = (torch.arange(h, device=images.device) + shifts[:, :1]).clamp_(0, h - 1)  # (M, H)
    cols = (torch.arange(w, device=images.device) + shifts[:, 1:]).clamp_(0, w - 1)  # (M, W)
    m = torch.arange(b * n, device=images.device)[:, None, None]
    out = flat[m, :, rows[:, :, None], cols[:, None, :]]  # advanced indices first: (M, H, W, C)
    return out.reshape(b, n, h, w, c).permute(0, 1, 4, 2, 3)
