"""Synthetic run directories in the layout of docs/interfaces.md, for the evaluation tests."""

from __future__ import annotations

import json
from pathlib import Path

import pytest


def write_run(
    root: Path,
    model: str,
    task: str,
    seed: int,
    stage_successes: dict[str, int] | None,
    *,
    episodes: int = 25,
    kind: str = "async",
    successes: int | None = None,
    status: str = "complete",
    checkpoint: str = "best",
    name: str | None = None,
) -> Path:
    """One run dir; ``stage_successes=None`` writes a run without eval results."""
    d = root / "2026-01-01" / (name or f"00-00-00_{model}_{task}_s{seed}")
    d.mkdir(parents=True)
    (d / "run.json").write_text(json.dumps({"model": model, "task": task, "seed": seed, "status": status}))
    (d / "config.yaml").write_text(f"model:\n  name: {model}\ntask:\n  name: {task}\nseed: {seed}\n")
    if stage_successes is not None:
        stages = list(stage_successes)
        res = {
            "model": model, "task": task, "kind": kind, "seed": seed, "checkpoint": checkpoint,
            "episodes": episodes, "stages": stages, "stage_successes": stage_successes,
            "successes": stage_successes[stages[-1]] if successes is None else successes,
            "eval_seeds": list(range(100000, 100000 + episodes)),
            "execution": {"mode": "ensemble", "k": 0.01},
            "latency_ms": {"mean": 1.0, "p50": 1.0, "p95": 1.0},
        }  # fmt: skip
        (d / "eval").mkdir()
        (d / "eval" / "eval_results.json").write_text(json.dumps(res))
    return d


@pytest.fixture
def make_run():
    """``make_run(root, model, task, seed, stage_successes, **kw)`` -> run dir (see ``write_run``)."""
    return write_run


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
