"""Feature-cache runs load no images; the cached path computes what the image path computes."""

from __future__ import annotations

from pathlib import Path

import torch

from act_iace.config import TaskConfig, TrainConfig
from act_iace.models.config import tiny_config
from act_iace.training.data_setup import build_data
from act_iace.training.distributed import DistContext
from act_iace.training.optim import OptimConfig
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer

CAMS = ["cam_high"]


def _cfg(data: Path, cache: bool) -> RunConfig:
    return RunConfig(
        model=tiny_config("act", camera_names=CAMS, freeze_backbone=cache),
        optim=OptimConfig(lr=1e-4, lr_backbone=1e-4),
        task=TaskConfig(name="tiny", dataset_dir=str(data), cameras=tuple(CAMS), image_size=(24, 32)),
        train=TrainConfig(
            batch_size=4, max_steps=2, val_fraction=0.0, feature_cache=cache, progress=False, device="cpu"
        ),
    )


def test_skip_images_drops_only_the_images(tiny_dataset: Path) -> None:
    data = build_data(_cfg(tiny_dataset, True))
    full = data.train[3]
    assert "images" in full and data.val.with_images
    data.skip_images()
    lean = data.train[3]
    assert "images" not in lean and not data.val.with_images
    assert lean.keys() == full.keys() - {"images"} and torch.equal(lean["action"], full["action"])
    assert data.frames.shape[0] == int(data.train.frames.max()) + 1  # the frames stay for the cache


def test_cached_step_equals_image_step(tiny_dataset: Path, tmp_path: Path) -> None:
    trainer = Trainer(_cfg(tiny_dataset, True), RunDir(tmp_path / "run"), DistContext())
    batch = next(iter(trainer.loader))
    assert "images" not in batch
    policy = trainer.policy
    policy.eval()  # z = mu, no dropout: both paths deterministic
    with torch.no_grad():
        cached, _ = policy.compute_loss(trainer._to_device(batch))
        frames = torch.from_numpy(trainer.data.frames[batch["frame"].numpy()]).permute(0, 1, 4, 2, 3)
        direct, _ = policy.compute_loss({**batch, "images": frames})
    torch.testing.assert_close(cached, direct, rtol=1e-5, atol=1e-6)
    policy.train()
    metrics = trainer.train_step(batch)
    assert torch.isfinite(torch.tensor(metrics["train/loss"]))
    trainer.logger.close()
