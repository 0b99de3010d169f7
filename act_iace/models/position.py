"""Fixed sinusoidal positional embeddings: 2-D for camera feature maps, 1-D for token sequences."""

from __future__ import annotations

import math

import torch


def sine_1d(length: int, dim: int, temperature: float = 10000.0) -> torch.Tensor:
    """(length, dim) transformer sinusoid table (sin on even channels, cos on odd ones)."""
    position = torch.arange(length, dtype=torch.float32).unsqueeze(1)
    freq = torch.exp(torch.arange(0, dim, 2, dtype=torch.float32) * (-math.log(temperature) / dim))
    table = torch.zeros(length, dim)
    table[:, 0::2] = torch.sin(position * freq)
    table[:, 1::2] = torch.cos(position * freq[: dim // 2])
    return table


def sine_2d(height: int, width: int, dim: int, temperature: float = 10000.0) -> torch.Tensor:
    """(height * width, dim) DETR-style sine embedding of a feature map, row-major like `flatten(2)`.

    Coordinates are normalised to (0, 2*pi]; the first dim/2 channels encode y, the rest x.
    """
    half = dim // 2
    eps = 1e-6
    y = torch.arange(1, height + 1, dtype=torch.float32) / (height + eps) * 2 * math.pi
    x = torch.arange(1, width + 1, dtype=torch.float32) / (width + eps) * 2 * math.pi
    dim_t = temperature ** (2 * (torch.arange(half, dtype=torch.float32) // 2) / half)
    pos_y = y[:, None] / dim_t  # (h, half)
    pos_x = x[:, None] / dim_t  # (w, half)
    pos_y = torch.stack((pos_y[:, 0::2].sin(), pos_y[:, 1::2].cos()), dim=2).flatten(1)
    pos_x = torch.stack((pos_x[:, 0::2].sin(), pos_x[:, 1::2].cos()), dim=2).flatten(1)
    grid = torch.cat(
        (pos_y[:, None, :].expand(height, width, half), pos_x[None, :, :].expand(height, width, half)), dim=2
    )
    return grid.reshape(height * width, dim)
