"""Metrics to `metrics.jsonl` and TensorBoard (`tb/`), rank 0 only."""

from __future__ import annotations

import math
import time
from typing import Any

from act_iace.training.run_dir import RunDir


class MetricsLogger:
    """`log(step, {"train/loss": ..., "val/loss": ...})`: one JSON line per call, one TB scalar per key."""

    def __init__(self, run_dir: RunDir, enabled: bool, purge_step: int | None = None) -> None:
        self.run_dir, self.enabled = run_dir, enabled
        self.writer = None
        if enabled:
            from torch.utils.tensorboard import SummaryWriter  # imports tensorboard; rank 0 only

            self.writer = SummaryWriter(log_dir=str(run_dir.tb), purge_step=purge_step)

    def log(self, step: int, values: dict[str, Any]) -> None:
        if not self.enabled:
            return
        record: dict[str, Any] = {"step": step, "time": round(time.time(), 3)}
        for key, value in values.items():
            value = float(value)
            record[key] = value if math.isfinite(value) else str(value)
            if self.writer is not None and key != "epoch":
                self.writer.add_scalar(key, value, step)
        self.run_dir.append_metrics(record)

    def close(self) -> None:
        if self.writer is not None:
            self.writer.flush()
            self.writer.close()
            self.writer = None
