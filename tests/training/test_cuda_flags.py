"""CPU-checkable parts of the CUDA setup: what `train.deterministic` sets in cuDNN."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from act_iace.config import TaskConfig, TrainConfig
from act_iace.models.config import tiny_config
from act_iace.training.distributed import DistContext
from act_iace.training.optim import OptimConfig
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer


@pytest.mark.parametrize("deterministic", [True, False])
def test_deterministic_selects_deterministic_cudnn_kernels(
    tiny_dataset: Path, tmp_path: Path, deterministic: bool
) -> None:
    """benchmark=False alone still lets cuDNN use non-deterministic kernels; resume on CUDA needs both."""
    cfg = RunConfig(
        model=tiny_config("act", camera_names=["cam_high"]),
        optim=OptimConfig(),
        task=TaskConfig(
            name="tiny",
            dataset_dir=str(tiny_dataset),
            cameras=("cam_high",),
            image_size=(24, 32),
        ),  # fmt: skip
        train=TrainConfig(
            max_steps=1, val_fraction=0.0, progress=False, device="cpu", deterministic=deterministic
        ),
    )
    old = torch.backends.cudnn.benchmark, torch.backends.cudnn.deterministic
    torch.backends.cudnn.benchmark, torch.backends.cudnn.deterministic = deterministic, not deterministic
    try:
        Trainer(cfg, RunDir(tmp_path / "run"), DistContext()).logger.close()
        assert torch.backends.cudnn.deterministic is deterministic
        assert torch.backends.cudnn.benchmark is (not deterministic)
    finally:
        torch.backends.cudnn.benchmark, torch.backends.cudnn.deterministic = old
