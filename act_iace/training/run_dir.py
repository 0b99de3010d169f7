"""The run directory (docs/interfaces.md, "Run directories"): atomic JSON/YAML writes, run.json status,
metrics.jsonl. Later tools find runs by their `run.json`."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from act_iace.atomic import atomic_write_json, atomic_write_text

RUN_STATUSES = ("running", "complete", "failed", "interrupted")


class RunDir:
    """Paths and small writers for one run directory `outputs/<date>/<time>_<model>_<task>_s<seed>/`."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)

    @property
    def checkpoints(self) -> Path:
        return self.root / "checkpoints"

    @property
    def last(self) -> Path:
        return self.checkpoints / "last"

    @property
    def best(self) -> Path:
        return self.checkpoints / "best"

    @property
    def tb(self) -> Path:
        return self.root / "tb"

    @property
    def metrics(self) -> Path:
        return self.root / "metrics.jsonl"

    @property
    def run_json(self) -> Path:
        return self.root / "run.json"

    def read_run_json(self) -> dict[str, Any]:
        if not self.run_json.exists():
            return {}
        return json.loads(self.run_json.read_text())

    def write_run_json(self, status: str, **fields: Any) -> dict[str, Any]:
        """Merge `fields` into run.json and set its status (running/complete/failed/interrupted)."""
        if status not in RUN_STATUSES:
            raise ValueError(f"run.json: status {status!r} is not one of {', '.join(RUN_STATUSES)}")
        info = self.read_run_json()
        info.update(fields)
        info["status"] = status
        info["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        atomic_write_json(self.run_json, info)
        return info

    def append_metrics(self, record: dict[str, Any]) -> None:
        """One JSON object per line; the line is written whole with a single write call."""
        self.root.mkdir(parents=True, exist_ok=True)
        with open(self.metrics, "a") as f:
            f.write(json.dumps(record, sort_keys=True) + "\n")

    def truncate_metrics(self, after_step: int) -> None:
        """Drop records newer than `after_step` (written by a run killed after its last checkpoint)."""
        if not self.metrics.exists():
            return
        kept = []
        for line in self.metrics.read_text().splitlines():
            try:
                record = json.loads(line)
            except json.JSONDecodeError:  # a line torn by a kill
                continue
            if record.get("step", 0) <= after_step:
                kept.append(line)
        atomic_write_text(self.metrics, "".join(f"{line}\n" for line in kept))

    def read_metrics(self) -> list[dict[str, Any]]:
        if not self.metrics.exists():
            return []
        return [json.loads(line) for line in self.metrics.read_text().splitlines() if line.strip()]
