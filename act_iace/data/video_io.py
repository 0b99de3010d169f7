"""MP4 video through PyAV (`av`): encode RGB frames, decode them back with their timestamps.

The LeRobot dataset format stores every camera as MP4 video (docs/data.md, "LeRobot datasets"). Frames
are ``(H, W, 3) uint8`` RGB in both directions; a decoded frame's time is ``pts * time_base`` seconds.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.errors import EpisodeFormatError

# LeRobot's names for codecs (`vcodec`) -> the FFmpeg encoder PyAV opens, and what info.json calls it
ENCODERS = {"libsvtav1": ("libsvtav1", "av1"), "h264": ("libx264", "h264"), "libx264": ("libx264", "h264")}


class VideoWriter:
    """Append frames to one MP4 stream at ``fps``; `frames_written` counts them (pts = frame number).

    ``g`` is the keyframe interval and ``crf`` the quality (LeRobot's recorder: libsvtav1, g=2, crf=30,
    yuv420p). Use as a context manager; `close` flushes the encoder.
    """

    def __init__(
        self,
        path: str | Path,
        fps: int,
        height: int,
        width: int,
        vcodec: str = "libsvtav1",
        crf: int = 30,
        g: int = 2,
        pix_fmt: str = "yuv420p",
    ) -> None:
        import av

        if vcodec not in ENCODERS:
            raise ValueError(f"vcodec: unknown {vcodec!r}; known: {', '.join(ENCODERS)}")
        os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 prints a banner per stream otherwise (1 = errors)
        self.path, self.fps, self.vcodec = Path(path), int(fps), vcodec
        self.shape = (int(height), int(width), 3)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._container = av.open(str(self.path), "w")
        options = {"g": str(g), "crf": str(crf)}
        if vcodec == "libsvtav1":
            options["preset"] = "8"
        self._stream = self._container.add_stream(ENCODERS[vcodec][0], rate=self.fps, options=options)
        self._stream.width, self._stream.height, self._stream.pix_fmt = int(width), int(height), pix_fmt
        self._stream.time_base = Fraction(1, self.fps)
        self.frames_written = 0

    def add(self, frame: np.ndarray) -> None:
        """One ``(H, W, 3) uint8`` RGB frame."""
        import av

        if frame.shape != self.shape or frame.dtype != np.uint8:
            raise ValueError(f"{self.path}: frame {frame.shape} {frame.dtype}, stream is {self.shape} uint8")
        vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
        vf.pts, vf.time_base = self.frames_written, Fraction(1, self.fps)
        for packet in self._stream.encode(vf):
            self._container.mux(packet)
        self.frames_written += 1

    def close(self) -> None:
        if self._container is None:
            return
        try:
            for packet in self._stream.encode():
                self._container.mux(packet)
        finally:
            self._container.close()
            self._container = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def video_info(path: str | Path) -> dict[str, Any]:
    """The ``info`` block LeRobot keeps per video feature (height, width, codec, pix_fmt, fps, ...)."""
    import av

    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        return {
            "video.height": int(stream.height),
            "video.width": int(stream.width),
            "video.codec": stream.codec.canonical_name,
            "video.pix_fmt": stream.pix_fmt,
            "video.is_depth_map": False,
            "video.fps": int(stream.base_rate),
            "video.channels": 3,
            "has_audio": len(container.streams.audio) > 0,
        }


def iter_frames(path: str | Path, key: str) -> Iterator[tuple[float, Any]]:
    """``(time_s, frame)`` for every frame of the first video stream, in decoding order.

    ``frame`` is a PyAV frame: ``frame.to_ndarray(format="rgb24")`` makes the ``(H, W, 3)`` array (only
    call it for the frames you keep). A missing or undecodable file raises `EpisodeFormatError` naming
    ``path`` and ``key``.
    """
    import av

    path = Path(path)
    if not path.is_file():
        raise EpisodeFormatError(path, key, "video file does not exist")
    try:
        with av.open(str(path)) as container:
            if not container.streams.video:
                raise EpisodeFormatError(path, key, "no video stream in file")
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            for frame in container.decode(stream):
                if frame.pts is None:
                    raise EpisodeFormatError(path, key, "a decoded frame has no timestamp (pts)")
                yield float(frame.pts * frame.time_base), frame
    except av.error.FFmpegError as err:
        raise EpisodeFormatError(path, key, f"does not decode as video ({err})") from None
