"""LeRobot interoperability, checked with lerobot itself (marker `lerobot`; `make test-lerobot`).

(a) A dataset that lerobot writes (`LeRobotDataset.create` / `add_frame` / `save_episode`) is read by
this project's data layer with the values lerobot reads, and `train.py` trains on it (`train=smoke`).
(b) A dataset that `export-lerobot` writes loads in lerobot's `LeRobotDataset` with the right fps,
episode count, shapes and values. With ``ACT_IACE_LEROBOT_RECORD=<file.json>`` the numbers are written
there (results/lerobot/interop_check.json is one such record).
"""

from __future__ import annotations

import importlib.util
import json
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from act_iace.data.dataset import build_datasets
from act_iace.data.episode import read_episode
from act_iace.data.lerobot_export import export_lerobot
from act_iace.data.lerobot_export_meta import ALOHA_NAMES

pytestmark = [
    pytest.mark.lerobot,
    pytest.mark.skipif(
        importlib.util.find_spec("lerobot") is None,
        reason="lerobot is not installed here (make lerobot-env creates .venv-lerobot; make test-lerobot)",
    ),
]
REPO = Path(__file__).resolve().parents[2]
CAMS = ["cam_high", "cam_left_wrist", "cam_right_wrist"]
H, W, T, N_EP = 24, 32, 16, 3
TOL = 4.0  # mean |difference| in uint8 levels allowed between two decodings / the source frames


def _record(section: str, data: dict[str, Any]) -> None:
    path = os.environ.get("ACT_IACE_LEROBOT_RECORD")
    if not path:
        return
    import lerobot
    import torch

    record = json.loads(Path(path).read_text()) if Path(path).is_file() else {}
    record["versions"] = {
        "lerobot": lerobot.__version__,
        "torch": torch.__version__,
        "python": platform.python_version(),
    }
    record[section] = data
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")


def _frame(e: int, t: int, c: int) -> np.ndarray:
    """A smooth ramp whose level moves with episode, step and camera (recognisable after decoding)."""
    y, x = np.mgrid[0:H, 0:W]
    gray = 10 + 6 * t + 20 * c + 4 * e + y + x
    return np.clip(gray[..., None] + np.array([0, 10, 20]), 0, 255).astype(np.uint8)


def _lerobot_frames(ds: Any, key: str) -> np.ndarray:
    """Every frame of ``key`` as lerobot decodes it: ``(N, H, W, 3) uint8``."""
    return np.stack(
        [(ds[i][key].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8) for i in range(len(ds))]
    )


@pytest.fixture
def lerobot_written(tmp_path: Path) -> tuple[Path, dict[str, np.ndarray]]:
    """A tiny dataset written by lerobot's own API at 50 fps, three cameras as videos."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    vec = {"dtype": "float32", "shape": (14,), "names": ALOHA_NAMES}
    features = {
        f"observation.images.{c}": {
            "dtype": "video",
            "shape": (H, W, 3),
            "names": ["height", "width", "channels"],
        }
        for c in CAMS
    }
    features |= {"observation.state": vec, "action": vec}
    root = tmp_path / "made_by_lerobot"
    ds = LeRobotDataset.create(
        "local/made_by_lerobot", fps=50, features=features, root=root, robot_type="aloha"
    )
    rng = np.random.default_rng(0)
    qpos = rng.normal(size=(N_EP, T, 14)).astype(np.float32)
    action = (np.arange(T)[None, :, None] + 0.01 * np.arange(14) + np.arange(N_EP)[:, None, None]).astype(
        np.float32
    )
    for e in range(N_EP):
        for t in range(T):
            frame = {f"observation.images.{c}": _frame(e, t, i) for i, c in enumerate(CAMS)}
            ds.add_frame(
                frame | {"observation.state": qpos[e, t], "action": action[e, t], "task": "transfer_cube"}
            )
        ds.save_episode()
    ds.finalize()
    return root, {"qpos": qpos, "action": action}


def test_lerobot_written_dataset_reads_and_trains_here(lerobot_written, tmp_path: Path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root, truth = lerobot_written
    bundle = build_datasets(root, CAMS, (H, W), 4, stride=2, val_fraction=0.34)
    cache = bundle.cache
    assert cache.n_episodes == N_EP and cache.n_frames == N_EP * T // 2 and cache.stride == 2
    np.testing.assert_array_equal(cache.qpos, truth["qpos"][:, 0::2].reshape(-1, 14))
    np.testing.assert_array_equal(cache.action, truth["action"][:, 1::2].reshape(-1, 14))
    theirs = LeRobotDataset("local/made_by_lerobot", root=root)
    diffs = {}
    for c, cam in enumerate(CAMS):
        decoded = _lerobot_frames(theirs, f"observation.images.{cam}")[0::2]  # every episode has even T
        diffs[cam] = float(np.abs(cache.images[:, c].astype(np.int16) - decoded).mean())
        source = np.stack([_frame(e, t, c) for e in range(N_EP) for t in range(0, T, 2)])
        assert np.abs(cache.images[:, c].astype(np.int16) - source).mean() < TOL
    assert max(diffs.values()) < TOL, diffs
    run = tmp_path / "run"
    cmd = [
        sys.executable,
        str(REPO / "train.py"),
        "train=smoke",
        "model=act",
        f"task.dataset_dir={root}",
        f"task.cameras=[{','.join(CAMS)}]",
        f"task.image_size=[{H},{W}]",
        f"hydra.run.dir={run}",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "1"}
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = json.loads((run / "run.json").read_text())
    from act_iace.policy import Policy

    policy = Policy.load(run / "checkpoints" / "last")
    assert policy.observation.cameras == tuple(CAMS) and policy.observation.source_size == (H, W)
    _record(
        "a_lerobot_written_read_and_trained_here",
        {
            "writer": "lerobot LeRobotDataset.create, add_frame, save_episode; 50 fps, 3 cameras as video",
            "episodes": cache.n_episodes,
            "rows_per_episode": T,
            "cached_frames_at_25_hz": cache.n_frames,
            "qpos_and_action_equal": True,
            "mean_abs_diff_ours_vs_lerobot_decoding": diffs,
            "train_py": "train.py train=smoke model=act task.dataset_dir=<that root>",
            "train_steps": info.get("step", info.get("progress")),
        },
    )


@pytest.mark.parametrize("stride", [1, 2])
def test_exported_dataset_loads_in_lerobot(episode_dir: Path, tmp_path: Path, stride: int):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(export_lerobot(episode_dir, tmp_path / "exported", stride=stride, crf=18)["path"])
    ds = LeRobotDataset("local/exported", root=root)
    sources = [
        read_episode(p) for p in sorted(episode_dir.glob("episode_*.hdf5"), key=lambda p: int(p.stem[8:]))
    ]
    lengths = [len(range(0, s.length - stride + 1, stride)) for s in sources]
    assert ds.fps == 50 // stride and ds.num_episodes == 5 and ds.num_frames == sum(lengths)
    assert ds.meta.camera_keys == [f"observation.images.{c}" for c in sorted(sources[0].cameras)]
    item = ds[0]
    assert tuple(item["observation.images.cam_high"].shape) == (3, 24, 32)
    assert tuple(item["observation.state"].shape) == (14,) and item["task"] == "episodes"
    state = np.stack([ds[i]["observation.state"].numpy() for i in range(len(ds))])
    action = np.stack([ds[i]["action"].numpy() for i in range(len(ds))])
    np.testing.assert_array_equal(
        state, np.concatenate([s.qpos[0 : n * stride : stride] for s, n in zip(sources, lengths)])
    )
    np.testing.assert_array_equal(
        action, np.concatenate([s.action[stride - 1 : n * stride : stride] for s, n in zip(sources, lengths)])
    )
    diffs = {}
    for cam in sorted(sources[0].cameras):
        decoded = _lerobot_frames(ds, f"observation.images.{cam}")
        source = np.concatenate([s.images[cam][0 : n * stride : stride] for s, n in zip(sources, lengths)])
        diffs[cam] = float(np.abs(decoded.astype(np.int16) - source).mean())
    assert max(diffs.values()) < TOL, diffs
    chunk = LeRobotDataset(
        "local/exported", root=root, delta_timestamps={"action": [i / ds.fps for i in range(8)]}
    )
    last = chunk[lengths[0] - 1]  # the last row of episode 0: one real action, seven padded
    assert last["action_is_pad"].tolist() == [False] + [True] * 7
    _record(
        f"b_exported_loads_in_lerobot_stride{stride}",
        {
            "source": "5 real-ALOHA-layout HDF5 episodes, lengths 12-14, 4 cameras 24x32; crf 18",
            "fps": ds.fps,
            "episodes": ds.num_episodes,
            "frames": ds.num_frames,
            "state_and_action_equal": True,
            "image_shape": list(item["observation.images.cam_high"].shape),
            "mean_abs_diff_lerobot_decoding_vs_hdf5_frames": diffs,
            "video_backend": ds.video_backend,
        },
    )
