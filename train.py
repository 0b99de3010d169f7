"""Train one policy: `python train.py model=iace_split task=fold_towel [train=cpu|paper|smoke] [key=value]`.

Sweeps: `python train.py -m hydra/launcher=local model=act,iace_split seed=0,1,2` (docs/training.md).
Resume: `python train.py resume=<run_dir>`. Multi-GPU: `torchrun --nproc_per_node=N train.py ...`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from act_iace.config import register_resolvers
from act_iace.evaluation.rollout import EvalSettings, success_rate
from act_iace.training import RunConfig, load_run_config, run
from act_iace.training.hooks import TopKBySuccess
from act_iace.user_errors import UserError, config_values, run_main

register_resolvers()  # module level: joblib/submitit workers import this file to find `main`


def drop_rank_output_dir(directory: Path) -> None:
    """torchrun: rank 0 writes the run; another rank's own (timestamped) directory holds only Hydra's
    job log, so that log goes to the console alone and the directory is removed (if nothing else is in it)."""
    for handler in list(logging.getLogger().handlers):
        if isinstance(handler, logging.FileHandler) and Path(handler.baseFilename).parent == directory:
            logging.getLogger().removeHandler(handler)
            handler.close()
            Path(handler.baseFilename).unlink(missing_ok=True)
    with contextlib.suppress(OSError):  # not empty: leave it
        directory.rmdir()


def success_hooks(cfg: RunConfig) -> list[TopKBySuccess]:
    """Rank `checkpoints/last` by sim success (train.success_*), with the run's eval profile otherwise."""
    t = cfg.train
    if not t.success_episodes:
        return []
    settings = dataclasses.replace(
        EvalSettings(**cfg.eval),
        episodes=t.success_episodes,
        workers=t.success_workers,
        videos=0,
        seed_start=t.success_seed_start,
    )
    try:  # now, not at the first checkpoint: a chunk_steps longer than this model's chunk
        settings.execution.steps_per_query(cfg.model.chunk_size)
    except UserError as e:
        raise UserError(f"train.success_episodes: eval.{e}") from None

    def score(checkpoint_dir) -> float:
        successes, episodes = success_rate(checkpoint_dir, settings)
        return successes / episodes

    return [TopKBySuccess(score, k=t.success_top_k, every=t.success_every)]


@hydra.main(config_path="conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> float | None:
    with config_values():
        run_cfg = load_run_config(OmegaConf.to_container(cfg, resolve=True))
    run_dir = run_cfg.resume or HydraConfig.get().runtime.output_dir
    if os.environ.get("RANK", "0") != "0":
        drop_rank_output_dir(Path(HydraConfig.get().runtime.output_dir))
    summary = run(run_cfg, run_dir, success_hooks(run_cfg))
    return summary["best_val_loss"]  # a sweeper could minimise it


if __name__ == "__main__":
    run_main(main, "train.py")
