"""Every malformed case is refused with one line naming the file, the key and the problem."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from act_iace.data.episode import read_episode
from act_iace.data.errors import EpisodeFormatError


def _replace(f: h5py.File, key: str, data: np.ndarray) -> None:
    del f[key]
    f.create_dataset(key, data=data)


def _bad_jpeg(f: h5py.File) -> None:
    ds = f["/observations/images/cam_low"]
    row = ds[5]
    row[:] = 0
    row[:20] = np.arange(20)  # garbage, not a JPEG stream
    ds[5] = row


# name -> (layout, mutation, key in message, problem in message)
CASES = {
    "missing_qpos": (
        "real_aloha",
        lambda f: f.__delitem__("/observations/qpos"),
        "/observations/qpos",
        "missing key",
    ),
    "missing_qvel": (
        "act_sim",
        lambda f: f.__delitem__("/observations/qvel"),
        "/observations/qvel",
        "missing key",
    ),
    "missing_action": ("act_sim", lambda f: f.__delitem__("/action"), "/action", "missing key"),
    "missing_images": (
        "act_sim",
        lambda f: f.__delitem__("/observations/images"),
        "/observations/images",
        "missing key",
    ),
    "qpos_1d": (
        "act_sim",
        lambda f: _replace(f, "/observations/qpos", np.zeros(12)),
        "/observations/qpos",
        "shape mismatch: expected (T, D), got (12,)",
    ),
    "image_no_channels": (
        "act_sim",
        lambda f: _replace(f, "/observations/images/top", np.zeros((12, 24, 32), np.uint8)),
        "/observations/images/top",
        "shape mismatch: expected (T, H, W, 3) or (T, L) JPEG rows, got (12, 24, 32)",
    ),
    "image_rgba": (
        "act_sim",
        lambda f: _replace(f, "/observations/images/top", np.zeros((12, 24, 32, 4), np.uint8)),
        "/observations/images/top",
        "shape mismatch: expected (T, H, W, 3), got (12, 24, 32, 4)",
    ),
    "compressed_image_4d": (
        "compressed",
        lambda f: _replace(f, "/observations/images/cam_high", np.zeros((12, 24, 32, 3), np.uint8)),
        "/observations/images/cam_high",
        "attrs compress=True needs (T, L) JPEG rows",
    ),
    "image_1d": (
        "real_aloha",
        lambda f: _replace(f, "/observations/images/cam_low", np.zeros(12, np.uint8)),
        "/observations/images/cam_low",
        "shape mismatch: expected (T, H, W, 3) or (T, L) JPEG rows, got (12,)",
    ),
    "rows_without_compress_attr": (
        "compressed",
        lambda f: f.attrs.__delitem__("compress"),
        "/observations/images/cam_high",
        "(2-D rows look like JPEG data: attrs['compress'] missing?)",
    ),
    "image_float": (
        "act_sim",
        lambda f: _replace(f, "/observations/images/top", np.zeros((12, 24, 32, 3), np.float32)),
        "/observations/images/top",
        "expected uint8 images, got dtype float32",
    ),
    "action_length": (
        "real_aloha",
        lambda f: _replace(f, "/action", np.zeros((11, 14), np.float32)),
        "/action",
        "length mismatch: 11 rows, /observations/qpos has 12",
    ),
    "effort_length": (
        "real_aloha",
        lambda f: _replace(f, "/observations/effort", np.zeros((13, 14), np.float32)),
        "/observations/effort",
        "length mismatch: 13 rows",
    ),
    "image_length": (
        "act_sim",
        lambda f: _replace(f, "/observations/images/top", np.zeros((10, 24, 32, 3), np.uint8)),
        "/observations/images/top",
        "length mismatch: 10 frames, /observations/qpos has 12",
    ),
    "state_dim": (
        "act_sim",
        lambda f: _replace(f, "/observations/qpos", np.zeros((12, 10), np.float32)),
        "/observations/qpos",
        "wrong state dimension: got 10, expected 14",
    ),
    "action_dim": (
        "act_sim",
        lambda f: _replace(f, "/action", np.zeros((12, 16), np.float32)),
        "/action",
        "wrong state dimension: got 16, expected 14",
    ),
    "nan_qpos": (
        "act_sim",
        lambda f: f["/observations/qpos"].__setitem__((4, 2), np.nan),
        "/observations/qpos",
        "1 non-finite values (NaN/inf), first at row 4",
    ),
    "inf_action": (
        "compressed",
        lambda f: f["/action"].__setitem__((7, slice(0, 2)), np.inf),
        "/action",
        "2 non-finite values (NaN/inf), first at row 7",
    ),
    "bad_jpeg": ("compressed", _bad_jpeg, "/observations/images/cam_low", "frame 5 does not decode as JPEG"),
    "compress_len_shape": (
        "compressed",
        lambda f: _replace(f, "/compress_len", np.zeros((4, 11), np.float32)),
        "/compress_len",
        "does not match (n_cams, T) = (4, 12)",
    ),
    "stages_json": (
        "act_sim",
        lambda f: f.attrs.__setitem__("stages", "{grasp: yes"),
        "attrs/stages",
        "not valid JSON",
    ),
    "empty": (
        "act_sim",
        lambda f: [_replace(f, k, np.zeros((0, 14), np.float32)) for k in ("/observations/qpos",)],
        "/observations/qpos",
        "episode has 0 timesteps",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_malformed_episode_message(tmp_path, files, case):
    layout, mutate, key, problem = CASES[case]
    path = files.LAYOUTS[layout](tmp_path / "episode_3.hdf5")
    with h5py.File(path, "r+") as f:
        mutate(f)
    with pytest.raises(EpisodeFormatError) as info:
        read_episode(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {key}: "), message
    assert problem in message, message
    assert (info.value.file, info.value.key) == (str(path), key)


def test_camera_absent_lists_present(tmp_path, files):
    path = files.act_sim(tmp_path / "episode_0.hdf5")
    with pytest.raises(EpisodeFormatError) as info:
        read_episode(path, cameras=["top", "cam_high"])
    assert (
        str(info.value) == f"{path}: /observations/images/cam_high: camera not in file (cameras present: top)"
    )


def test_truncated_file(tmp_path, files):
    path = files.real_aloha(tmp_path / "episode_0.hdf5")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(EpisodeFormatError) as info:
        read_episode(path)
    assert str(info.value).startswith(f"{path}: /: truncated or not an HDF5 file")


def test_not_hdf5(tmp_path):
    path = tmp_path / "episode_0.hdf5"
    path.write_text("this is not an HDF5 file\n")
    with pytest.raises(EpisodeFormatError, match=r"episode_0.hdf5: /: truncated or not an HDF5 file"):
        read_episode(path)


def test_missing_file(tmp_path):
    with pytest.raises(EpisodeFormatError, match=r"episode_9.hdf5: /: file does not exist"):
        read_episode(tmp_path / "episode_9.hdf5")


def test_state_dim_none_accepts_other_dims(tmp_path, files):
    path = files.act_sim(tmp_path / "episode_0.hdf5")
    with h5py.File(path, "r+") as f:
        for key in ("/observations/qpos", "/observations/qvel", "/action"):
            _replace(f, key, np.zeros((12, 16), np.float32))
    assert read_episode(path, state_dim=None).qpos.shape == (12, 16)
    assert read_episode(path, state_dim=16).action.shape == (12, 16)
