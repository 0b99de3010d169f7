"""Episode files in each accepted layout, written with plain h5py the way the original tools write them."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

T, H, W, D = 12, 24, 32, 14
REAL_CAMS = ("cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist")


def lowdim(seed: int, length: int = T, dtype: type = np.float32) -> dict[str, np.ndarray]:
    """Deterministic qpos/qvel/action; action[t] = t + 0.01 * joint so alignment is checkable."""
    rng = np.random.default_rng(seed)
    action = (np.arange(length)[:, None] + 0.01 * np.arange(D)[None, :]).astype(dtype)
    return {
        "qpos": rng.normal(size=(length, D)).astype(dtype),
        "qvel": rng.normal(size=(length, D)).astype(dtype),
        "action": action,
    }


def frames(seed: int, length: int = T, height: int = H, width: int = W) -> np.ndarray:
    """Smooth (JPEG-friendly) frames, a brightness ramp per frame: frame t is recognisable after decoding."""
    y = np.linspace(0, 1, height)[:, None, None]
    x = np.linspace(0, 1, width)[None, :, None]
    out = np.empty((length, height, width, 3), dtype=np.uint8)
    for t in range(length):
        base = 10 + 15 * t + seed
        out[t] = np.clip(base + 40 * y + 40 * x + np.array([0, 20, 40]), 0, 255).astype(np.uint8)
    return out


def write_act_sim(path: Path, seed: int = 0, length: int = T) -> Path:
    """ACT's record_sim_episodes.py layout: attrs sim, camera `top`, float64 state, no compress attr."""
    data = lowdim(seed, length, np.float64)
    with h5py.File(path, "w") as root:
        root.attrs["sim"] = True
        obs = root.create_group("observations")
        image = obs.create_group("images")
        image.create_dataset("top", data=frames(seed, length), dtype="uint8", chunks=(1, H, W, 3))
        obs.create_dataset("qpos", data=data["qpos"])
        obs.create_dataset("qvel", data=data["qvel"])
        root.create_dataset("action", data=data["action"])
    return path


def write_real_aloha(path: Path, seed: int = 0, length: int = T) -> Path:
    """aloha_scripts/record_episodes.py layout: sim False, four cameras, effort."""
    data = lowdim(seed, length)
    with h5py.File(path, "w") as root:
        root.attrs["sim"] = False
        obs = root.create_group("observations")
        image = obs.create_group("images")
        for i, cam in enumerate(REAL_CAMS):
            image.create_dataset(cam, data=frames(seed + i, length), chunks=(1, H, W, 3))
        obs.create_dataset("qpos", data=data["qpos"])
        obs.create_dataset("qvel", data=data["qvel"])
        obs.create_dataset("effort", data=np.ones((length, D), dtype=np.float32))
        root.create_dataset("action", data=data["action"])
    return path


def write_compressed(path: Path, seed: int = 0, length: int = T, with_len: bool = True) -> Path:
    """ALOHA 2 / Mobile ALOHA layout: attrs compress, JPEG rows zero-padded to the longest, compress_len."""
    data = lowdim(seed, length)
    encoded = {}
    for i, cam in enumerate(REAL_CAMS):
        encoded[cam] = [
            cv2.imencode(".jpg", f, [cv2.IMWRITE_JPEG_QUALITY, 50])[1] for f in frames(seed + i, length)
        ]
    padded = max(len(buf) for bufs in encoded.values() for buf in bufs)
    with h5py.File(path, "w") as root:
        root.attrs["sim"] = False
        root.attrs["compress"] = True
        obs = root.create_group("observations")
        image = obs.create_group("images")
        for cam, bufs in encoded.items():
            ds = image.create_dataset(cam, (length, padded), dtype="uint8", chunks=(1, padded))
            for t, buf in enumerate(bufs):
                ds[t, : len(buf)] = buf.reshape(-1)
        obs.create_dataset("qpos", data=data["qpos"])
        obs.create_dataset("qvel", data=data["qvel"])
        obs.create_dataset("effort", data=np.zeros((length, D), dtype=np.float32))
        root.create_dataset("action", data=data["action"])
        if with_len:
            root.create_dataset("compress_len", data=[[len(b) for b in bufs] for bufs in encoded.values()])
    return path


LAYOUTS: dict[str, Callable[..., Path]] = {
    "act_sim": write_act_sim,
    "real_aloha": write_real_aloha,
    "compressed": write_compressed,
    "compressed_nolen": lambda path, seed=0, length=T: write_compressed(path, seed, length, with_len=False),
}


@pytest.fixture
def episode_dir(tmp_path: Path) -> Path:
    """Five real-ALOHA-layout episodes of lengths 12, 13, 12, 14, 12 (mixed lengths on purpose)."""
    d = tmp_path / "episodes"
    d.mkdir()
    for i, length in enumerate((12, 13, 12, 14, 12)):
        write_real_aloha(d / f"episode_{i}.hdf5", seed=i, length=length)
    return d


class Files:
    """The layout writers, handed to tests through the `files` fixture (tests do not import conftest)."""

    T, H, W, D, REAL_CAMS = T, H, W, D, REAL_CAMS
    LAYOUTS = LAYOUTS
    lowdim = staticmethod(lowdim)
    frames = staticmethod(frames)
    act_sim = staticmethod(write_act_sim)
    real_aloha = staticmethod(write_real_aloha)
    compressed = staticmethod(write_compressed)


@pytest.fixture
def files() -> type[Files]:
    return Files
