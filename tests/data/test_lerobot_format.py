"""Reading LeRobot datasets (v3.0, v2.1) as a data source: real parquet files and real mp4 videos.

The datasets are written by this project's exporter (`export-lerobot`) from HDF5 fixtures, then read
back through `build_datasets`, and compared with what the same HDF5 files give. That lerobot itself
writes and reads these files is checked in test_lerobot_interop.py (marker `lerobot`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from act_iace.data.dataset import build_datasets
from act_iace.data.errors import EpisodeFormatError
from act_iace.data.lerobot_export import export_lerobot
from act_iace.data.lerobot_format import LeRobotSource, is_lerobot_root
from act_iace.data.video_io import VideoWriter, iter_frames

CAMS = ["cam_high", "cam_left_wrist"]
SIZE = (24, 32)
TOL = 4.0  # mean |difference| of decoded video frames against the HDF5 frames, in uint8 levels (crf 18)


def _build(root: Path, cameras=CAMS, stride: int = 2, val_fraction: float = 0.4, **kw):
    return build_datasets(root, cameras, SIZE, 4, stride=stride, val_fraction=val_fraction, **kw)


@pytest.fixture
def exported(episode_dir: Path, tmp_path: Path) -> Path:
    return Path(export_lerobot(episode_dir, tmp_path / "lerobot", crf=18)["path"])


def test_lerobot_root_reads_like_its_hdf5_source(episode_dir: Path, exported: Path):
    assert is_lerobot_root(exported) and not is_lerobot_root(episode_dir)
    ours, theirs = _build(episode_dir).cache, _build(exported).cache
    assert theirs.n_episodes == 5 and theirs.n_frames == ours.n_frames == 6 + 6 + 6 + 7 + 6
    np.testing.assert_array_equal(theirs.offsets, ours.offsets)
    np.testing.assert_array_equal(theirs.qpos, ours.qpos)
    np.testing.assert_array_equal(theirs.action, ours.action)  # the same 50 -> 25 Hz alignment
    diff = np.abs(theirs.images.astype(np.int16) - ours.images.astype(np.int16))
    assert diff.mean() < TOL, diff.mean()
    # frame t of the fixtures is 15 levels brighter than frame t - 1: a one-frame shift would show
    shifted = np.abs(theirs.images[1:].astype(np.int16) - ours.images[:-1].astype(np.int16)).mean()
    assert shifted > 3 * TOL
    assert theirs.source_size == SIZE and theirs.jpeg_quality is None and theirs.stride == 2
    assert [p.name for p in theirs.paths] == [f"episode_{i:06d}" for i in range(5)]


def test_split_and_norm_stats_match(episode_dir: Path, exported: Path):
    a, b = _build(episode_dir), _build(exported)
    assert a.split.train == b.split.train and a.split.val == b.split.val
    np.testing.assert_allclose(a.norm_stats.qpos_mean, b.norm_stats.qpos_mean, rtol=1e-6)
    assert len(b.train) == len(a.train) and len(b.val) == len(a.val)


def test_fps_sets_the_stride(episode_dir: Path, tmp_path: Path):
    """A 25 fps dataset (exported with stride 2) is read at stride 1 for a 25 Hz policy: same samples."""
    root = Path(export_lerobot(episode_dir, tmp_path / "lr25", stride=2, crf=18)["path"])
    assert LeRobotSource(root).fps == 25
    ours, theirs = _build(episode_dir, stride=2).cache, _build(root, stride=2).cache
    assert theirs.stride == 1
    np.testing.assert_array_equal(theirs.qpos, ours.qpos)
    np.testing.assert_array_equal(theirs.action, ours.action)


def test_fps_not_a_multiple_of_the_policy_rate(exported: Path):
    info = json.loads((exported / "meta/info.json").read_text())
    info["fps"] = 30
    (exported / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(EpisodeFormatError, match=r"info\.json: fps: 30 fps is not a whole multiple") as e:
        _build(exported)
    assert "\n" not in str(e.value)


def test_camera_alias_top_is_cam_high(tmp_path: Path, files):
    src = tmp_path / "sim"
    src.mkdir()
    for i in range(2):
        files.act_sim(src / f"episode_{i}.hdf5", seed=i)
    root = Path(export_lerobot(src, tmp_path / "lr", crf=18)["path"])
    assert "observation.images.top" in LeRobotSource(root).features
    cache = _build(root, cameras=["cam_high"], val_fraction=0.5).cache
    hdf5 = _build(src, cameras=["top"], val_fraction=0.5).cache
    assert np.abs(cache.images.astype(np.int16) - hdf5.images).mean() < TOL
    with pytest.raises(
        EpisodeFormatError,
        match=r"observation\.images\.cam_low: camera not in dataset \(cameras present: top\)",
    ):
        _build(root, cameras=["cam_low"], val_fraction=0.5)


def _rewrite_data(root: Path, edit) -> Path:
    path = root / "data/chunk-000/file-000.parquet"
    table = pq.read_table(path)
    pq.write_table(edit(table), path)
    return path


def _set_row(table, key: str, row: int, value: float):
    data = np.asarray(table.column(key).combine_chunks().flatten()).reshape(table.num_rows, -1).copy()
    data[row, 3] = value
    arr = pa.FixedSizeListArray.from_arrays(pa.array(data.reshape(-1)), data.shape[1])
    return table.set_column(table.column_names.index(key), key, arr)


@pytest.mark.parametrize(
    "edit, key, problem",
    [
        (lambda t: _set_row(t, "observation.state", 4, np.nan), "observation.state", "1 non-finite values"),
        (lambda t: _set_row(t, "action", 2, np.inf), "action", "1 non-finite values"),
        (lambda t: t.slice(1), "episode_index", "episode 0: 11 rows, its metadata says length 12"),
        (lambda t: t.drop_columns(["action"]), "action", "missing column"),
    ],
)
def test_bad_rows_are_one_line_errors(exported: Path, edit, key, problem):
    path = _rewrite_data(exported, edit)
    with pytest.raises(EpisodeFormatError) as e:
        _build(exported)
    assert str(e.value).startswith(f"{path}: {key}: ") and problem in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


def test_wrong_state_dim(exported: Path):
    with pytest.raises(
        EpisodeFormatError, match=r"observation\.state: wrong state dimension: got 14, expected 7"
    ):
        _build(exported, state_dim=7)


def test_truncated_parquet(exported: Path):
    path = exported / "data/chunk-000/file-000.parquet"
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(EpisodeFormatError, match=r"file-000\.parquet: /: truncated or not a parquet file"):
        _build(exported)


def test_video_that_does_not_decode(exported: Path):
    video = exported / "videos/observation.images.cam_high/chunk-000/file-000.mp4"
    video.write_bytes(b"\x00" * 64 + video.read_bytes()[64:200])
    with pytest.raises(EpisodeFormatError) as e:
        _build(exported)
    assert str(e.value).startswith(f"{video}: observation.images.cam_high: ")
    assert "does not decode as video" in str(e.value) and "\n" not in str(e.value)


def test_video_shorter_than_its_rows(exported: Path, episode_dir: Path):
    """Re-encode cam_high without the last episode's frames: the missing frames are named."""
    video = exported / "videos/observation.images.cam_high/chunk-000/file-000.mp4"
    frames = [f.to_ndarray(format="rgb24") for _, f in iter_frames(video, "k")]
    with VideoWriter(video, 50, *SIZE) as w:
        for frame in frames[:-12]:
            w.add(frame)
    with pytest.raises(EpisodeFormatError, match=r"cam_high: episode 4: 6 kept frame\(s\) not in the video"):
        _build(exported)


def test_missing_and_bad_metadata(exported: Path):
    info_path = exported / "meta/info.json"
    info = json.loads(info_path.read_text())
    info_path.write_text(json.dumps({**info, "codebase_version": "v1.6"}))
    with pytest.raises(
        EpisodeFormatError, match=r"info\.json: codebase_version: 'v1.6' is not one of v2.1, v3.0"
    ):
        _build(exported)
    info_path.write_text("{not json")
    with pytest.raises(EpisodeFormatError, match=r"info\.json: /: not readable JSON"):
        _build(exported)
    info_path.write_text(json.dumps(info))
    (exported / "videos/observation.images.cam_left_wrist/chunk-000/file-000.mp4").unlink()
    with pytest.raises(
        EpisodeFormatError,
        match=r"file-000\.mp4: observation\.images\.cam_left_wrist: video file does not exist",
    ):
        _build(exported)


def _to_v21(root: Path, out: Path) -> Path:
    """The same dataset in the v2.1 layout: one parquet and one mp4 per episode, meta/episodes.jsonl."""
    src = LeRobotSource(root)
    data = pq.read_table(root / "data/chunk-000/file-000.parquet")
    (out / "meta").mkdir(parents=True)
    info = dict(src.info, codebase_version="v2.1", chunks_size=1000)
    info["data_path"] = "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet"
    info["video_path"] = "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4"
    (out / "meta/info.json").write_text(json.dumps(info))
    lines = []
    for ep in src.episodes:
        rows = data.filter(pa.compute.equal(data.column("episode_index"), ep.index))
        path = out / info["data_path"].format(episode_chunk=0, episode_index=ep.index)
        path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(rows, path)
        for key, (video, start) in ep.videos.items():
            target = out / info["video_path"].format(episode_chunk=0, video_key=key, episode_index=ep.index)
            with VideoWriter(target, src.fps, *SIZE, crf=18) as w:
                for t, frame in iter_frames(video, key):
                    if start - 1e-6 <= t < start + ep.length / src.fps - 1e-6:
                        w.add(frame.to_ndarray(format="rgb24"))
        lines.append(json.dumps({"episode_index": ep.index, "tasks": ["t"], "length": ep.length}))
    (out / "meta/episodes.jsonl").write_text("\n".join(lines) + "\n")
    return out


def test_v21_layout_reads_the_same(exported: Path, tmp_path: Path):
    v21 = _to_v21(exported, tmp_path / "v21")
    assert LeRobotSource(v21).version == "v2.1"
    a, b = _build(exported).cache, _build(v21).cache
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.action, b.action)
    assert np.abs(a.images.astype(np.int16) - b.images).mean() < TOL
    shutil.rmtree(v21 / "videos/chunk-000/observation.images.cam_high")
    with pytest.raises(
        EpisodeFormatError,
        match=r"episode_000000\.mp4: observation\.images\.cam_high: video file does not exist",
    ):
        _build(v21)
