"""Launched by test_cuda_paths.py: trains tiny iace_split on CUDA for 4 steps and writes its weights.

usage: torchrun --standalone --nproc_per_node=1 cuda_ddp_worker.py <dataset_dir> <out_dir> ddp
       python cuda_ddp_worker.py <dataset_dir> <out_dir> plain

`ddp` joins an NCCL process group of one and forces the trainer's distributed path (DDP wrapper, NCCL
all-reduce of the non-finite flag and validation losses, all_gather_object of RNG states at checkpoints):
with one GPU this is the only NCCL run there is (NCCL refuses two ranks on one device). The library itself
joins a group only for world_size > 1, so the context here says "distributed" at world size 1.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import torch
import torch.distributed as dist
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from safetensors.torch import save_file
from torch.nn.parallel import DistributedDataParallel

from act_iace.config import register_resolvers
from act_iace.training import run_config_from_dict
from act_iace.training.distributed import DistContext, init_distributed, shutdown_distributed
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer

CONF = Path(__file__).resolve().parents[2] / "conf"


@dataclass(frozen=True)
class _GroupOfOne(DistContext):
    @property
    def distributed(self) -> bool:
        return dist.is_initialized()


def main(dataset: str, out: str, mode: str) -> None:
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(
            config_name="config",
            overrides=[
                "model=iace_split", "train=smoke", f"task.dataset_dir={dataset}", "train.epochs=null",
                "train.max_steps=4", "train.ckpt_every_steps=2", "train.val_every_steps=2",
                "train.device=cuda", "train.amp=true",
            ],
        )  # fmt: skip
    run_cfg = run_config_from_dict(OmegaConf.to_container(cfg, resolve=True))
    ctx = init_distributed("cuda")
    if mode == "ddp":
        torch.cuda.set_device(ctx.device)
        dist.init_process_group("nccl", rank=ctx.rank, world_size=ctx.world_size)
        ctx = _GroupOfOne(ctx.rank, ctx.world_size, ctx.local_rank, ctx.device)
    trainer = Trainer(run_cfg, RunDir(Path(out) / "run"), ctx)
    summary = trainer.fit()
    state = {k: v.detach().contiguous().cpu() for k, v in trainer.policy.model.state_dict().items()}
    save_file(state, str(Path(out) / "weights.safetensors"))
    info = {
        "backend": dist.get_backend() if dist.is_initialized() else None,
        "ddp": isinstance(trainer.loss_module, DistributedDataParallel),
        "world_size": ctx.world_size,
        "device": str(ctx.device),
        "step": summary["step"],
    }
    (Path(out) / "info.json").write_text(json.dumps(info))
    shutdown_distributed()


if __name__ == "__main__":
    main(*sys.argv[1:4])
