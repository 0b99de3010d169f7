"""Policy = zoo model + normalisation + execution (temporal ensembling / chunking) + save/load.

`Execution` loads no torch, so what only reads results or configs (the grid driver, `act_iace.analysis`)
can use it; the rest is imported on first use (PEP 562).
"""

from __future__ import annotations

import importlib
from typing import Any

from act_iace.policy.execution import PAPER_EXECUTION, Execution

_LAZY = {
    "CONFIG_FILE": "policy",
    "EMA_DIR": "policy",
    "WEIGHTS_FILE": "policy",
    "Policy": "policy",
    "check_execution": "policy",
    "describe": "policy",
    "has_weights": "policy",
    "weight_files": "policy",
    "ChunkExecutor": "executor",
    "TemporalEnsembler": "temporal_ensemble",
    "offline_temporal_ensemble": "temporal_ensemble",
}

__all__ = ["Execution", "PAPER_EXECUTION", *_LAZY]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
