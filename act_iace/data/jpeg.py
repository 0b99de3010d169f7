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


# libjpeg's standard luminance quantisation table (any order: only its multiset is compared).
_LUMA = np.array([16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57,
                  69, 56, 14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64,
                  81, 104, 113, 92, 49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100,
                  103, 99])  # fmt: skip


def _scaled_luma(quality: int) -> np.ndarray:
    scale = 5000 // quality if quality < 50 else 200 - 2 * quality
    return np.sort(np.clip((_LUMA * scale + 50) // 100, 1, 255))


def quality_of(row: np.ndarray) -> int | None:
    """The libjpeg quality (1-100) whose luminance table is nearest the row's first 8-bit DQT table;
    None when the row holds no such table. Exact for files written by cv2 / libjpeg."""
    data = np.ascontiguousarray(row).tobytes()
    at = data.find(b"\xff\xdb")
    if at < 0 or len(data) < at + 69 or data[at + 4] >> 4:  # no table, or a 16-bit one
        return None
    table = np.sort(np.frombuffer(data[at + 5 : at + 69], dtype=np.uint8).astype(np.int64))
    return min(range(1, 101), key=lambda q: (int(np.abs(_scaled_luma(q) - table).sum()), -q))
