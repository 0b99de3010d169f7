"""One trainer for every zoo member (`runner.run(cfg, run_dir)` drives it).

Order of one step (the resume guarantee depends on it): forward -> non-finite check (all ranks) ->
backward -> clip -> optimizer + scheduler step -> EMA update (`train.ema_decay`; it only reads the
weights) -> log -> validate (eval mode: z = mu, no dropout, no RNG draws) -> checkpoint -> stop if a
SIGTERM/SIGINT came (`stop.py`: `checkpoints/last` is then written at this step). `checkpoints/last`
stores weights, optimizer, scheduler, every RNG, the data position (epoch, samples of it consumed) and
the EMA, so a killed run resumed from it replays exactly what the uninterrupted run would have done (CPU,
same seed, same world size).
"""

from __future__ import annotations

import math
import random
import signal
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn.parallel import DistributedDataParallel
from tqdm import tqdm

from act_iace.atomic import atomic_write_json
from act_iace.data.augment import random_shift
from act_iace.data.loader import BatchLoader
from act_iace.kill_points import kill_point
from act_iace.policy import EMA_DIR, Policy
from act_iace.training.checkpoint import read_train_state, resolve_checkpoint, write_checkpoint
from act_iace.training.data_setup import TrainData, build_data
from act_iace.training.distributed import DistContext, all_reduce_mean, broadcast_flag
from act_iace.training.ema import WeightEMA
from act_iace.training.feature_cache import FeatureCache
from act_iace.training.hooks import CheckpointHook
from act_iace.training.logger import MetricsLogger
from act_iace.training.optim import build_optimizer, build_scheduler, load_optimizer_state
from act_iace.training.pause_clock import PauseClock
from act_iace.training.precision import autocast, training_precision
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.sampler import ResumableSampler
from act_iace.training.state_io import rng_state, set_rng_state
from act_iace.training.stop import StopOnSignal, StopRequested


def seed_everything(seed: int) -> None:
    """Seed python, numpy and torch (CPU and CUDA) global generators."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


SNAPSHOT_FILE = "train_time.json"


class NonFiniteLossError(RuntimeError):
    """Raised when the loss is NaN/inf; the last good checkpoint is kept."""


@dataclass
class Progress:
    step: int = 0
    epoch: int = 0
    epoch_pos: int = 0  # samples of this rank's share of `epoch` already consumed
    best_val: float = math.inf
    best_step: int = -1
    world_size: int = 1
    train_wall_s: float = 0.0  # seconds inside fit(), every process of this run summed, pauses left out
    train_paused_s: float = 0.0  # seconds inside fit() the process was stopped (SIGSTOP, Ctrl-Z)


class _LossModule(nn.Module):
    """What DDP wraps: forward(batch) = policy.compute_loss(batch), so gradients sync on backward."""

    def __init__(self, policy: Policy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        return self.policy.compute_loss(batch)


class Trainer:
    def __init__(
        self, cfg: RunConfig, run_dir: RunDir, ctx: DistContext, hooks: Sequence[CheckpointHook] = ()
    ) -> None:
        self.cfg, self.dir, self.ctx, self.hooks = cfg, run_dir, ctx, list(hooks)
        t = cfg.train
        seed_everything(cfg.seed)
        # cuDNN: benchmark off alone still lets it pick non-deterministic (atomic-add) kernels
        torch.backends.cudnn.benchmark = not t.deterministic
        torch.backends.cudnn.deterministic = t.deterministic
        if ctx.device.type == "cpu":
            torch.set_flush_denormal(t.flush_denormal)  # process-wide; x86 SSE3 / ARM, else a no-op
        resume_from = resolve_checkpoint(run_dir.last) if cfg.resume else None
        self.data: TrainData = build_data(cfg, run_dir.root if resume_from else None)
        if resume_from is not None:
            self.policy = Policy.load(resume_from)
        else:
            trained_on = {"seed": cfg.seed, "demo_seeds": self.data.demo_seeds}
            self.policy = Policy(
                cfg.model, self.data.norm_stats, observation=self.data.observation, trained_on=trained_on
            )
        self.policy.to(ctx.device)
        self.cuda = ctx.device.type == "cuda"
        self.precision = training_precision(ctx.device, t.amp)
        if t.channels_last:  # NHWC convolutions: faster with cuDNN and with oneDNN on CPUs
            self.policy.model.backbone.to(memory_format=torch.channels_last)
        if self.cuda and t.compile:
            self.policy.model.compile()
        self.features = None
        if t.feature_cache:
            self.features = FeatureCache.build(
                self.policy.model.image_features,
                self.data.frames,
                device=ctx.device,
                dtype=t.feature_cache_dtype,
                progress=t.progress and ctx.is_main,
            )
            self.data.skip_images()  # the loader then copies no frames (features come from the cache)
        self.loss_module: nn.Module = _LossModule(self.policy)
        if ctx.distributed:
            ids = [ctx.device.index] if self.cuda else None
            self.loss_module = DistributedDataParallel(
                self.loss_module, device_ids=ids, find_unused_parameters=t.ddp_find_unused_parameters
            )
        self.sampler = ResumableSampler(
            self.data.train, num_replicas=ctx.world_size, rank=ctx.rank, shuffle=True, seed=cfg.seed
        )
        self.loader = self._loader(self.data.train, self.sampler)
        self.val_loader: BatchLoader | None = None  # built on first validation
        self.steps_per_epoch = math.ceil(self.sampler.num_samples / t.batch_size)
        epoch_steps = t.epochs * self.steps_per_epoch if t.epochs is not None else math.inf
        self.total_steps = int(min(epoch_steps, t.max_steps if t.max_steps is not None else math.inf))
        self.optimizer = build_optimizer(self.policy, cfg.optim)
        self.scheduler = build_scheduler(self.optimizer, t, self.total_steps)
        # beside the raw weights, never in their way: it draws no random number and writes no parameter
        self.ema = None if t.ema_decay is None else WeightEMA(self.policy.model, t.ema_decay, t.ema_power)
        self.progress = Progress(world_size=ctx.world_size)
        if resume_from is not None:
            self._load_train_state(resume_from)
        if resume_from is None:  # the training stream of each rank, independent of how many inits ran
            seed_everything(cfg.seed + 1 + 1000003 * ctx.rank)
        self.logger = MetricsLogger(
            run_dir, ctx.is_main, purge_step=self.progress.step if resume_from else None
        )

    # ---- data ----------------------------------------------------------------------------------
    def _loader(self, dataset, sampler) -> BatchLoader:
        t = self.cfg.train  # threads gathering from the decoded cache: no RNG, no worker processes
        return BatchLoader(
            dataset, t.batch_size, sampler, workers=t.num_workers, pin_memory=self.cuda and t.pin_memory
        )

    def _to_device(self, batch: dict[str, Any], augment: bool = False) -> dict[str, Any]:
        dev = self.ctx.device
        out = {k: v.to(dev, non_blocking=True) for k, v in batch.items() if k != "images"}
        if self.features is not None:
            out["features"] = self.features.lookup(batch["frame"]).to(dev, non_blocking=True)
        else:
            images = batch["images"].to(dev, non_blocking=True)
            if augment and self.cfg.train.augment_shift:  # its output is already channels-last
                images = random_shift(images, self.cfg.train.augment_shift)
            elif self.cfg.train.channels_last:  # NHWC per image: (B, N, 3, H, W) with C innermost
                images = images.permute(0, 1, 3, 4, 2).contiguous().permute(0, 1, 4, 2, 3)
            out["images"] = images
        return out

    def _autocast(self):
        return autocast(self.ctx.device, self.precision)

    # ---- state ---------------------------------------------------------------------------------
    def _train_state(self) -> dict[str, Any]:
        rng = rng_state()
        if self.ctx.distributed:
            gathered: list[Any] = [None] * self.ctx.world_size
            torch.distributed.all_gather_object(gathered, rng)  # in transit only; stored as tensors + JSON
            rng = gathered
        else:
            rng = [rng]
        state = {
            "progress": asdict(self.progress),
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "rng": rng,
        }
        if self.ema is not None:
            state["ema"] = self.ema.state_dict()
        return state

    def _load_train_state(self, checkpoint: Path) -> None:
        state = read_train_state(checkpoint)
        load_optimizer_state(self.optimizer, state["optimizer"])
        self.scheduler.load_state_dict(state["scheduler"])
        if self.ema is not None:
            self.ema.load_state_dict(state.get("ema"), checkpoint)
        self.progress = Progress(**state["progress"])
        rngs = state["rng"]
        if self.progress.world_size != self.ctx.world_size or len(rngs) != self.ctx.world_size:
            # another world size splits the data differently: restart the interrupted epoch's remainder fresh
            self.progress.epoch_pos, self.progress.world_size = 0, self.ctx.world_size
            seed_everything(self.cfg.seed + 1 + 1000003 * self.ctx.rank + self.progress.step)
        else:
            set_rng_state(rngs[self.ctx.rank])

    def save_last(self, hooks: bool = True) -> Path:
        """Write `checkpoints/last`; then the checkpoint hooks, unless `hooks` is False (a stop on a signal
        saves at any step, and a hook, e.g. scoring by sim success, is not what a stopping job should run)."""
        state = self._train_state()  # collective under DDP: every rank calls it
        if not self.ctx.is_main:
            return self.dir.last
        path = write_checkpoint(self.dir.last, self.save_policies, state)
        for hook in self.hooks if hooks else ():
            score = hook(self.progress.step, path)
            if score is not None:
                self.logger.log(self.progress.step, {"hook/score": score})
        return path

    def save_policies(self, directory: Path) -> None:
        """The policy into `directory`; with an EMA also the averaged policy into `directory/ema/`."""
        self.policy.save(directory)
        if self.ema is not None:
            state = self.ema.averaged_state(self.policy.model)
            self.policy.save(directory / EMA_DIR, state=state, averaging=self.ema.describe())

    def save_best(self) -> None:
        if self.ctx.is_main:
            write_checkpoint(self.dir.best, self.save_policies)

    def save_snapshot(self) -> None:
        """checkpoints/step_<N>/: the policy alone, plus the training time it took (learning curves)."""
        if self.ctx.is_main:
            p = self.progress
            timing = {"step": p.step, "train_wall_s": round(p.train_wall_s, 2), "precision": self.precision}

            def save(directory: Path) -> None:
                self.save_policies(directory)
                atomic_write_json(directory / SNAPSHOT_FILE, timing)

            write_checkpoint(self.dir.checkpoints / f"step_{p.step:06d}", save)

    # ---- steps ---------------------------------------------------------------------------------
    def train_step(self, batch: dict[str, Any]) -> dict[str, float]:
        self.loss_module.train()
        with self._autocast():
            loss, parts = self.loss_module(self._to_device(batch, augment=True))
        bad = broadcast_flag(not bool(torch.isfinite(loss.detach()).item()), self.ctx)
        if bad:
            values = {k: float(v) for k, v in parts.items()}
            raise NonFiniteLossError(
                f"non-finite loss at step {self.progress.step + 1} (epoch {self.progress.epoch}): {values}; "
                f"stopped, kept the last good checkpoint {self.dir.last}"
            )
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        out = {f"train/{k}": float(v) for k, v in parts.items()}
        if self.cfg.train.grad_clip is not None:
            params = [p for p in self.policy.parameters() if p.requires_grad]
            out["train/grad_norm"] = float(torch.nn.utils.clip_grad_norm_(params, self.cfg.train.grad_clip))
        self.optimizer.step()
        self.scheduler.step()
        if self.ema is not None:
            self.ema.update(self.policy.model)
        return out

    @torch.no_grad()
    def validate(self) -> dict[str, float] | None:
        if len(self.data.val) == 0:
            return None
        if self.val_loader is None:
            sampler = ResumableSampler(
                self.data.val, num_replicas=self.ctx.world_size, rank=self.ctx.rank, shuffle=False
            )
            self.val_loader = self._loader(self.data.val, sampler)
        self.policy.eval()
        totals: dict[str, torch.Tensor] = {}
        count = 0
        for i, batch in enumerate(self.val_loader):
            if self.cfg.train.val_max_batches is not None and i >= self.cfg.train.val_max_batches:
                break
            with self._autocast():
                _, parts = self.policy.compute_loss(self._to_device(batch))
            n = len(batch["frame"])
            for k, v in parts.items():
                totals[k] = totals.get(k, 0.0) + v.float() * n
            count += n
        out = {f"val/{k}": float(all_reduce_mean(v / max(count, 1), self.ctx)) for k, v in totals.items()}
        first = self._first_frames_l1()
        if first is not None:
            out["val/l1_first"] = first
        self.policy.train()
        return out

    def _first_frames_l1(self) -> float | None:
        """L1 of the chunk predicted at each validation episode's first frame: where the reach is decided,
        and where the average over every step (val/l1) hides large errors. Eval mode, no RNG draws."""
        val = self.data.val
        starts = np.flatnonzero(np.isin(val.frames, val.cache.offsets[:-1]))
        if starts.size == 0 or self.ctx.distributed:  # tiny per-rank subsets would not be comparable
            return None
        with self._autocast():
            _, parts = self.policy.compute_loss(self._to_device(val.gather(starts)))
        return float(parts["l1"])

    # ---- loop ----------------------------------------------------------------------------------
    def fit(self) -> dict[str, Any]:
        """Train to `total_steps`; on SIGTERM/SIGINT save `checkpoints/last` after the step in progress and
        raise `StopRequested` (see `stop.py`)."""
        with StopOnSignal() as stop, PauseClock() as pauses:
            return self._fit(stop, pauses)

    def _fit(self, stop: StopOnSignal, pauses: PauseClock) -> dict[str, Any]:
        t, p = self.cfg.train, self.progress
        bar = tqdm(
            total=self.total_steps,
            initial=p.step,
            disable=not (t.progress and self.ctx.is_main),
            desc=f"{self.cfg.model.name}/{self.cfg.task.name}",
            dynamic_ncols=True,
        )
        tick, tick_samples, tick_paused = time.perf_counter(), 0, 0.0
        fit_start, wall_before, paused_before = tick, p.train_wall_s, p.train_paused_s
        while p.step < self.total_steps:
            self.sampler.set_position(p.epoch, p.epoch_pos)
            for batch in self.loader:
                metrics = self.train_step(batch)
                n = len(batch["frame"])
                p.step += 1
                p.epoch_pos += n
                tick_samples += n * self.ctx.world_size
                epoch_end = p.epoch_pos >= self.sampler.num_samples
                if epoch_end:
                    p.epoch, p.epoch_pos = p.epoch + 1, 0
                final = p.step >= self.total_steps
                bar.update(1)
                paused = pauses.paused_s
                p.train_paused_s = paused_before + paused
                p.train_wall_s = wall_before + time.perf_counter() - fit_start - paused
                if p.step % t.log_every_steps == 0 or final:
                    now = time.perf_counter()
                    metrics["train/lr"] = self.optimizer.param_groups[0]["lr"]
                    active = now - tick - (paused - tick_paused)  # a pause is not training time
                    metrics["train/samples_per_s"] = tick_samples / max(active, 1e-9)
                    tick, tick_samples, tick_paused = now, 0, paused
                    metrics["epoch"] = p.epoch
                    self.logger.log(p.step, metrics)
                    bar.set_postfix(loss=f"{metrics['train/loss']:.4f}")
                if self._due(t.val_every_steps, epoch_end, final):
                    val = self.validate()
                    if val is not None:
                        self.logger.log(p.step, val)
                        if val["val/loss"] < p.best_val:
                            p.best_val, p.best_step = val["val/loss"], p.step
                            self.save_best()
                if t.keep_every_steps and (p.step % t.keep_every_steps == 0 or final):
                    self.save_snapshot()
                saved = self._due(t.ckpt_every_steps, epoch_end, final)
                if saved:
                    self.save_last()
                if final:
                    break
                kill_point("train_step")  # the fault tests' SIGTERM at an exact step
                if broadcast_flag(stop.signum is not None, self.ctx):  # every rank stops at the same step
                    if not saved:
                        self.save_last(hooks=False)
                    bar.close()
                    self.logger.close()
                    raise StopRequested(stop.signum or signal.SIGTERM, p.step, str(self.dir.root))
        bar.close()
        if p.best_step < 0:  # no validation data: best is the final policy
            p.best_step = p.step
            self.save_best()
        self.logger.close()
        return {
            "step": p.step,
            "epoch": p.epoch,
            "best_step": p.best_step,
            "best_val_loss": p.best_val,
            "train_wall_s": round(p.train_wall_s, 2),
            "train_paused_s": round(p.train_paused_s, 2),
        }

    def _due(self, every: int, epoch_end: bool, final: bool) -> bool:
        return final or (every > 0 and self.progress.step % every == 0) or (every == 0 and epoch_end)
