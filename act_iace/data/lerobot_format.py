"""LeRobot datasets (format v3.0, and v2.1) as a data source: the format's facts, its metadata, its rows.

A LeRobot dataset is a directory with ``meta/info.json`` (fps, features, path templates), per-episode
metadata (v3.0: ``meta/episodes/chunk-*/file-*.parquet``; v2.1: ``meta/episodes.jsonl``), frame rows in
parquet files under ``data/`` and one MP4 per camera under ``videos/`` (v3.0 concatenates many episodes in
one file and gives each episode's ``from_timestamp``). Read with pyarrow and PyAV; lerobot is not needed.

Key mapping (docs/data.md): ``observation.state`` -> qpos, ``action`` -> action, ``observation.velocity``
-> qvel, ``observation.effort`` -> effort, ``observation.images.<cam>`` -> camera ``<cam>``; a requested
camera missing under its own name is looked up under its aliases (`CAMERA_ALIASES`: ``cam_high`` <-
``top``, the name of ACT's and gym-aloha's sim datasets). Every problem is one `EpisodeFormatError` line
naming the file, the key and what is wrong.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.errors import EpisodeFormatError
from aloha_spec import CONTROL_HZ

INFO = "meta/info.json"
STATE, VELOCITY, EFFORT, ACTION = "observation.state", "observation.velocity", "observation.effort", "action"
IMAGE_PREFIX = "observation.images."
CAMERA_ALIASES: dict[str, tuple[str, ...]] = {"cam_high": ("top",)}
VERSIONS = ("v2.1", "v3.0")
EXTRA_PREFIX = "act_iace/"  # episode-metadata columns this project's exporter adds (seed, success, stages)


def is_lerobot_root(path: str | Path) -> bool:
    """True when ``path`` is a directory holding ``meta/info.json`` (a LeRobot dataset root)."""
    return (Path(path) / INFO).is_file()


@dataclass(frozen=True)
class EpisodeRef:
    """Where one episode's rows and frames are. ``videos``: feature key -> (mp4 path, from_timestamp)."""

    index: int
    length: int
    data_file: Path
    videos: dict[str, tuple[Path, float]]
    attrs: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The name the split records for this episode (no file of that name exists)."""
        return f"episode_{self.index:06d}"


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise EpisodeFormatError(path, "/", f"not readable JSON ({err})") from None


def _read_parquet(path: Path, columns: list[str] | None = None) -> Any:
    import pyarrow.parquet as pq

    if not path.is_file():
        raise EpisodeFormatError(path, "/", "parquet file does not exist")
    try:
        table = pq.read_table(path)
    except Exception as err:  # pyarrow raises ArrowInvalid, OSError, ... for a damaged file
        raise EpisodeFormatError(path, "/", f"truncated or not a parquet file ({err})") from None
    missing = [c for c in columns or [] if c not in table.column_names]
    if missing:
        raise EpisodeFormatError(
            path, missing[0], f"missing column (columns: {', '.join(table.column_names)})"
        )
    return table


def column_matrix(table: Any, key: str, path: Path) -> np.ndarray:
    """A list-of-numbers column -> ``(rows, D)`` float32; refuses ragged rows, non-numbers and NaN/inf."""
    import pyarrow as pa

    col = table.column(key).combine_chunks()
    if not (
        pa.types.is_list(col.type)
        or pa.types.is_fixed_size_list(col.type)
        or pa.types.is_large_list(col.type)
    ):
        raise EpisodeFormatError(path, key, f"expected a list of numbers per row, got {col.type}")
    if col.null_count:
        raise EpisodeFormatError(path, key, f"{col.null_count} null rows")
    lengths = np.asarray(col.value_lengths()) if len(col) else np.zeros(0, dtype=np.int64)
    if lengths.size and lengths.min() != lengths.max():
        raise EpisodeFormatError(path, key, f"rows of different lengths ({lengths.min()}..{lengths.max()})")
    values = col.flatten()
    if not (pa.types.is_floating(values.type) or pa.types.is_integer(values.type)):
        raise EpisodeFormatError(path, key, f"expected numbers, got {values.type}")
    data = values.to_numpy(zero_copy_only=False).astype(np.float32).reshape(len(col), -1)
    bad = ~np.isfinite(data)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise EpisodeFormatError(
            path, key, f"{int(bad.sum())} non-finite values (NaN/inf), first at row {row}"
        )
    return data


class LeRobotSource:
    """A LeRobot dataset root: metadata read and checked on open; rows and frames read on demand."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.info_path = self.root / INFO
        if not self.info_path.is_file():
            raise EpisodeFormatError(self.info_path, "/", "file does not exist (not a LeRobot dataset)")
        info = _read_json(self.info_path)
        if not isinstance(info, dict):
            raise EpisodeFormatError(self.info_path, "/", "expected a JSON object")
        for key in ("codebase_version", "fps", "features", "data_path"):
            if key not in info:
                raise EpisodeFormatError(self.info_path, key, "missing key")
        self.info, self.version = info, str(info["codebase_version"])
        if self.version not in VERSIONS:
            raise EpisodeFormatError(
                self.info_path, "codebase_version", f"{self.version!r} is not one of {', '.join(VERSIONS)}"
            )
        fps = info["fps"]
        if isinstance(fps, bool) or not isinstance(fps, (int, float)) or fps <= 0 or fps != int(fps):
            raise EpisodeFormatError(self.info_path, "fps", f"expected a positive whole number, got {fps!r}")
        self.fps = int(fps)
        self.features: dict[str, dict[str, Any]] = info["features"]
        for key in (STATE, ACTION):
            if key not in self.features:
                raise EpisodeFormatError(self.info_path, f"features/{key}", "missing feature")
        self.episodes = self._episodes()
        if not self.episodes:
            raise EpisodeFormatError(self.root, "meta/episodes", "the dataset has no episodes")

    # ---- metadata -----------------------------------------------------------------------------
    @property
    def camera_keys(self) -> list[str]:
        return [k for k, ft in self.features.items() if ft.get("dtype") in ("video", "image")]

    @property
    def cameras(self) -> list[str]:
        return [k[len(IMAGE_PREFIX) :] for k in self.camera_keys if k.startswith(IMAGE_PREFIX)]

    def camera_key(self, camera: str) -> str:
        """The feature key holding ``camera`` (its own name first, then `CAMERA_ALIASES`)."""
        for name in (camera, *CAMERA_ALIASES.get(camera, ())):
            key = IMAGE_PREFIX + name
            if key in self.features and self.features[key].get("dtype") == "video":
                return key
            if key in self.features:
                dtype = self.features[key].get("dtype")
                raise EpisodeFormatError(
                    self.info_path, f"features/{key}", f"dtype {dtype!r}: only video is read"
                )
        present = ", ".join(self.cameras) or "none"
        raise EpisodeFormatError(
            self.info_path,
            f"features/{IMAGE_PREFIX}{camera}",
            f"camera not in dataset (cameras present: {present})",
        )

    def frame_size(self, key: str) -> tuple[int, int]:
        """(H, W) of a video feature, from ``info.video.height/width`` or its (H, W, C) shape and names."""
        ft = self.features[key]
        info = ft.get("info") or {}
        if "video.height" in info and "video.width" in info:
            return int(info["video.height"]), int(info["video.width"])
        shape, names = list(ft.get("shape", [])), list(ft.get("names") or [])
        if len(shape) != 3:
            raise EpisodeFormatError(
                self.info_path, f"features/{key}/shape", f"expected 3 numbers, got {shape}"
            )
        if names[:1] == ["channels"]:  # (C, H, W)
            return int(shape[1]), int(shape[2])
        return int(shape[0]), int(shape[1])

    def data_stride(self, stride: int) -> int:
        """Rows per policy step: the policy runs at ``CONTROL_HZ / stride`` Hz (25 Hz for stride 2), so a
        50 fps dataset is downsampled by 2 and a 25 fps one by 1, with the same alignment rule."""
        policy_hz = CONTROL_HZ / stride
        ratio = self.fps / policy_hz
        if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
            raise EpisodeFormatError(
                self.info_path,
                "fps",
                f"{self.fps} fps is not a whole multiple of the policy rate "
                f"{policy_hz:g} Hz (task.stride={stride} of the {CONTROL_HZ} Hz control rate)",
            )
        return int(round(ratio))

    def _episodes(self) -> list[EpisodeRef]:
        video_keys = [k for k, ft in self.features.items() if ft.get("dtype") == "video"]
        if video_keys and not self.info.get("video_path"):
            raise EpisodeFormatError(self.info_path, "video_path", "missing key (the dataset has videos)")
        rows = self._v30_rows(video_keys) if self.version == "v3.0" else self._v21_rows()
        refs = []
        for row in sorted(rows, key=lambda r: r["episode_index"]):
            idx = int(row["episode_index"])
            fmt = {
                "episode_index": idx,
                "episode_chunk": idx // int(self.info.get("chunks_size", 1000)),
                "chunk_index": row.get("data/chunk_index"),
                "file_index": row.get("data/file_index"),
            }
            videos = {}
            for key in video_keys:
                v = {"video_key": key, **fmt}
                if self.version == "v3.0":
                    v.update(
                        chunk_index=row[f"videos/{key}/chunk_index"],
                        file_index=row[f"videos/{key}/file_index"],
                    )
                start = float(row.get(f"videos/{key}/from_timestamp", 0.0))
                videos[key] = (self.root / self.info["video_path"].format(**v), start)
            attrs = {"fps": self.fps, "task": (list(row.get("tasks") or []) or [None])[0]}
            for k, value in row.items():
                if k.startswith(EXTRA_PREFIX) and value is not None:
                    attrs[k[len(EXTRA_PREFIX) :]] = json.loads(value) if k.endswith("stages") else value
            data_file = self.root / self.info["data_path"].format(**fmt)
            refs.append(EpisodeRef(idx, int(row["length"]), data_file, videos, attrs))
        return refs

    def _v30_rows(self, video_keys: list[str]) -> list[dict[str, Any]]:
        files = sorted((self.root / "meta" / "episodes").glob("chunk-*/file-*.parquet"))
        if not files:
            raise EpisodeFormatError(self.root / "meta/episodes", "/", "no chunk-*/file-*.parquet files")
        needed = ["episode_index", "length", "data/chunk_index", "data/file_index"]
        for key in video_keys:
            needed += [f"videos/{key}/{c}" for c in ("chunk_index", "file_index", "from_timestamp")]
        rows: list[dict[str, Any]] = []
        for path in files:
            table = _read_parquet(path, needed)
            keep = [c for c in table.column_names if not c.startswith("stats/")]
            rows += table.select(keep).to_pylist()
        return rows

    def _v21_rows(self) -> list[dict[str, Any]]:
        path = self.root / "meta" / "episodes.jsonl"
        if not path.is_file():
            raise EpisodeFormatError(path, "/", "file does not exist")
        rows = []
        for n, line in enumerate(path.read_text().splitlines()):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as err:
                raise EpisodeFormatError(path, f"line {n + 1}", f"not valid JSON ({err})") from None
            for key in ("episode_index", "length"):
                if key not in row:
                    raise EpisodeFormatError(path, f"line {n + 1}", f"missing key {key!r}")
            rows.append(row)
        return rows

    # ---- rows ---------------------------------------------------------------------------------
    def read_lowdim(self, episodes: list[EpisodeRef], state_dim: int | None) -> list[dict[str, np.ndarray]]:
        """Per episode: ``qpos``, ``action`` (and ``qvel``/``effort`` when present), each ``(T, D)`` float32,
        checked against the episode's length, its frame_index order, the fps of its timestamps and
        ``state_dim`` (None: any). Each parquet file is read once."""
        optional = [k for k in (VELOCITY, EFFORT) if k in self.features]
        tables: dict[Path, Any] = {}
        out = []
        for ep in episodes:
            if ep.data_file not in tables:
                cols = ["episode_index", "frame_index", "timestamp", STATE, ACTION]
                tables[ep.data_file] = _read_parquet(ep.data_file, cols + optional)
            out.append(self._episode_rows(tables[ep.data_file], ep, state_dim, optional))
        return out

    def _episode_rows(self, table: Any, ep: EpisodeRef, state_dim: int | None, optional: list[str]) -> dict:
        import pyarrow.compute as pc

        path = ep.data_file
        rows = table.filter(pc.equal(table.column("episode_index"), ep.index))
        if rows.num_rows != ep.length:
            raise EpisodeFormatError(
                path,
                "episode_index",
                f"episode {ep.index}: {rows.num_rows} rows, its metadata says length {ep.length}",
            )
        frame_index = np.asarray(rows.column("frame_index").to_numpy(zero_copy_only=False), dtype=np.int64)
        order = np.argsort(frame_index, kind="stable")
        if not np.array_equal(frame_index[order], np.arange(ep.length)):
            raise EpisodeFormatError(path, "frame_index", f"episode {ep.index}: not 0..{ep.length - 1}")
        rows = rows.take(order)
        ts = np.asarray(rows.column("timestamp").to_numpy(zero_copy_only=False), dtype=np.float64)
        err = np.abs(ts - np.arange(ep.length) / self.fps)
        if err.size and err.max() > 1e-3:
            bad = int(np.argmax(err))
            raise EpisodeFormatError(
                path,
                "timestamp",
                f"episode {ep.index}: row {bad} is at {ts[bad]:.4f} s, "
                f"frame {bad} at {self.fps} fps is at {bad / self.fps:.4f} s",
            )
        data = {"qpos": column_matrix(rows, STATE, path), "action": column_matrix(rows, ACTION, path)}
        names = {VELOCITY: "qvel", EFFORT: "effort"}
        data |= {names[k]: column_matrix(rows, k, path) for k in optional}
        dim = data["qpos"].shape[1]
        if state_dim is not None and dim != state_dim:
            raise EpisodeFormatError(path, STATE, f"wrong state dimension: got {dim}, expected {state_dim}")
        for key, name in ((ACTION, "action"), (VELOCITY, "qvel"), (EFFORT, "effort")):
            if name in data and data[name].shape[1] != dim:
                got = data[name].shape[1]
                raise EpisodeFormatError(path, key, f"wrong dimension: got {got}, {STATE} has {dim}")
        return data
