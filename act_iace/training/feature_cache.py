"""Frozen-backbone feature cache: run the ResNet18 once over every cached frame, train on its features.

With `model.freeze_backbone=true` the backbone is a fixed function of the frame, so its output can be
computed once per frame (the dataset's global `frame` index) and looked up at every step; the model
then runs `model(qpos, features=...)` and skips the backbone's forward and backward entirely. This is a
documented deviation from the paper, which trains the backbone end to end (docs/training.md): a frozen
ImageNet (or, offline, randomly initialised) backbone, and features stored as `train.feature_cache_dtype`
(float16 halves memory at a rounding cost of ~1e-3 relative).

Memory: frames x cameras x 512 x ceil(H/32) x ceil(W/32) values, e.g. 15000 frames x 3 cameras x
512 x 3 x 4 x 2 bytes = 550 MB at 96x128 in float16.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

DTYPES = {"float32": torch.float32, "float16": torch.float16, "bfloat16": torch.bfloat16}


class FeatureCache:
    """Backbone features per global frame index: `features[row[frame]]` is (N_cam, C, h, w)."""

    def __init__(self, features: torch.Tensor, row_of_frame: torch.Tensor) -> None:
        self.features = features  # (F, N_cam, C, h, w), stored dtype
        self.row_of_frame = row_of_frame  # (max_frame + 1,) int64, -1 where a frame was not cached

    @property
    def num_frames(self) -> int:
        return int(self.features.shape[0])

    @property
    def nbytes(self) -> int:
        return self.features.numel() * self.features.element_size()

    @classmethod
    @torch.no_grad()
    def build(
        cls,
        image_features: Callable[[torch.Tensor], torch.Tensor],
        frames: np.ndarray,
        *,
        batch_size: int = 32,
        device: torch.device | str = "cpu",
        dtype: str = "float32",
        progress: bool = False,
    ) -> FeatureCache:
        """Run `image_features((B, N_cam, 3, H, W) float in [0, 1]) -> (B, N_cam, C, h, w)` once over
        `frames (F, N_cam, H, W, 3) uint8` (the data layer's `EpisodeCache.images`, indexed by `frame`)."""
        if frames.ndim != 5 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
            raise ValueError(
                f"feature cache: frames must be (F, N_cam, H, W, 3) uint8, got {frames.shape} {frames.dtype}"
            )
        chunks = []
        starts = range(0, len(frames), batch_size)
        for start in tqdm(starts, desc="feature cache", disable=not progress, unit="batch"):
            block = torch.from_numpy(np.ascontiguousarray(frames[start : start + batch_size]))
            images = block.permute(0, 1, 4, 2, 3).to(device).float().div_(255.0)
            chunks.append(image_features(images).to("cpu", DTYPES[dtype]))
        if not chunks:
            raise ValueError("feature cache: no frames to cache")
        features = torch.cat(chunks)
        return cls(features, torch.arange(len(features)))

    def lookup(self, frame: torch.Tensor) -> torch.Tensor:
        """(B,) frame indices -> (B, N_cam, C, h, w) float32 features."""
        rows = self.row_of_frame[frame.long().cpu()]
        if (rows < 0).any():
            missing = frame[rows < 0][:3].tolist()
            raise KeyError(f"feature cache: frames {missing} were not cached")
        return self.features[rows].float()

    def attach(self, batch: dict[str, Any], device: torch.device | str) -> dict[str, Any]:
        """Replace `images` by cached `features` (on `device`) in a dataset batch."""
        out = {k: v for k, v in batch.items() if k != "images"}
        out["features"] = self.lookup(batch["frame"]).to(device, non_blocking=True)
        return out
