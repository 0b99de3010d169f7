"""Frame access for one camera dataset of an open episode file: raw ``(T, H, W, 3)`` or JPEG rows."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import h5py
import numpy as np

from act_iace.data import jpeg
from act_iace.data.errors import EpisodeFormatError

_BLOCK = 64  # frames read from HDF5 per slice: bounds memory when a camera is read whole
RESIZE = "area"  # the one resize method (cv2.INTER_AREA); recorded in a policy's ObservationSpec


def resize_frame(frame: np.ndarray, image_size: tuple[int, int] | None) -> np.ndarray:
    """``(h, w, 3) -> (H, W, 3)`` with ``cv2.INTER_AREA``; unchanged when already (H, W) or size is None."""
    if image_size is None or frame.shape[:2] == tuple(image_size):
        return frame
    height, width = image_size
    return cv2.resize(frame, (int(width), int(height)), interpolation=cv2.INTER_AREA)


class FrameSource:
    """Reads (and decodes, and resizes) frames of one camera dataset in ascending index order."""

    def __init__(
        self,
        dataset: h5py.Dataset,
        key: str,
        compressed: bool,
        error: Callable[[str, str], EpisodeFormatError],
    ) -> None:
        self._ds, self._key, self._compressed, self._error = dataset, key, compressed, error
        self._shape: tuple[int, int, int] | None = None if compressed else tuple(dataset.shape[1:])

    def shape(self) -> tuple[int, int, int]:
        if self._shape is None:
            self._shape = self._decode(self._slice(0, 1)[0], 0).shape
        return self._shape

    def jpeg_quality(self) -> int | None:
        """The JPEG quality frame 0 was written with (None for raw frames)."""
        return jpeg.quality_of(self._slice(0, 1)[0]) if self._compressed else None

    def _slice(self, start: int, stop: int) -> np.ndarray:
        try:
            return self._ds[start:stop]
        except OSError as err:
            raise self._error(self._key, f"unreadable data ({err})") from None

    def _decode(self, row: np.ndarray, t: int) -> np.ndarray:
        img = jpeg.decode_row(row)
        if img is None:
            raise self._error(self._key, f"frame {t} does not decode as JPEG")
        if self._shape is not None and img.shape != self._shape:
            raise self._error(self._key, f"frame {t} decodes to shape {img.shape}, frame 0 to {self._shape}")
        return img

    def read(
        self, indices: np.ndarray, image_size: tuple[int, int] | None, out: np.ndarray | None
    ) -> np.ndarray:
        """Frames at ``indices`` (ascending, ``(n,)``) as ``(n, H, W, 3) uint8``, resized to image_size."""
        n_total = self._ds.shape[0]
        if indices.size and (indices.min() < 0 or indices.max() >= n_total or np.any(np.diff(indices) <= 0)):
            raise self._error(self._key, f"frame indices must be ascending within [0, {n_total})")
        height, width = image_size if image_size is not None else self.shape()[:2]
        if out is None:
            out = np.empty((indices.size, height, width, 3), dtype=np.uint8)
        elif out.shape != (indices.size, height, width, 3):
            raise ValueError(
                f"{self._key}: out has shape {out.shape}, expected {(indices.size, height, width, 3)}"
            )
        if self._compressed:
            self.shape()  # reference shape from frame 0
        i = 0
        while i < indices.size:
            start = int(indices[i])
            stop = min(start + _BLOCK, n_total)
            j = int(np.searchsorted(indices, stop))
            block = self._slice(start, stop)
            for k in range(i, j):
                t = int(indices[k])
                frame = self._decode(block[t - start], t) if self._compressed else block[t - start]
                out[k] = resize_frame(frame, (height, width))
            i = j
        return out
