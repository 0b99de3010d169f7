"""The tables and JSON files of a LeRobot v3.0 dataset, written with pyarrow (no lerobot, no pandas).

What lerobot 0.4 reads (docs/data.md): ``meta/info.json`` (features with dtype/shape/names, fps, path
templates, totals), ``meta/stats.json`` (min/max/mean/std/count and the 1/10/50/90/99 % quantiles per
feature; per channel ``(3, 1, 1)`` in [0, 1] for cameras), ``meta/tasks.parquet`` (task strings as the
pandas index, ``task_index``), ``meta/episodes/...parquet`` (one row per episode) and the frame rows.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.data.lerobot_format import EXTRA_PREFIX, INFO

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
ARM_JOINTS = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate", "gripper")
ALOHA_NAMES = [f"{side}_{j}" for side in ("left", "right") for j in ARM_JOINTS]  # the 14-d qpos layout
SCALARS = {
    "timestamp": "float32",
    "frame_index": "int64",
    "episode_index": "int64",
    "index": "int64",
    "task_index": "int64",
}
EXTRAS = {"source": "string", "seed": "int64", "success": "bool_", "stages": "string"}


class FeatureStats:
    """Accumulates one feature: vectors ``(n, D)`` / ``(n,)`` kept whole; images ``(n, H, W, 3) uint8``
    as per-channel running sums (scaled to [0, 1], as lerobot's image statistics are)."""

    def __init__(self) -> None:
        self.parts: list[np.ndarray] = []
        self.sums: np.ndarray | None = None  # (3, 4): sum, sum of squares, min, max per channel
        self.count = 0  # frames (images) seen
        self.pixels = 0  # pixels per channel seen

    def add(self, values: np.ndarray) -> None:
        self.parts.append(np.asarray(values, dtype=np.float64).reshape(len(values), -1))

    def add_images(self, frames: np.ndarray) -> None:
        x = frames.reshape(-1, 3).astype(np.float64) / 255.0
        block = np.stack([x.sum(0), (x * x).sum(0), x.min(0), x.max(0)], axis=1)
        if self.sums is None:
            self.sums = block
        else:
            self.sums[:, :2] += block[:, :2]
            self.sums[:, 2] = np.minimum(self.sums[:, 2], block[:, 2])
            self.sums[:, 3] = np.maximum(self.sums[:, 3], block[:, 3])
        self.count += len(frames)
        self.pixels += x.shape[0]

    def result(self) -> dict[str, list]:
        if self.sums is not None:  # images: (3, 1, 1) per statistic
            mean = self.sums[:, 0] / self.pixels
            std = np.sqrt(np.maximum(self.sums[:, 1] / self.pixels - mean**2, 0.0))
            stats = {"min": self.sums[:, 2], "max": self.sums[:, 3], "mean": mean, "std": std}
            out = {k: v.reshape(3, 1, 1).tolist() for k, v in stats.items()}
            return out | {"count": [self.count]}
        data = np.concatenate(self.parts)
        out = {"min": data.min(0), "max": data.max(0), "mean": data.mean(0), "std": data.std(0)}
        out |= {f"q{int(round(q * 100)):02d}": np.quantile(data, q, axis=0) for q in QUANTILES}
        return {k: v.tolist() for k, v in out.items()} | {"count": [int(data.shape[0])]}


def _vector_feature(dim: int) -> dict[str, Any]:
    names = ALOHA_NAMES if dim == len(ALOHA_NAMES) else [f"joint_{i}" for i in range(dim)]
    return {"dtype": "float32", "shape": [dim], "names": list(names)}


def _write_parquet(table: Any, path: Path) -> None:
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path, compression="snappy")


def _frame_table(columns: dict[str, list[np.ndarray]]) -> Any:
    import pyarrow as pa

    arrays, names = [], []
    for key, parts in columns.items():
        data = np.concatenate(parts)
        if key in SCALARS:
            arrays.append(pa.array(data.astype(SCALARS[key])))
        else:  # (T, D) float32 -> fixed_size_list<float32>[D], as lerobot's writer stores vectors
            flat = pa.array(data.astype(np.float32).reshape(-1))
            arrays.append(pa.FixedSizeListArray.from_arrays(flat, data.shape[1]))
        names.append(key)
    return pa.Table.from_arrays(arrays, names=names)


def _episodes_table(episodes: list[dict[str, Any]]) -> Any:
    import pyarrow as pa

    columns: dict[str, Any] = {}
    for key in episodes[0]:
        values = [ep[key] for ep in episodes]
        if key == "tasks":
            columns[key] = pa.array(values, type=pa.list_(pa.string()))
        elif key.startswith(EXTRA_PREFIX):
            columns[key] = pa.array(values, type=getattr(pa, EXTRAS[key[len(EXTRA_PREFIX) :]])())
        elif key.endswith("_timestamp"):
            columns[key] = pa.array(values, type=pa.float64())
        else:
            columns[key] = pa.array(values, type=pa.int64())
    return pa.table(columns)


def _tasks_table(tasks: list[str]) -> Any:
    """``task_index`` with the task strings as the (unnamed) pandas index, as ``DataFrame.to_parquet``."""
    import pyarrow as pa

    pandas_meta = {
        "index_columns": ["__index_level_0__"],
        "column_indexes": [
            {
                "name": None,
                "field_name": None,
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": {"encoding": "UTF-8"},
            }
        ],
        "columns": [
            {
                "name": "task_index",
                "field_name": "task_index",
                "pandas_type": "int64",
                "numpy_type": "int64",
                "metadata": None,
            },
            {
                "name": None,
                "field_name": "__index_level_0__",
                "pandas_type": "unicode",
                "numpy_type": "object",
                "metadata": None,
            },
        ],
        "creator": {"library": "pyarrow", "version": pa.__version__},
        "pandas_version": "2.2.0",
    }
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "__index_level_0__": tasks})
    return table.replace_schema_metadata({"pandas": json.dumps(pandas_meta)})


def write_meta(
    root: Path,
    fps: int,
    columns: dict[str, list[np.ndarray]],
    stats: dict[str, FeatureStats],
    episodes: list[dict[str, Any]],
    tasks: list[str],
    video_infos: dict[str, dict[str, Any]],
    frame_size: tuple[int, int],
    data_path: str,
    video_path: str,
) -> None:
    """Every file but the videos: frame rows, episode rows, tasks, stats and info.json (written last)."""
    _write_parquet(_frame_table(columns), root / data_path.format(chunk_index=0, file_index=0))
    _write_parquet(_episodes_table(episodes), root / "meta/episodes/chunk-000/file-000.parquet")
    _write_parquet(_tasks_table(tasks), root / "meta/tasks.parquet")
    features: dict[str, Any] = {}
    for key, info in video_infos.items():
        shape = [int(frame_size[0]), int(frame_size[1]), 3]
        features[key] = {
            "dtype": "video",
            "shape": shape,
            "names": ["height", "width", "channels"],
            "info": info,
        }
    for key, parts in columns.items():
        if key in SCALARS:
            features[key] = {"dtype": SCALARS[key], "shape": [1], "names": None}
        else:
            features[key] = _vector_feature(int(parts[0].shape[1]))
    total = int(sum(ep["length"] for ep in episodes))
    info = {
        "codebase_version": "v3.0",
        "robot_type": "aloha",
        "total_episodes": len(episodes),
        "total_frames": total,
        "total_tasks": len(tasks),
        "chunks_size": 1000,
        "data_files_size_in_mb": 100,
        "video_files_size_in_mb": 200,
        "fps": int(fps),
        "splits": {"train": f"0:{len(episodes)}"},
        "data_path": data_path,
        "video_path": video_path if video_infos else None,
        "features": features,
    }
    (root / "meta/stats.json").write_text(json.dumps({k: s.result() for k, s in stats.items()}, indent=2))
    (root / INFO).write_text(json.dumps(info, indent=4))
