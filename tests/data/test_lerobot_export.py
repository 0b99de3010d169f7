"""`python -m act_iace.data export-lerobot`: what it writes, its refusals, and that it is atomic.

Real files: HDF5 fixtures in, parquet tables and mp4 videos (PyAV) out. Whether lerobot loads them is
test_lerobot_interop.py's question (marker `lerobot`); here the files are read with pyarrow and PyAV.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from act_iace.data.episode import read_episode, write_episode
from act_iace.data.errors import EpisodeFormatError
from act_iace.data.lerobot_export import export_lerobot
from act_iace.data.lerobot_format import LeRobotSource
from act_iace.data.video_io import iter_frames

CLI = [sys.executable, "-m", "act_iace.data", "export-lerobot"]


def _recorded(tmp_path: Path, files, n: int = 3, length: int = 12) -> Path:
    """Episodes as this project's recorder writes them: attrs fps, task, seed, success, stages."""
    d = tmp_path / "transfer_cube"
    for i in range(n):
        low = files.lowdim(i, length)
        images = {"cam_high": files.frames(i, length), "cam_left_wrist": files.frames(i + 7, length)}
        attrs = {"fps": 50, "task": "transfer_cube", "seed": i, "success": i != 1, "stages": {"lift": i != 1}}
        write_episode(d / f"episode_{i}.hdf5", **low, images=images, attrs=attrs)
    return d


def test_layout_info_and_rows(tmp_path: Path, files):
    src = _recorded(tmp_path, files)
    summary = export_lerobot(src, tmp_path / "out", stride=2, image_size=(12, 16))
    root = Path(summary["path"])
    assert summary | {"path": None} == {
        "episodes": 3, "frames": 18, "fps": 25, "cameras": ["cam_high", "cam_left_wrist"],
        "tasks": ["transfer_cube"], "frame_size": [12, 16], "vcodec": "libsvtav1", "path": None,
    }  # fmt: skip
    info = json.loads((root / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 25 and info["total_frames"] == 18
    cam = info["features"]["observation.images.cam_high"]
    assert cam["dtype"] == "video" and cam["shape"] == [12, 16, 3] and cam["info"]["video.codec"] == "av1"
    assert info["features"]["observation.state"]["names"][6] == "left_gripper"
    rows = pq.read_table(root / "data/chunk-000/file-000.parquet")
    assert rows.column("index").to_pylist() == list(range(18))
    assert rows.column("frame_index").to_pylist() == list(range(6)) * 3
    ep1 = read_episode(src / "episode_1.hdf5")
    state = np.asarray(rows.column("observation.state").to_pylist(), dtype=np.float32)[6:12]
    action = np.asarray(rows.column("action").to_pylist(), dtype=np.float32)[6:12]
    np.testing.assert_array_equal(state, ep1.qpos[0::2][:6])
    np.testing.assert_array_equal(action, ep1.action[1::2][:6])  # observation t pairs with action t + 1
    np.testing.assert_allclose(rows.column("timestamp").to_pylist()[6:12], np.arange(6) / 25, atol=1e-6)
    episodes = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [e["videos/observation.images.cam_high/from_timestamp"] for e in episodes] == [0.0, 0.24, 0.48]
    assert [e["act_iace/seed"] for e in episodes] == [0, 1, 2]
    assert [e["act_iace/success"] for e in episodes] == [True, False, True]
    assert LeRobotSource(root).episodes[1].attrs == {
        "fps": 25, "task": "transfer_cube", "source": "episode_1.hdf5", "seed": 1, "success": False,
        "stages": {"lift": False},
    }  # fmt: skip
    video = root / "videos/observation.images.cam_left_wrist/chunk-000/file-000.mp4"
    times = [t for t, _ in iter_frames(video, "k")]
    np.testing.assert_allclose(times, np.arange(18) / 25, atol=1e-6)


def test_stats_are_those_of_the_rows(tmp_path: Path, files):
    root = Path(export_lerobot(_recorded(tmp_path, files), tmp_path / "out")["path"])
    stats = json.loads((root / "meta/stats.json").read_text())
    rows = pq.read_table(root / "data/chunk-000/file-000.parquet")
    action = np.asarray(rows.column("action").to_pylist())
    np.testing.assert_allclose(stats["action"]["mean"], action.mean(0), rtol=1e-6)
    np.testing.assert_allclose(stats["action"]["q50"], np.quantile(action, 0.5, axis=0), rtol=1e-6)
    assert stats["action"]["count"] == [36]
    frames = np.concatenate([files.frames(i, 12) for i in range(3)]) / 255.0
    img = stats["observation.images.cam_high"]
    assert np.asarray(img["mean"]).shape == (3, 1, 1)
    np.testing.assert_allclose(np.asarray(img["mean"]).ravel(), frames.mean((0, 1, 2)), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(img["max"]).ravel(), frames.max((0, 1, 2)), rtol=1e-6)


def test_cli_ok_and_refusals(tmp_path: Path, files):
    src, out = _recorded(tmp_path, files, n=2), tmp_path / "out"
    run = subprocess.run([*CLI, str(src), str(out), "--vcodec", "h264"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"ok: {out}: LeRobot v3.0, 2 episode(s), 24 frames at 50 fps")
    again = subprocess.run([*CLI, str(src), str(out)], capture_output=True, text=True)
    assert (
        again.returncode == 2
        and again.stderr.strip() == f"{out}: /: exists already; pass --force to replace it"
    )
    bad = subprocess.run(
        [*CLI, str(tmp_path / "nothing"), str(tmp_path / "o2")], capture_output=True, text=True
    )
    assert (
        bad.returncode == 2 and "not a directory" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    )


def test_bad_episode_leaves_nothing(tmp_path: Path, files):
    src = _recorded(tmp_path, files)
    low = files.lowdim(9, 12)
    low["qpos"][5, 2] = np.nan
    write_episode(
        src / "episode_3.hdf5", **low, images={"cam_high": files.frames(0), "cam_left_wrist": files.frames(1)}
    )
    with pytest.raises(EpisodeFormatError, match=r"episode_3\.hdf5: /observations/qpos: 1 non-finite values"):
        export_lerobot(src, tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["transfer_cube"]


def test_killed_export_leaves_no_dataset_and_force_replaces(tmp_path: Path, files):
    src, out = _recorded(tmp_path, files, n=2), tmp_path / "out"
    env = dict(os.environ, ACT_IACE_KILL_AT="lerobot_export")
    killed = subprocess.run([*CLI, str(src), str(out)], env=env, capture_output=True, text=True)
    assert killed.returncode == -9
    assert not out.exists()
    leftovers = [p.name for p in tmp_path.glob(".out.tmp*")]
    assert (
        len(leftovers) == 1 and (tmp_path / leftovers[0] / "meta/info.json").is_file()
    )  # complete, not renamed
    export_lerobot(src, out)
    assert list(tmp_path.glob(".out.tmp*")) == []  # the dead export's directory is removed
    first = (out / "meta/info.json").read_text()
    export_lerobot(src, out, force=True, stride=2)
    assert json.loads((out / "meta/info.json").read_text())["fps"] == 25 != json.loads(first)["fps"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "transfer_cube"]
