"""JPEG rows as the ALOHA 2 / Mobile ALOHA recorders store them.

Each frame is ``cv2.imencode('.jpg', frame)`` of the array as given (no colour conversion, so the bytes
round-trip the channel order unchanged, like the original tools), zero-padded to a common row length.
JPEG decoders stop at the end-of-image marker, so the padding needs no trimming.
"""

from __future__ import annotations

import cv2
import numpy as np


def encode_frames(frames: np.ndarray, quality: int = 90) -> list[np.ndarray]:
    """Encode ``(T, H, W, 3) uint8`` frames into a list of T 1-D uint8 JPEG byte arrays."""
    params = [int(cv2.IMWRITE_JPEG_QUALITY), int(quality)]
    out = []
    for t, frame in enumerate(frames):
        ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(frame), params)
        if not ok:
            raise ValueError(f"frame {t}: JPEG encoding failed")
        out.append(buf.reshape(-1))
    return out


def pad_rows(rows: list[np.ndarray], length: int) -> np.ndarray:
    """Stack 1-D uint8 rows into ``(T, length) uint8``, zero-padded on the right."""
    out = np.zeros((len(rows), length), dtype=np.uint8)
    for t, row in enumerate(rows):
        out[t, : row.size] = row
    return out


def decode_row(row: np.ndarray) -> np.ndarray | None:
    """Decode one (possibly zero-padded) JPEG row to ``(H, W, 3) uint8``; None when it does not decode."""
    if row.size == 0 or not row.any():
        return None
    try:
        img = cv2.imdecode(np.ascontiguousarray(row), cv2.IMREAD_COLOR)
    except cv2.error:
        return None
    return img
