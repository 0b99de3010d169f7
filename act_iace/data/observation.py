"""`ObservationSpec`: what a policy observes and how each of its frames is made; saved in its checkpoint.

Training frames come from episode files: rendered (or captured) at `source_size`, stored as JPEG at
`jpeg_quality` (None: raw), then area-resized to `image_size` by the cache. `make_frame` applies the
same steps to a freshly rendered frame, so evaluation sees what training saw (docs/interfaces.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from act_iace.data import jpeg
from act_iace.data.frames import RESIZE, resize_frame
from aloha_spec import CONTROL_HZ, STATE_DIM


@dataclass(frozen=True)
class ObservationSpec:
    task: str
    cameras: tuple[str, ...]
    image_size: tuple[int, int]  # (H, W) the policy sees
    stride: int = 2  # control steps per policy step
    state_dim: int = STATE_DIM
    control_hz: int = CONTROL_HZ
    source_size: tuple[int, int] | None = None  # (H, W) frames are rendered at; None: image_size
    resize: str = RESIZE
    jpeg_quality: int | None = None  # training frames went through JPEG at this quality; None: raw

    def __post_init__(self) -> None:
        object.__setattr__(self, "cameras", tuple(self.cameras))
        object.__setattr__(self, "image_size", tuple(int(x) for x in self.image_size))
        if self.source_size is not None:
            object.__setattr__(self, "source_size", tuple(int(x) for x in self.source_size))
        if self.stride < 1 or self.control_hz % self.stride:
            raise ValueError(f"observation.stride: must divide {self.control_hz}, got {self.stride}")
        if self.resize != RESIZE:
            raise ValueError(f"observation.resize: unknown {self.resize!r}; known: {RESIZE}")

    @property
    def policy_hz(self) -> int:
        return self.control_hz // self.stride

    @property
    def render_size(self) -> tuple[int, int]:
        return self.source_size or self.image_size

    def make_frame(self, frame: np.ndarray) -> np.ndarray:
        """``(h, w, 3) uint8`` rendered at `render_size` -> ``(H, W, 3) uint8``, as the training cache
        made it: JPEG round trip (when training frames were JPEG), then area resize."""
        if self.jpeg_quality is not None:
            frame = jpeg.decode_row(jpeg.encode_frames(frame[None], self.jpeg_quality)[0])
        return resize_frame(frame, self.image_size)

    def to_dict(self) -> dict[str, Any]:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ObservationSpec:
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"observation: unknown keys {unknown}; known: {', '.join(sorted(known))}")
        return cls(**data)
