"""Synthetic run directories in the layout of docs/interfaces.md, for the evaluation tests."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

TINY_MODEL = dict(hidden_dim=32, dim_feedforward=64, nheads=2, enc_layers=1, local_enc_layers=1,
                  iace_layers=1, chunk_size=4, latent_dim=8, pretrained_backbone=False)  # fmt: skip
CAMERAS = ["cam_high", "cam_left_wrist", "cam_right_wrist"]


def write_policy_run(
    root: Path, model: str = "iace_split", task: str = "handover_can", seed: int = 0, legacy: bool = False
) -> Path:
    """A run directory with a real (untrained, tiny) policy checkpoint, as training would leave it: frames
    of 24x32 made from 48x64 JPEG renders; `legacy`: a checkpoint without an observation spec."""
    import numpy as np
    import torch
    import yaml

    from act_iace.data.normalize import NormStats
    from act_iace.data.observation import ObservationSpec
    from act_iace.models import ModelConfig
    from act_iace.policy import Policy

    d = root / f"00-00-00_{model}_{task}_s{seed}"
    torch.manual_seed(seed)
    cfg = ModelConfig(name=model, camera_names=CAMERAS, **TINY_MODEL)
    zero, one = np.zeros(14, np.float32), np.ones(14, np.float32)
    spec = ObservationSpec(task, CAMERAS, (24, 32), stride=2, source_size=(48, 64), jpeg_quality=90)
    policy = Policy(
        cfg,
        NormStats(zero, one * 0.1, zero, one * 0.1),
        load_pretrained=False,
        observation=None if legacy else spec,
        trained_on={} if legacy else {"seed": seed, "demo_seeds": [0, 1]},
    )
    for name in ("best", "last"):
        policy.save(d / "checkpoints" / name)
    config = {
        "model": {"name": model, **TINY_MODEL},
        "task": {"name": task, "cameras": CAMERAS, "image_size": [24, 32], "stride": 2,
                 "dataset_dir": str(root / "no_data")},
        "seed": seed,
    }  # fmt: skip
    (d / "config.yaml").write_text(yaml.safe_dump(config))
    (d / "run.json").write_text(
        json.dumps({"model": model, "task": task, "seed": seed, "status": "complete"})
    )
    return d


@pytest.fixture
def policy_run(tmp_path):
    return write_policy_run(tmp_path / "outputs")


@pytest.fixture
def make_policy_run():
    """``make_policy_run(root, model=..., task=..., seed=...)`` -> run dir with a tiny real checkpoint."""
    return write_policy_run
