"""Reading the accepted layouts, writing (atomically) and round-tripping episodes."""

from __future__ import annotations

import json

import cv2
import h5py
import numpy as np
import pytest

from act_iace.data import episode as episode_mod
from act_iace.data.episode import EpisodeReader, list_episodes, read_episode, write_episode
from act_iace.data.errors import EpisodeFormatError


@pytest.mark.parametrize("layout", ["act_sim", "real_aloha", "compressed", "compressed_nolen"])
def test_layouts_written_by_plain_h5py_load(tmp_path, files, layout):
    path = files.LAYOUTS[layout](tmp_path / "episode_0.hdf5", seed=3)
    ep = read_episode(path)
    expected = files.lowdim(3)
    assert ep.length == files.T
    assert ep.qpos.dtype == np.float32 and ep.qpos.shape == (files.T, files.D)
    np.testing.assert_allclose(ep.qpos, expected["qpos"], rtol=1e-6)
    np.testing.assert_allclose(ep.action, expected["action"], rtol=1e-6)
    cams = ["top"] if layout == "act_sim" else sorted(files.REAL_CAMS)
    assert ep.cameras == cams
    first = ep.images[cams[0]]
    assert first.shape == (files.T, files.H, files.W, 3) and first.dtype == np.uint8
    offset = 0 if layout == "act_sim" else files.REAL_CAMS.index(cams[0])
    reference = files.frames(3 + offset).astype(int)
    tolerance = 0 if layout in ("act_sim", "real_aloha") else 6  # JPEG quality 50 on smooth ramps
    assert np.abs(first.astype(int) - reference).mean() <= tolerance
    assert ep.compressed == layout.startswith("compressed")
    assert (ep.effort is None) == (layout == "act_sim")
    assert ep.sim == (layout == "act_sim")


def test_camera_selection_order_and_resize(tmp_path, files):
    path = files.real_aloha(tmp_path / "episode_0.hdf5")
    ep = read_episode(path, cameras=["cam_right_wrist", "cam_high"], image_size=(12, 16))
    assert ep.cameras == ["cam_right_wrist", "cam_high"]
    assert ep.images["cam_high"].shape == (files.T, 12, 16, 3)
    expected = cv2.resize(files.frames(0)[5], (16, 12), interpolation=cv2.INTER_AREA)
    np.testing.assert_array_equal(ep.images["cam_high"][5], expected)


@pytest.mark.parametrize("compress", [False, True])
def test_write_read_roundtrip(tmp_path, files, compress):
    data = files.lowdim(1)
    imgs = {"cam_high": files.frames(1), "cam_left_wrist": files.frames(2)}
    stages = {"grasp": True, "lift": False}
    given = {"grasp": np.True_, "lift": np.bool_(False)}  # numpy scalars, as a recorder may hold them
    attrs = {"fps": 50, "task": "lift_board", "seed": 7, "success": np.False_, "stages": given}
    path = write_episode(tmp_path / "episode_4.hdf5", **data, images=imgs, compress=compress, attrs=attrs)
    assert path.exists() and not list(tmp_path.glob("*.tmp"))
    ep = read_episode(path)
    np.testing.assert_array_equal(ep.qpos, data["qpos"])
    np.testing.assert_array_equal(ep.action, data["action"])
    assert (ep.fps, ep.attrs["task"], ep.attrs["seed"], ep.success, ep.stages) == (
        50,
        "lift_board",
        7,
        False,
        stages,
    )
    assert ep.compressed is compress and ep.sim is True
    for cam, ref in imgs.items():
        err = np.abs(ep.images[cam].astype(int) - ref.astype(int))
        assert err.max() == 0 if not compress else err.mean() < 3
    with h5py.File(path) as f:  # what the ALOHA tools see
        assert isinstance(f.attrs["stages"], str) and json.loads(f.attrs["stages"]) == stages
        if compress:
            assert f["/observations/images/cam_high"].ndim == 2
            assert f["/compress_len"].shape == (2, files.T)
            row = f["/observations/images/cam_high"][3]  # act-plus-plus decodes the padded row as is
            decoded = cv2.imdecode(row, 1)
            assert np.abs(decoded.astype(int) - imgs["cam_high"][3].astype(int)).mean() < 3
            assert f["/compress_len"][0, 3] <= row.size and row[f["/compress_len"][0, 3] :].sum() == 0
        else:
            assert f["/observations/images/cam_high"].shape == (files.T, files.H, files.W, 3)


def test_write_is_atomic_on_failure(tmp_path, files, monkeypatch):
    data = files.lowdim(0)
    path = write_episode(tmp_path / "episode_0.hdf5", **data, images={"top": files.frames(0)})
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise RuntimeError("disk full")

    monkeypatch.setattr(episode_mod.jpeg, "encode_frames", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        write_episode(path, **data, images={"top": files.frames(5)}, compress=True)
    assert path.read_bytes() == before  # the old file is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["episode_0.hdf5"]  # no temp file left


def test_write_refuses_bad_arrays(tmp_path, files):
    data = files.lowdim(0)
    with pytest.raises(EpisodeFormatError, match=r"episode_0.hdf5: /action: length mismatch"):
        write_episode(tmp_path / "episode_0.hdf5", **(data | {"action": data["action"][:-1]}), images={})
    with pytest.raises(EpisodeFormatError, match=r"/observations/images/top: expected \(T, H, W, 3\) uint8"):
        write_episode(tmp_path / "episode_0.hdf5", **data, images={"top": files.frames(0).astype(np.float32)})
    assert not list(tmp_path.iterdir())


def test_list_episodes_numeric_order(tmp_path, files):
    for i in (10, 2, 1):
        files.act_sim(tmp_path / f"episode_{i}.hdf5")
    (tmp_path / "episode_3.hdf5.tmp").write_bytes(b"partial")
    (tmp_path / "notes.txt").write_text("x")
    assert [p.name for p in list_episodes(tmp_path)] == [
        "episode_1.hdf5",
        "episode_2.hdf5",
        "episode_10.hdf5",
    ]


def test_reader_reads_selected_frames(tmp_path, files):
    path = files.compressed(tmp_path / "episode_0.hdf5")
    with EpisodeReader(path, cameras=["cam_low"]) as ep:
        assert ep.image_shape("cam_low") == (files.H, files.W, 3)
        got = ep.frames("cam_low", [1, 4, 11])
    full = read_episode(path, cameras=["cam_low"]).images["cam_low"]
    np.testing.assert_array_equal(got, full[[1, 4, 11]])
