"""Fixtures: tiny real ALOHA-layout HDF5 datasets and a helper that runs `train.py` in a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from act_iace.data.episode import write_episode

REPO = Path(__file__).resolve().parents[2]
CAMERAS = ("cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist")


def make_dataset(directory: Path, episodes: int = 3, steps: int = 20, hw: tuple[int, int] = (24, 32)) -> Path:
    """`episodes` x `steps` smooth 14-d trajectories with four small cameras whose pixels follow qpos."""
    rng = np.random.default_rng(0)
    directory.mkdir(parents=True, exist_ok=True)
    t = np.linspace(0.0, 1.0, steps, dtype=np.float32)[:, None]
    for e in range(episodes):
        phase = rng.uniform(0, np.pi, size=(1, 14)).astype(np.float32)
        qpos = np.sin(2 * np.pi * t + phase).astype(np.float32)
        action = np.roll(qpos, -1, axis=0)
        action[-1] = qpos[-1]
        base = ((qpos[:, :3] + 1.0) * 127.0).astype(np.uint8)  # (T, 3): colour follows the state
        images = {}
        for c, cam in enumerate(CAMERAS):
            frame = np.broadcast_to(base[:, None, None, :], (steps, *hw, 3)).copy()
            frame[:, c::4, :, c % 3] = 255  # a camera-specific stripe pattern
            images[cam] = frame
        write_episode(
            directory / f"episode_{e}.hdf5",
            qpos=qpos,
            qvel=np.zeros_like(qpos),
            action=action,
            images=images,
            attrs={"fps": 50, "task": "tiny", "seed": e, "success": True},
        )
    return directory


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_dataset(tmp_path_factory.mktemp("data") / "tiny")


def _run_train(
    args: list[str], *, cwd: Path, timeout: float = 240, launcher: list[str] | None = None, check: bool = True
) -> subprocess.CompletedProcess:
    """`python train.py <args>` (or `launcher + [train.py] + args`), single-threaded, in `cwd`."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "1"}
    cmd = (launcher or [sys.executable]) + [str(REPO / "train.py"), *args]
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(
            f"train.py failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-5000:]}"
        )
    return proc


def _find_runs(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.rglob("run.json"))


@pytest.fixture
def run_train():
    """`run_train(args, cwd=..., check=True, launcher=None)`: `python train.py <args>` in a subprocess."""
    return _run_train


@pytest.fixture
def find_runs():
    """`find_runs(root)`: run directories (holding run.json) under `root`, sorted."""
    return _find_runs


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


@pytest.fixture
def repo() -> Path:
    return REPO
