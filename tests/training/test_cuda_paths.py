"""The CUDA training paths, run for real by `make gpu-check`: bf16 autocast, torch.compile, channels-last,
DDP over NCCL under `torchrun --nproc_per_node=1`, and resume. Marked `cuda`: without a CUDA device they
are skipped with the reason (tests/conftest.py).

Tolerances: float32 comparisons run with cuDNN's TF32 off where two code paths must compute the same
function (channels-last vs NCHW, compiled vs eager: rtol 1e-4, inductor reorders reductions); bf16 is
compared with fp32 loosely (rtol 5e-2: 8 mantissa bits); resume and DDP are compared with rtol 1e-5,
atol 1e-6, since `train.deterministic=true` makes cuDNN pick deterministic kernels (they are expected to
agree bit for bit, and are not required to).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file
from torch import nn

from act_iace.config import TaskConfig, TrainConfig
from act_iace.models.config import tiny_config
from act_iace.policy import Policy
from act_iace.training import run
from act_iace.training.distributed import DistContext
from act_iace.training.optim import OptimConfig
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer

pytestmark = pytest.mark.cuda
CAMS = ("cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist")
WORKER = Path(__file__).with_name("cuda_ddp_worker.py")
DEVICE = os.environ.get("ACT_IACE_CUDA_TEST_DEVICE", "cuda")  # `cpu` only to debug the plumbing


def _cfg(data: Path, dropout: float = 0.0, **train) -> RunConfig:
    return RunConfig(
        model=tiny_config("iace_split", camera_names=list(CAMS), dropout=dropout),
        optim=OptimConfig(lr=1e-3, lr_backbone=1e-4),
        task=TaskConfig(
            name="tiny",
            dataset_dir=str(data),
            cameras=CAMS,
            image_size=(24, 32),
        ),  # fmt: skip
        train=TrainConfig(
            **{
                "batch_size": 4,
                "epochs": None,
                "max_steps": 4,
                "val_fraction": 0.0,
                "progress": False,
                "device": DEVICE,
                **train,
            }
        ),  # fmt: skip
    )


def _trainer(data: Path, root: Path, **train) -> Trainer:
    device = torch.device(DEVICE, 0) if DEVICE == "cuda" else torch.device(DEVICE)
    return Trainer(_cfg(data, **train), RunDir(root), DistContext(device=device))


@contextlib.contextmanager
def _no_tf32():
    old = torch.backends.cudnn.allow_tf32, torch.backends.cuda.matmul.allow_tf32
    torch.backends.cudnn.allow_tf32 = torch.backends.cuda.matmul.allow_tf32 = False
    try:
        yield
    finally:
        torch.backends.cudnn.allow_tf32, torch.backends.cuda.matmul.allow_tf32 = old


def _eval_loss(trainer: Trainer, batch: dict, autocast: bool = False) -> torch.Tensor:
    trainer.policy.eval()  # z = mu, no dropout: deterministic
    with torch.no_grad(), trainer._autocast() if autocast else contextlib.nullcontext():
        loss, _ = trainer.policy.compute_loss(trainer._to_device(batch))
    trainer.policy.train()
    return loss


def test_bf16_autocast_steps_train_fp32_weights(tiny_dataset: Path, tmp_path: Path) -> None:
    tr = _trainer(tiny_dataset, tmp_path / "run", amp=True)
    dtypes: list[torch.dtype] = []
    hooks = [
        m.register_forward_hook(lambda _m, _i, out: dtypes.append(out.dtype))
        for m in tr.policy.model.modules()
        if isinstance(m, nn.Linear)
    ]
    batch = next(iter(tr.loader))
    before = [p.detach().clone() for p in tr.policy.parameters() if p.requires_grad]
    losses = [tr.train_step(batch)["train/loss"] for _ in range(3)]
    for h in hooks:
        h.remove()
    assert torch.bfloat16 in dtypes, f"autocast did not reach the linear layers: {set(dtypes)}"
    assert all(math.isfinite(v) for v in losses), losses
    after = [p.detach() for p in tr.policy.parameters() if p.requires_grad]
    assert all(p.dtype == torch.float32 for p in after)  # master weights stay fp32
    assert sum(not torch.equal(a, b) for a, b in zip(before, after)) > len(after) // 2
    low, ref = _eval_loss(tr, batch, autocast=True), _eval_loss(tr, batch)
    assert low.dtype == torch.float32  # the L1 + KL are computed in fp32 under autocast
    torch.testing.assert_close(low, ref, rtol=5e-2, atol=1e-2)
    tr.logger.close()


def test_compile_computes_what_eager_computes(tiny_dataset: Path, tmp_path: Path) -> None:
    with _no_tf32():
        eager = _trainer(tiny_dataset, tmp_path / "eager", amp=False, compile=False)
        comp = _trainer(tiny_dataset, tmp_path / "comp", amp=False, compile=True)
        assert comp.policy.model._compiled_call_impl is not None
        assert eager.policy.model._compiled_call_impl is None
        batch = next(iter(comp.loader))
        torch.testing.assert_close(_eval_loss(comp, batch), _eval_loss(eager, batch), rtol=1e-4, atol=1e-5)
        losses = [comp.train_step(batch)["train/loss"] for _ in range(3)]
        assert all(math.isfinite(v) for v in losses), losses
        saved = comp.policy.save(tmp_path / "ckpt")  # state-dict keys carry no `_orig_mod.` prefix
        loaded = Policy.load(saved, map_location=comp.ctx.device)
        assert loaded.model.state_dict().keys() == eager.policy.model.state_dict().keys()
    for t in (eager, comp):
        t.logger.close()


def test_channels_last_computes_what_nchw_computes(tiny_dataset: Path, tmp_path: Path) -> None:
    with _no_tf32():
        nhwc = _trainer(tiny_dataset, tmp_path / "nhwc", amp=False, channels_last=True)
        nchw = _trainer(tiny_dataset, tmp_path / "nchw", amp=False, channels_last=False)
        conv = next(m for m in nhwc.policy.model.backbone.modules() if isinstance(m, nn.Conv2d))
        assert conv.weight.is_contiguous(memory_format=torch.channels_last)
        batch = next(iter(nhwc.loader))
        images = nhwc._to_device(batch)["images"]
        assert images.device.type == DEVICE and images.flatten(0, 1).is_contiguous(
            memory_format=torch.channels_last
        )
        feats = nhwc.policy.model.image_features(images.float() / 255.0)
        assert feats.flatten(0, 1).is_contiguous(memory_format=torch.channels_last)  # NHWC end to end
        torch.testing.assert_close(_eval_loss(nhwc, batch), _eval_loss(nchw, batch), rtol=1e-4, atol=1e-5)
        assert math.isfinite(nhwc.train_step(batch)["train/loss"])
    for t in (nhwc, nchw):
        t.logger.close()


def _worker(mode: str, data: Path, out: Path) -> dict:
    launcher = [sys.executable]
    if mode == "ddp":
        launcher += ["-m", "torch.distributed.run", "--standalone", "--nproc_per_node=1"]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "1"}
    proc = subprocess.run(
        [*launcher, str(WORKER), str(data), str(out), mode],
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert proc.returncode == 0, f"{mode} worker failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    return json.loads((out / "info.json").read_text())


def test_torchrun_ddp_over_nccl_matches_a_plain_run(tiny_dataset: Path, tmp_path: Path) -> None:
    ddp = _worker("ddp", tiny_dataset, tmp_path / "ddp")
    plain = _worker("plain", tiny_dataset, tmp_path / "plain")
    assert ddp == {"backend": "nccl", "ddp": True, "world_size": 1, "device": "cuda:0", "step": 4}
    assert plain["backend"] is None and not plain["ddp"]
    a, b = (
        load_file(tmp_path / "ddp" / "weights.safetensors"),
        load_file(tmp_path / "plain" / "weights.safetensors"),
    )
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=1e-5, atol=1e-6, msg=lambda m, k=k: f"{k}: {m}")


def test_resume_on_cuda_matches_an_uninterrupted_run(tiny_dataset: Path, tmp_path: Path) -> None:
    # amp on and dropout on: the paper profile's path, with CUDA RNG draws that resume must replay
    cfg = _cfg(tiny_dataset, dropout=0.1, amp=True, max_steps=8, ckpt_every_steps=4, log_every_steps=1)

    def crash(step: int, _path: Path) -> None:
        if step == 4:
            raise RuntimeError("simulated crash after the step-4 checkpoint")

    run(cfg, tmp_path / "full")
    with pytest.raises(RuntimeError, match="simulated crash"):
        run(cfg, tmp_path / "killed", hooks=[crash])
    run(dataclasses.replace(cfg, resume=str(tmp_path / "killed")), tmp_path / "killed")
    for name in ("policy.safetensors", "train_state.safetensors"):
        a = load_file(tmp_path / "full" / "checkpoints" / "last" / name)
        b = load_file(tmp_path / "killed" / "checkpoints" / "last" / name)
        assert a.keys() == b.keys()
        for k in a:
            if a[k].is_floating_point():
                torch.testing.assert_close(a[k], b[k], rtol=1e-5, atol=1e-6, msg=lambda m, k=k: f"{k}: {m}")
    info = json.loads((tmp_path / "killed" / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 8 and info["device"].startswith(DEVICE)
