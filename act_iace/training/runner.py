"""`run(cfg, run_dir)`: the whole training job, with the run directory kept truthful at every exit."""

from __future__ import annotations

import signal
import socket
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from act_iace.atomic import atomic_write_text, remove_stale_temporaries
from act_iace.provenance import source_revision
from act_iace.training.checkpoint import recover_interrupted_swaps
from act_iace.training.distributed import init_distributed, shutdown_distributed
from act_iace.training.hooks import CheckpointHook
from act_iace.training.precision import cpu_name
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.run_lock import RunLock
from act_iace.training.stop import StopRequested
from act_iace.training.trainer import Trainer


def _finite_or_none(value: float) -> float | None:
    return value if value == value and abs(value) != float("inf") else None


def run(cfg: RunConfig, run_dir: str | Path, hooks: Sequence[CheckpointHook] = ()) -> dict[str, Any]:
    """Train `cfg` into `run_dir` (continuing from `run_dir/checkpoints/last` when `cfg.resume`).

    Writes config.yaml, norm_stats.json, split.json, run.json (running -> complete | failed | interrupted,
    the last after a SIGTERM/SIGINT, with `checkpoints/last` at the step it stopped after),
    metrics.jsonl, tb/ and checkpoints/{last,best}. Returns a summary dict; re-raises any failure after
    recording it in run.json.
    """
    rd = RunDir(run_dir)
    ctx = init_distributed(cfg.train.device)
    lock = RunLock(rd.root)
    if ctx.is_main:  # before anything is written: a refused second process leaves the run untouched
        try:
            lock.acquire()
        except BaseException:
            shutdown_distributed()
            raise
    info = {
        "model": cfg.model.name,
        "task": cfg.task.name,
        "seed": cfg.seed,
        "profile": cfg.train.profile,
        "world_size": ctx.world_size,
        "device": str(ctx.device),
        "host": socket.gethostname(),
    }
    try:
        if ctx.is_main:
            rd.root.mkdir(parents=True, exist_ok=True)
            remove_stale_temporaries(rd.root)
            recover_interrupted_swaps(rd.checkpoints)
            if not cfg.resume:
                saved = {**cfg.resolved, "resume": None}
                atomic_write_text(rd.root / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(saved)))
                info["started"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
                info["code"] = source_revision()  # the commit that trained it (None outside a checkout)
                info["cpu"] = cpu_name()  # and its bf16 units: what decides "precision" and most of the speed
            else:
                info["code_at_resume"] = source_revision()
                info["cpu_at_resume"] = cpu_name()
            rd.write_run_json("running", **info)
        trainer = Trainer(cfg, rd, ctx, hooks)
        if ctx.is_main:
            if cfg.resume:
                rd.truncate_metrics(trainer.progress.step)
            atomic_write_text(rd.root / "norm_stats.json", trainer.data.norm_stats.to_json() + "\n")
            trainer.data.split.save(rd.root / "split.json")
            rd.write_run_json(
                "running",
                step=trainer.progress.step,
                total_steps=trainer.total_steps,
                precision=trainer.precision,
            )
        summary = trainer.fit()
        if ctx.is_main:
            rd.write_run_json(
                "complete",
                step=summary["step"],
                epoch=summary["epoch"],
                best_step=summary["best_step"],
                best_val_loss=_finite_or_none(summary["best_val_loss"]),
                train_wall_s=summary["train_wall_s"],  # inside fit(), summed over resumes, pauses left out
                train_paused_s=summary["train_paused_s"],
                error=None,
            )
        return summary
    except StopRequested as err:  # checkpoints/last holds the step it stopped after
        if ctx.is_main:
            rd.write_run_json(
                "interrupted",
                step=err.step,
                train_wall_s=round(trainer.progress.train_wall_s, 2),
                train_paused_s=round(trainer.progress.train_paused_s, 2),
                error=None,
                stopped_by=signal.Signals(err.signum).name,
            )
        raise
    except BaseException as err:
        if ctx.is_main:
            message = f"{type(err).__name__}: {err}".splitlines()[0] if str(err) else type(err).__name__
            rd.write_run_json("failed", error=message)
        raise
    finally:
        lock.release()
        shutdown_distributed()
