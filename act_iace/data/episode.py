"""Read, validate and write ALOHA-format HDF5 episodes (one ``episode_<i>.hdf5`` file per episode).

Layouts accepted (see docs/data.md): the original ACT sim layout (camera ``top``, no ``compress``
attribute), the real ALOHA layout (four cameras, ``effort``) and the JPEG-compressed ALOHA 2 / Mobile
ALOHA layout (``attrs['compress']``, zero-padded ``(T, L) uint8`` rows, optional ``/compress_len``).
Every problem is raised as one `EpisodeFormatError` line ``"<file>: <key>: <problem>"``.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from act_iace.data import jpeg
from act_iace.data.errors import EpisodeFormatError
from act_iace.data.frames import FrameSource
from act_iace.kill_points import kill_point
from aloha_spec import STATE_DIM

QPOS, QVEL, EFFORT, ACTION = "/observations/qpos", "/observations/qvel", "/observations/effort", "/action"
IMAGES, COMPRESS_LEN = "/observations/images", "/compress_len"
_EPISODE_RE = re.compile(r"^episode_(\d+)\.hdf5$")


@dataclass
class Episode:
    """One decoded episode. Arrays are time-major; T is the number of (50 Hz) timesteps."""

    path: Path
    qpos: np.ndarray  # (T, D) float32
    qvel: np.ndarray  # (T, D) float32
    action: np.ndarray  # (T, D) float32
    images: dict[str, np.ndarray]  # cam -> (T, H, W, 3) uint8
    effort: np.ndarray | None = None  # (T, D) float32, real robots only
    compressed: bool = False
    attrs: dict[str, Any] = field(default_factory=dict)  # root attributes; `stages` decoded from JSON

    @property
    def length(self) -> int:
        return int(self.qpos.shape[0])

    @property
    def cameras(self) -> list[str]:
        return list(self.images)

    @property
    def sim(self) -> bool | None:
        return self.attrs.get("sim")

    @property
    def fps(self) -> float | None:
        return self.attrs.get("fps")

    @property
    def success(self) -> bool | None:
        return self.attrs.get("success")

    @property
    def stages(self) -> dict | None:
        return self.attrs.get("stages")


def _attr_value(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


class EpisodeReader:
    """An open episode file: low-dimensional arrays loaded and validated, image frames decoded on demand.

    ``with EpisodeReader(path, cameras=["top"]) as ep: frames = ep.frames("top", [0, 2, 4], (240, 320))``.
    Opening validates keys, shapes, lengths, state dimension, finiteness and the requested cameras;
    `frames` raises on a frame that does not decode.
    """

    def __init__(
        self, path: str | Path, cameras: Sequence[str] | None = None, state_dim: int | None = STATE_DIM
    ):
        self.path = Path(path)
        if not self.path.is_file():
            raise EpisodeFormatError(self.path, "/", "file does not exist")
        try:
            self._h5 = h5py.File(self.path, "r")
        except OSError as err:
            raise EpisodeFormatError(self.path, "/", f"truncated or not an HDF5 file ({err})") from None
        try:
            self._load(cameras, state_dim)
        except BaseException:
            self._h5.close()
            raise

    def __enter__(self) -> EpisodeReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._h5.close()

    def _error(self, key: str, problem: str) -> EpisodeFormatError:
        return EpisodeFormatError(self.path, key, problem)

    def _load(self, cameras: Sequence[str] | None, state_dim: int | None) -> None:
        self.attrs = {k: _attr_value(v) for k, v in self._h5.attrs.items()}
        if isinstance(self.attrs.get("stages"), str):
            try:
                self.attrs["stages"] = json.loads(self.attrs["stages"])
            except json.JSONDecodeError as err:
                raise self._error("attrs/stages", f"not valid JSON ({err})") from None
        self.compressed = bool(self.attrs.get("compress", False))
        self.qpos = self._lowdim(QPOS, None, state_dim)
        self.length = int(self.qpos.shape[0])
        if self.length == 0:
            raise self._error(QPOS, "episode has 0 timesteps")
        dim = self.qpos.shape[1]
        self.qvel = self._lowdim(QVEL, self.length, dim)
        self.action = self._lowdim(ACTION, self.length, dim)
        self.effort = self._lowdim(EFFORT, self.length, dim) if EFFORT in self._h5 else None
        group = self._h5.get(IMAGES)
        if not isinstance(group, h5py.Group):
            raise self._error(IMAGES, "missing key (no camera group)")
        self.cameras_in_file = sorted(k for k in group if isinstance(group[k], h5py.Dataset))
        if cameras is None:
            cameras = self.cameras_in_file
            if not cameras:
                raise self._error(IMAGES, "no cameras in file")
        self.cameras = list(cameras)
        self._sources = {cam: self._image_source(cam) for cam in self.cameras}
        if self.compressed and COMPRESS_LEN in self._h5:
            shape = self._h5[COMPRESS_LEN].shape
            if len(shape) != 2 or shape != (len(self.cameras_in_file), self.length):
                expected = (len(self.cameras_in_file), self.length)
                raise self._error(COMPRESS_LEN, f"shape {shape} does not match (n_cams, T) = {expected}")

    def _read(self, key: str) -> np.ndarray:
        try:
            return self._h5[key][()]
        except (OSError, KeyError) as err:
            raise self._error(key, f"unreadable data ({err})") from None

    def _lowdim(self, key: str, length: int | None, dim: int | None) -> np.ndarray:
        node = self._h5.get(key)
        if node is None:
            raise self._error(key, "missing key")
        if not isinstance(node, h5py.Dataset):
            raise self._error(key, "expected a dataset, found a group")
        if len(node.shape) != 2:
            raise self._error(key, f"shape mismatch: expected (T, D), got {node.shape}")
        if node.dtype.kind not in "fiub":
            raise self._error(key, f"expected a numeric array, got dtype {node.dtype}")
        if length is not None and node.shape[0] != length:
            raise self._error(key, f"length mismatch: {node.shape[0]} rows, {QPOS} has {length}")
        if dim is not None and node.shape[1] != dim:
            raise self._error(key, f"wrong state dimension: got {node.shape[1]}, expected {dim}")
        data = self._read(key).astype(np.float32)
        bad = ~np.isfinite(data)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise self._error(key, f"{int(bad.sum())} non-finite values (NaN/inf), first at row {row}")
        return data

    def _image_source(self, cam: str) -> FrameSource:
        key = f"{IMAGES}/{cam}"
        if cam not in self.cameras_in_file:
            present = ", ".join(self.cameras_in_file) or "none"
            raise self._error(key, f"camera not in file (cameras present: {present})")
        node = self._h5[key]
        if node.dtype != np.uint8:
            raise self._error(key, f"expected uint8 images, got dtype {node.dtype}")
        if len(node.shape) not in (2, 4):
            raise self._error(
                key, f"shape mismatch: expected (T, H, W, 3) or (T, L) JPEG rows, got {node.shape}"
            )
        if node.shape[0] != self.length:
            raise self._error(key, f"length mismatch: {node.shape[0]} frames, {QPOS} has {self.length}")
        if self.compressed and len(node.shape) != 2:
            raise self._error(
                key, f"shape mismatch: attrs compress=True needs (T, L) JPEG rows, got {node.shape}"
            )
        if not self.compressed and (len(node.shape) != 4 or node.shape[3] != 3):
            hint = (
                " (2-D rows look like JPEG data: attrs['compress'] missing?)" if len(node.shape) == 2 else ""
            )
            raise self._error(key, f"shape mismatch: expected (T, H, W, 3), got {node.shape}{hint}")
        return FrameSource(node, key, self.compressed, self._error)

    def image_shape(self, cam: str) -> tuple[int, int, int]:
        """Native (H, W, 3) of camera ``cam`` (decodes frame 0 of a compressed camera)."""
        return self._sources[cam].shape()

    def jpeg_quality(self, cam: str) -> int | None:
        """JPEG quality camera ``cam`` was stored at (from frame 0); None for raw frames."""
        return self._sources[cam].jpeg_quality()

    def frames(
        self,
        cam: str,
        indices: Sequence[int] | np.ndarray | None = None,
        image_size: tuple[int, int] | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Decoded frames of ``cam`` at ascending ``indices`` (all when None): ``(n, H, W, 3) uint8``.

        ``image_size=(H, W)`` resizes each frame (``cv2.INTER_AREA``); ``out`` receives the frames in place.
        """
        idx = np.arange(self.length) if indices is None else np.asarray(indices, dtype=np.int64)
        return self._sources[cam].read(idx, image_size, out)


def read_episode(
    path: str | Path,
    cameras: Sequence[str] | None = None,
    state_dim: int | None = STATE_DIM,
    *,
    image_size: tuple[int, int] | None = None,
) -> Episode:
    """Read and validate one episode, decoding every frame of the requested cameras (all when None).

    ``state_dim=None`` accepts any state dimension; ``image_size=(H, W)`` resizes frames (INTER_AREA).
    Raises `EpisodeFormatError` (one line: file, key, problem) on malformed input.
    """
    with EpisodeReader(path, cameras, state_dim) as ep:
        images = {cam: ep.frames(cam, image_size=image_size) for cam in ep.cameras}
        return Episode(Path(path), ep.qpos, ep.qvel, ep.action, images, ep.effort, ep.compressed, ep.attrs)


def list_episodes(directory: str | Path) -> list[Path]:
    """``episode_<i>.hdf5`` files of ``directory`` in numeric order of ``i`` (other files are ignored)."""
    directory = Path(directory)
    if not directory.is_dir():
        raise EpisodeFormatError(directory, "/", "not a directory")
    found = [(int(m.group(1)), p) for p in directory.iterdir() if (m := _EPISODE_RE.match(p.name))]
    return [p for _, p in sorted(found)]


def no_episodes_error(directory: str | Path) -> EpisodeFormatError:
    """The error for a directory without ``episode_<N>.hdf5`` files, naming the HDF5 files it does hold."""
    others = sorted(p.name for p in Path(directory).glob("*.hdf5"))
    problem = "no episode_<N>.hdf5 files (the rule: episode_ then a number, e.g. episode_0.hdf5)"
    if others:
        shown = ", ".join(others[:3]) + (f" and {len(others) - 3} more" if len(others) > 3 else "")
        problem += f"; found {len(others)} other .hdf5 file(s): {shown}; rename them to match"
    return EpisodeFormatError(directory, "/", problem)


def _check_array(path: Path, key: str, arr: np.ndarray, length: int, ndim: int) -> None:
    if arr.ndim != ndim:
        raise EpisodeFormatError(path, key, f"expected {ndim}-D array, got shape {arr.shape}")
    if arr.shape[0] != length:
        raise EpisodeFormatError(path, key, f"length mismatch: {arr.shape[0]} rows, qpos has {length}")


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _attr_to_h5(value: Any) -> Any:
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, default=_json_default)
    return value


def write_episode(
    path: str | Path,
    *,
    qpos: np.ndarray,
    qvel: np.ndarray,
    action: np.ndarray,
    images: dict[str, np.ndarray],
    effort: np.ndarray | None = None,
    sim: bool = True,
    compress: bool = False,
    jpeg_quality: int = 90,
    attrs: dict[str, Any] | None = None,
) -> Path:
    """Write one episode in the ALOHA layout, atomically (``<path>.tmp`` then ``os.replace``).

    Shapes: qpos/qvel/action/effort ``(T, D)``, images ``cam -> (T, H, W, 3) uint8``. ``compress=True``
    stores each frame as a zero-padded JPEG row ``(T, L) uint8`` plus ``/compress_len`` ``(n_cams, T)``
    (camera order of ``images``). ``attrs`` (fps, task, seed, success, stages, ...) become root
    attributes; dicts and lists are stored as JSON strings.
    """
    path = Path(path)
    qpos = np.asarray(qpos, dtype=np.float32)
    if qpos.ndim != 2:
        raise EpisodeFormatError(path, QPOS, f"expected (T, D) array, got shape {qpos.shape}")
    length = qpos.shape[0]
    lowdim = {QVEL: qvel, ACTION: action} | ({EFFORT: effort} if effort is not None else {})
    lowdim = {k: np.asarray(v, dtype=np.float32) for k, v in lowdim.items()}
    for key, arr in lowdim.items():
        _check_array(path, key, arr, length, 2)
    if not images:
        raise EpisodeFormatError(path, IMAGES, "no cameras given")
    for cam, frames in images.items():
        key = f"{IMAGES}/{cam}"
        _check_array(path, key, frames, length, 4)
        if frames.dtype != np.uint8 or frames.shape[3] != 3:
            raise EpisodeFormatError(
                path, key, f"expected (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}"
            )
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["sim"] = bool(sim)
            f.attrs["compress"] = bool(compress)
            for name, value in (attrs or {}).items():
                if value is not None:
                    f.attrs[name] = _attr_to_h5(value)
            f.create_dataset(QPOS, data=qpos)
            kill_point("episode_write")
            for key, arr in lowdim.items():
                f.create_dataset(key, data=arr)
            group = f.require_group(IMAGES)
            if compress:
                rows = {cam: jpeg.encode_frames(frames, jpeg_quality) for cam, frames in images.items()}
                width = max(r.size for cam_rows in rows.values() for r in cam_rows)
                for cam, cam_rows in rows.items():
                    group.create_dataset(cam, data=jpeg.pad_rows(cam_rows, width), chunks=(1, width))
                lengths = [[r.size for r in cam_rows] for cam_rows in rows.values()]
                f.create_dataset(COMPRESS_LEN, data=np.asarray(lengths, dtype=np.int32))
            else:
                for cam, frames in images.items():
                    group.create_dataset(cam, data=frames, chunks=(1, *frames.shape[1:]))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
