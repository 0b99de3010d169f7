"""Launched by test_slow.py under `torchrun --nproc_per_node=2`: trains, then dumps this rank's weights.

usage: ddp_worker.py <dataset_dir> <out_dir>
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from safetensors.torch import save_file

from act_iace.config import register_resolvers
from act_iace.training import run_config_from_dict
from act_iace.training.distributed import init_distributed, shutdown_distributed
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer

CONF = Path(__file__).resolve().parents[2] / "conf"


def main(dataset: str, out: str) -> None:
    register_resolvers()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(
            config_name="config",
            overrides=[
                "model=iace_split",
                "train=smoke",
                f"task.dataset_dir={dataset}",
                "train.epochs=null",
                "train.max_steps=4",
            ],
        )
    run_cfg = run_config_from_dict(OmegaConf.to_container(cfg, resolve=True))
    ctx = init_distributed("cpu")
    trainer = Trainer(run_cfg, RunDir(Path(out) / "run"), ctx)
    trainer.sampler.set_position(0, 0)
    order = list(trainer.sampler)
    trainer.fit()
    state = {k: v.detach().contiguous() for k, v in trainer.policy.model.state_dict().items()}
    save_file(state, str(Path(out) / f"rank{ctx.rank}.safetensors"))
    (Path(out) / f"rank{ctx.rank}.json").write_text(
        json.dumps({"order": order, "world_size": ctx.world_size})
    )
    shutdown_distributed()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
