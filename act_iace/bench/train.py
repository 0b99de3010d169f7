"""Training throughput: this project's trainer (every model, with and without the feature cache) against an
in-run baseline loop built the way the original ACT trains.

    python -m act_iace.bench train [--steps 15] [--models act,iace_split] [--threads 2] [--episodes 4] ...

Config for every subject (the issue's): hidden 256, feed-forward 1024, 4 encoder layers, chunk 100, batch 8,
120x160 images; `act` and the baseline see one camera (cam_high); the per-arm models need both wrist
cameras and see those two (reported as `cameras`). Same synthetic HDF5 episodes for everyone.

Baseline ("original ACT"): a Dataset that opens the HDF5 file and reads one frame per sample (float images
built in the loader), `act` with dec_layers=7 of which only the first feeds the head (a forward hook on
decoder layer 0, normed by the decoder's final norm, as ACT's `hs[0]`; the first layer's zero target
computed in full), the fp32 backbone trained end to end, torch's dropout (`fast_dropout=False`), and the
L1 averaged over padded steps too. Ours: `act_iace.training.Trainer.train_step` on the in-memory episode
cache; "+cache" = frozen backbone + cached features (not the same function: frozen).

Reported per subject: samples/s (end to end: loader + step; also the median step time, less sensitive to
load bursts on a shared machine), loss/L1 over the first and last 3 steps,
FLOPs per step (torch FlopCounterMode, forward + backward), achieved GFLOP/s and its fraction of the fp32
matmul peak measured in this run. Prints one JSON object; never fails on a time.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset
from torch.utils.flop_counter import FlopCounterMode

from act_iace.config import TaskConfig, TrainConfig
from act_iace.data.episode import write_episode
from act_iace.models import MODELS, ModelConfig, build_model, gaussian_kl
from act_iace.training.distributed import DistContext
from act_iace.training.optim import OptimConfig
from act_iace.training.run_config import RunConfig
from act_iace.training.run_dir import RunDir
from act_iace.training.trainer import Trainer
from aloha_spec import CAMERAS as ALOHA_CAMERAS

ALL_CAMERAS = list(ALOHA_CAMERAS)
MODEL_KW = dict(hidden_dim=256, dim_feedforward=1024, nheads=8, enc_layers=4, chunk_size=100)


def write_dataset(directory: Path, episodes: int, length: int, hw: tuple[int, int], seed: int = 0) -> None:
    """Smooth 14-d trajectories; images whose colour and a moving bar follow the state (uncompressed)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, length, dtype=np.float32)[:, None]
    cols = np.arange(hw[1])[None, None, :]
    for e in range(episodes):
        qpos = np.sin(2 * np.pi * t + rng.uniform(0, np.pi, (1, 14))).astype(np.float32)
        action = np.concatenate([qpos[1:], qpos[-1:]])
        base = ((qpos[:, :3] + 1) * 100).astype(np.uint8)
        bar = (((qpos[:, 3:4] + 1) / 2 * (hw[1] - 8)).astype(int))[:, :, None]  # (T, 1, 1)
        mask = (cols >= bar) & (cols < bar + 8)  # (T, 1, W)
        frames = np.broadcast_to(base[:, None, None, :], (length, *hw, 3)).copy()
        frames[np.broadcast_to(mask, (length, *hw))] = 255
        images = {cam: frames for cam in ALL_CAMERAS}
        write_episode(
            directory / f"episode_{e}.hdf5", qpos=qpos, qvel=np.zeros_like(qpos), action=action, images=images
        )


def matmul_peak_gflops(n: int = 2048, reps: int = 5) -> float:
    a, b = torch.randn(n, n), torch.randn(n, n)
    torch.matmul(a, b)
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        torch.matmul(a, b)
        best = min(best, time.perf_counter() - t0)
    return 2 * n**3 / best / 1e9


class ACTStyleDataset(Dataset):
    """The original ACT's access pattern: open the file and read one timestep's frames per sample."""

    def __init__(
        self, paths: list[Path], cameras: list[str], episode_len: int, stats: dict[str, np.ndarray]
    ) -> None:
        self.paths, self.cameras, self.episode_len, self.stats = paths, cameras, episode_len, stats
        self.index = []
        for e, p in enumerate(paths):
            with h5py.File(p, "r") as f:
                self.index += [(e, t) for t in range(f["/action"].shape[0])]

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, i: int):
        e, t = self.index[i]
        with h5py.File(self.paths[e], "r") as f:
            qpos = f["/observations/qpos"][t]
            images = np.stack([f[f"/observations/images/{c}"][t] for c in self.cameras])
            action = f["/action"][t:]
        padded = np.zeros((self.episode_len, action.shape[1]), np.float32)
        padded[: len(action)] = action
        is_pad = np.arange(self.episode_len) >= len(action)
        s = self.stats
        image = torch.from_numpy(images).float().div(255.0).permute(0, 3, 1, 2)
        return (
            image,
            torch.from_numpy((qpos - s["qm"]) / s["qs"]).float(),
            torch.from_numpy((padded - s["am"]) / s["as"]).float(),
            torch.from_numpy(is_pad),
        )


class ACTStyleLoop:
    """ACT's training step: 7 decoder layers computed, layer 0 used, padded-step L1 average, fp32."""

    def __init__(self, paths: list[Path], cameras: list[str], args: argparse.Namespace) -> None:
        with h5py.File(paths[0], "r") as f:
            episode_len = max(f["/action"].shape[0], MODEL_KW["chunk_size"])  # ACT pads to the episode length
        q = np.concatenate([h5py.File(p, "r")["/observations/qpos"][()] for p in paths])
        a = np.concatenate([h5py.File(p, "r")["/action"][()] for p in paths])
        stats = {
            "qm": q.mean(0),
            "qs": np.maximum(q.std(0), 1e-2),
            "am": a.mean(0),
            "as": np.maximum(a.std(0), 1e-2),
        }
        self.loader = DataLoader(
            ACTStyleDataset(paths, cameras, episode_len, stats),
            batch_size=args.batch_size,
            shuffle=True,
            num_workers=args.workers,
            generator=torch.Generator().manual_seed(0),
        )
        torch.manual_seed(0)
        self.cfg = ModelConfig(
            name="act",
            camera_names=cameras,
            dec_layers=7,
            pretrained_backbone=False,
            fast_dropout=False,
            **MODEL_KW,
        )
        self.model = build_model(self.cfg)
        decoder = self.model.decoders[0]
        decoder.zero_target_shortcut = False  # ACT feeds the first layer a zero tensor and computes it all
        captured = {}
        decoder.layers[0].register_forward_hook(lambda m, i, o: captured.__setitem__("h", o))
        decoder.register_forward_hook(lambda m, i, o: m.norm(captured["h"]))  # ACT's hs[0]
        # ACT's optimizer: torch's default AdamW (per-tensor loop on CPU), backbone and rest groups
        groups = [
            [p for n, p in self.model.named_parameters() if p.requires_grad and ("backbone" in n) == bb]
            for bb in (False, True)
        ]
        defaults = OptimConfig(lr=args.lr, lr_backbone=args.lr)
        self.optimizer = torch.optim.AdamW(
            [{"params": groups[0]}, {"params": groups[1], "lr": args.lr}],
            lr=args.lr,
            betas=defaults.betas,
            weight_decay=defaults.weight_decay,
        )
        self.k = self.cfg.chunk_size

    def batches(self):
        while True:
            yield from self.loader

    def step(self, batch) -> dict[str, float]:
        image, qpos, action, is_pad = batch
        action, is_pad = action[:, : self.k], is_pad[:, : self.k]
        out = self.model(qpos, images=image, actions=action, is_pad=is_pad)
        l1 = ((out.actions - action).abs() * ~is_pad.unsqueeze(-1)).mean()  # padded steps in the mean
        kl = gaussian_kl(out.mu, out.logvar)
        loss = l1 + self.cfg.kl_weight * kl
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        return {"train/loss": float(loss.detach()), "train/l1": float(l1.detach())}


class OurLoop:
    """`Trainer.train_step` over the trainer's own loader (episode cache, optional feature cache)."""

    def __init__(
        self, model: str, cache: bool, data_dir: Path, run_dir: Path, args: argparse.Namespace
    ) -> None:
        cameras = ["cam_left_wrist", "cam_right_wrist"] if MODELS[model].needs_wrist_cameras else ["cam_high"]
        torch.manual_seed(0)
        cfg = RunConfig(
            model=ModelConfig(
                name=model, camera_names=cameras, pretrained_backbone=False, freeze_backbone=cache, **MODEL_KW
            ),
            optim=OptimConfig(lr=args.lr, lr_backbone=args.lr),
            task=TaskConfig(
                name="bench",
                dataset_dir=str(data_dir),
                cameras=tuple(cameras),
                image_size=(120, 160),
                stride=args.stride,
            ),
            train=TrainConfig(
                batch_size=args.batch_size,
                max_steps=10**6,
                val_fraction=0.0,
                num_workers=args.workers,
                feature_cache=cache,
                progress=False,
                device="cpu",
            ),
        )
        t0 = time.perf_counter()
        self.trainer = Trainer(cfg, RunDir(run_dir), DistContext())
        self.setup_s = time.perf_counter() - t0
        self.cameras = cameras

    def batches(self):
        self.trainer.sampler.set_position(0, 0)
        while True:
            yield from self.trainer.loader

    def step(self, batch) -> dict[str, float]:
        return self.trainer.train_step(batch)


class Subject:
    """One loop under test: warmed up, FLOP-counted once, then stepped round-robin with the others."""

    def __init__(self, loop, args: argparse.Namespace, flush_denormal: bool) -> None:
        self.loop, self.it, self.flush_denormal = loop, loop.batches(), flush_denormal
        torch.set_flush_denormal(flush_denormal)
        for _ in range(args.warmup):
            loop.step(next(self.it))
        with FlopCounterMode(display=False) as counter:
            loop.step(next(self.it))
        self.flops = counter.get_total_flops()
        self.seconds, self.losses, self.l1s, self.step_s = 0.0, [], [], []

    def step(self) -> None:
        torch.set_flush_denormal(self.flush_denormal)  # process-wide flag: set it for this subject
        t0 = time.perf_counter()
        m = self.loop.step(next(self.it))  # end to end: the loader's batch is part of the step
        self.step_s.append(time.perf_counter() - t0)
        self.seconds += self.step_s[-1]
        self.losses.append(m["train/loss"])
        self.l1s.append(m["train/l1"])

    def report(self, batch_size: int, peak: float) -> dict:
        n = len(self.losses)
        gflops = self.flops * n / self.seconds / 1e9
        return {
            "samples_per_s": round(n * batch_size / self.seconds, 3),
            "s_per_step": round(self.seconds / n, 4),
            "median_s_per_step": round(float(np.median(self.step_s)), 4),  # robust to load bursts
            "gflop_per_step": round(self.flops / 1e9, 2),
            "gflop_per_s": round(gflops, 2),
            "fraction_of_peak": round(gflops / peak, 3),
            "loss_first3": round(float(np.mean(self.losses[:3])), 4),
            "loss_last3": round(float(np.mean(self.losses[-3:])), 4),
            "l1_first3": round(float(np.mean(self.l1s[:3])), 4),
            "l1_last3": round(float(np.mean(self.l1s[-3:])), 4),
        }


def trainable_backbone(model: torch.nn.Module) -> list[str]:
    """Backbone parameters that train (ModelConfig.backbone_trainable; by default ACT's layer2-4)."""
    return [n for n, p in model.backbone.named_parameters() if p.requires_grad]


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench train", description=__doc__.splitlines()[0])
    p.add_argument("--models", default="act,iace_single,iace_split,noiace_single,noiace_split")
    p.add_argument("--steps", type=int, default=10, help="timed steps per subject (loss reported over these)")
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--episodes", type=int, default=4)
    p.add_argument("--length", type=int, default=160, help="50 Hz steps per episode")
    p.add_argument("--stride", type=int, default=2)
    p.add_argument("--workers", type=int, default=1, help="DataLoader workers for every subject (ACT used 1)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--lr", type=float, default=1e-4)
    p.add_argument("--no-cache-runs", action="store_true", help="skip the feature-cache subjects")
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    models = [m for m in args.models.split(",") if m]
    peak = matmul_peak_gflops()
    out: dict = {
        "config": {
            **MODEL_KW,
            "batch_size": args.batch_size,
            "image_size": [120, 160],
            "steps": args.steps,
            "episodes": args.episodes,
            "length_50hz": args.length,
            "threads": args.threads,
            "workers": args.workers,
            "lr": args.lr,
            "cpu_count": os.cpu_count(),
            "backbone_trained": "layer2-4 (conv1/layer1 frozen, as ACT/DETR); +cache: none",
            "backbone_trainable_params": None,
        },
        "matmul_peak_gflop_per_s": round(peak, 2),
        "subjects": {},
    }
    with tempfile.TemporaryDirectory(prefix="act_iace_bench_train_") as tmp:
        data = Path(tmp) / "data"
        data.mkdir()
        write_dataset(data, args.episodes, args.length, (120, 160))
        paths = sorted(data.glob("episode_*.hdf5"))
        baseline = ACTStyleLoop(paths, ["cam_high"], args)
        baseline_trainable = trainable_backbone(baseline.model)
        # the original ACT leaves denormal floats on (slow Adam moments on CPUs); ours flushes them
        subjects = {"baseline_original_act": Subject(baseline, args, flush_denormal=False)}
        meta = {"baseline_original_act": {"cameras": ["cam_high"], "dec_layers_computed": 7}}
        out["config"]["backbone_trainable_params"] = len(baseline_trainable)
        for model in models:
            for cache in (False, True) if not args.no_cache_runs else (False,):
                name = f"{model}+cache" if cache else model
                loop = OurLoop(model, cache, data, Path(tmp) / name, args)
                if not cache and trainable_backbone(loop.trainer.policy.model) != baseline_trainable:
                    raise RuntimeError(f"bench train: {name} trains other backbone layers than the baseline")
                subjects[name] = Subject(loop, args, flush_denormal=loop.trainer.cfg.train.flush_denormal)
                meta[name] = {"cameras": loop.cameras, "setup_s": round(loop.setup_s, 2)}
        for _ in range(
            args.steps
        ):  # round-robin, so load changes on a shared machine hit every subject alike
            for subject in subjects.values():
                subject.step()
        for name, subject in subjects.items():
            out["subjects"][name] = {**subject.report(args.batch_size, peak), **meta[name]}
            if isinstance(subject.loop, OurLoop):
                subject.loop.trainer.logger.close()
    subjects = out["subjects"]
    ref = subjects["baseline_original_act"]["samples_per_s"]
    out["ratio_vs_baseline"] = {
        k: round(v["samples_per_s"] / ref, 2) for k, v in subjects.items() if k != "baseline_original_act"
    }
    ref_median = subjects["baseline_original_act"]["median_s_per_step"]
    out["ratio_vs_baseline_median_step"] = {
        k: round(ref_median / v["median_s_per_step"], 2)
        for k, v in subjects.items()
        if k != "baseline_original_act"
    }
    if "act" in subjects:
        # the work the baseline's function needs (ours, act without cache) per baseline second
        useful = subjects["act"]["gflop_per_step"] / subjects["baseline_original_act"]["s_per_step"]
        out["baseline_useful_gflop_per_s"] = round(useful, 2)
    print(json.dumps(out, indent=1))
