"""Tile camera frames into one picture and write episodes as mp4 (imageio + ffmpeg)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from act_iace.atomic import atomic_write


def tile_frames(frames: Sequence[np.ndarray], cols: int | None = None) -> np.ndarray:
    """Tile same-sized camera frames ``(H, W, 3) uint8`` row-major into ``(rows*H, cols*W, 3)``.

    ``cols`` defaults to ceil(sqrt(N)) (2x2 for ALOHA's four cameras); empty slots are black.
    """
    if not frames:
        raise ValueError("tile_frames: no frames")
    h, w, c = frames[0].shape
    for f in frames:
        if f.shape != (h, w, c):
            raise ValueError(f"tile_frames: frame shape {f.shape} differs from {(h, w, c)}")
    cols = cols or math.ceil(math.sqrt(len(frames)))
    rows = math.ceil(len(frames) / cols)
    out = np.zeros((rows * h, cols * w, c), dtype=np.uint8)
    for i, f in enumerate(frames):
        r, q = divmod(i, cols)
        out[r * h : (r + 1) * h, q * w : (q + 1) * w] = f
    return out


def write_mp4(path: str | Path, frames: Sequence[np.ndarray], fps: float) -> Path:
    """Write ``(H, W, 3) uint8`` frames to an H.264 mp4, atomically; sizes are padded to even numbers."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not frames:
        raise ValueError(f"{path}: no frames to write")
    h, w = frames[0].shape[:2]
    ph, pw = h + h % 2, w + w % 2  # yuv420p needs even sizes

    def write(tmp: Path) -> None:
        writer = imageio.get_writer(tmp, fps=fps, codec="libx264", macro_block_size=1, pixelformat="yuv420p")
        try:
            for f in frames:
                if (ph, pw) != (h, w):
                    f = np.pad(f, ((0, ph - h), (0, pw - w), (0, 0)))
                writer.append_data(f)
        finally:
            writer.close()

    return atomic_write(path, write)
