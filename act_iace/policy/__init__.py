"""Policy = zoo model + normalisation + execution (temporal ensembling / chunking) + save/load."""

from act_iace.policy.policy import (
    CONFIG_FILE,
    EMA_DIR,
    WEIGHTS_FILE,
    ExecutionConfig,
    Policy,
    describe,
    has_weights,
    weight_files,
)
from act_iace.policy.temporal_ensemble import TemporalEnsembler, offline_temporal_ensemble

__all__ = [
    "CONFIG_FILE",
    "EMA_DIR",
    "WEIGHTS_FILE",
    "ExecutionConfig",
    "Policy",
    "describe",
    "has_weights",
    "weight_files",
    "TemporalEnsembler",
    "offline_temporal_ensemble",
]
