"""Train one policy: `python train.py model=iace_split task=fold_towel [train=cpu|paper|smoke] [key=value]`.

Sweeps: `python train.py -m hydra/launcher=local model=act,iace_split seed=0,1,2` (docs/training.md).
Resume: `python train.py resume=<run_dir>`. Multi-GPU: `torchrun --nproc_per_node=N train.py ...`.
"""

from __future__ import annotations

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from act_iace.config import register_resolvers
from act_iace.training import load_run_config, run

register_resolvers()  # module level: joblib/submitit workers import this file to find `main`


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float | None:
    run_cfg = load_run_config(OmegaConf.to_container(cfg, resolve=True))
    run_dir = run_cfg.resume or HydraConfig.get().runtime.output_dir
    summary = run(run_cfg, run_dir)
    return summary["best_val_loss"]  # a sweeper could minimise it


if __name__ == "__main__":
    main()
