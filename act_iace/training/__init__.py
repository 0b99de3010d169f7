"""Training: one trainer for every zoo member, run directories, checkpoints, resume, DDP.

from act_iace.training import run, run_config_from_dict
cfg = run_config_from_dict(resolved_config_mapping)   # typed, validated
summary = run(cfg, run_dir)
"""

from act_iace.training.run_config import RunConfig, load_run_config, run_config_from_dict
from act_iace.training.runner import run
from act_iace.training.trainer import NonFiniteLossError

__all__ = ["NonFiniteLossError", "RunConfig", "load_run_config", "run", "run_config_from_dict"]
