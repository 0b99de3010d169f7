"""Model zoo benchmark: params, training-step time and per-control-step latency of every model.

    python -m act_iace.bench model [--skip-paper] [--device cuda] [--models act,iace_split] ...

Training step = Policy.compute_loss (normalisation, forward with CVAE, L1 + KL) + backward + AdamW step.
Latency = Policy.select_action at batch 1 in temporal-ensembling mode (forward + ensembler bookkeeping).
Two configs: "cpu" (hidden 256, ff 1024, 4 enc layers, chunk 100, 4 cameras 120x160) and "paper" (the
defaults: hidden 512, ff 3200, chunk 100, 4 cameras 480x640). Each model is also reported as a ratio to
`act` measured in the same process. Prints one JSON object; never fails on a time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import numpy as np
import torch

from act_iace.data.normalize import NormStats
from act_iace.models import MODELS, ModelConfig, count_parameters
from act_iace.policy import PAPER_EXECUTION, Policy
from aloha_spec import CAMERAS as ALOHA_CAMERAS

CAMERAS = list(ALOHA_CAMERAS)
CONFIGS = {
    "cpu": (dict(hidden_dim=256, dim_feedforward=1024, nheads=8, enc_layers=4, chunk_size=100), (120, 160)),
    "paper": ({}, (480, 640)),
}


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _stats(dim: int) -> NormStats:
    ones, zeros = np.ones(dim, np.float32), np.zeros(dim, np.float32)
    return NormStats(qpos_mean=zeros, qpos_std=ones, action_mean=zeros, action_std=ones)


def _batch(cfg: ModelConfig, hw: tuple[int, int], b: int, device: torch.device) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    out = {
        "qpos": torch.randn(b, cfg.state_dim, generator=g),
        "images": torch.randint(0, 256, (b, len(cfg.camera_names), 3, *hw), dtype=torch.uint8, generator=g),
        "action": torch.randn(b, cfg.chunk_size, cfg.state_dim, generator=g),
        "is_pad": torch.zeros(b, cfg.chunk_size, dtype=torch.bool),
    }
    return {k: v.to(device) for k, v in out.items()}


class _Subject:
    """One model under test: its policy, optimiser and inputs, timed one step at a time."""

    def __init__(self, name: str, config: str, batch_size: int, device: torch.device) -> None:
        overrides, hw = CONFIGS[config]
        cfg = ModelConfig(name=name, camera_names=CAMERAS, pretrained_backbone=False, **overrides)
        torch.manual_seed(0)
        self.policy = Policy(cfg, _stats(cfg.state_dim), PAPER_EXECUTION).to(device)
        self.opt = torch.optim.AdamW(self.policy.parameters(), lr=1e-5, weight_decay=1e-4)
        self.batch = _batch(cfg, hw, batch_size, device)
        self.obs = {"qpos": self.batch["qpos"][:1], "images": self.batch["images"][:1]}
        self.device, self.batch_size = device, batch_size
        self.train_s: list[float] = []
        self.infer_s: list[float] = []

    def train_step(self) -> None:
        self.policy.train()
        _sync(self.device)
        t0 = time.perf_counter()
        loss, _ = self.policy.compute_loss(self.batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        _sync(self.device)
        self.train_s.append(time.perf_counter() - t0)

    def control_step(self) -> None:
        t0 = time.perf_counter()
        self.policy.select_action(self.obs)  # returns a host array: includes the device -> host copy
        self.infer_s.append(time.perf_counter() - t0)

    def result(self) -> dict:
        # The first of each is warm-up (allocations, lazy AdamW state, first ensembler buffers).
        return {
            "params": count_parameters(self.policy.model),
            "batch": self.batch_size,
            "train_step_s": float(np.median(self.train_s[1:])),
            "inference_ms_per_step": float(np.median(self.infer_s[1:])) * 1e3,
        }


def bench_config(names: list[str], config: str, args: argparse.Namespace, device: torch.device) -> dict:
    """Time every model at one config. The small cpu config interleaves the models step by step, so
    load from other processes hits them alike; the paper config holds one model at a time (memory)."""
    steps = args.paper_steps if config == "paper" else args.steps
    batch_size = args.paper_batch if config == "paper" else args.batch
    results = {}
    groups = [names] if config == "cpu" else [[n] for n in names]
    for group in groups:
        subjects = {n: _Subject(n, config, batch_size, device) for n in group}
        for _ in range(steps + 1):
            for s in subjects.values():
                s.train_step()
        for s in subjects.values():
            s.policy.reset()
        for _ in range(args.infer_steps + 1):
            for s in subjects.values():
                s.control_step()
        results.update({n: s.result() for n, s in subjects.items()})
        del subjects
    return results


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench model")
    p.add_argument("--models", default=",".join(MODELS), help="comma-separated registry names")
    p.add_argument("--skip-paper", action="store_true", help="skip the (slow on CPU) paper config")
    p.add_argument("--steps", type=int, default=3, help="timed training steps, cpu config")
    p.add_argument("--paper-steps", type=int, default=1, help="timed training steps, paper config")
    p.add_argument("--batch", type=int, default=8, help="training batch, cpu config (the paper: 8)")
    p.add_argument("--paper-batch", type=int, default=1, help="training batch, paper config (paper: 8)")
    p.add_argument("--infer-steps", type=int, default=3, help="timed select_action calls per model")
    p.add_argument("--device", default="cpu")
    args = p.parse_args(argv)
    names = [n for n in args.models.split(",") if n]
    unknown = [n for n in names if n not in MODELS]
    if unknown:
        p.error(f"--models: unknown {unknown}; known: {', '.join(MODELS)}")
    device = torch.device(args.device)
    configs = ["cpu"] if args.skip_paper else ["cpu", "paper"]
    results: dict[str, dict] = {n: {} for n in names}
    for config in configs:
        for name, r in bench_config(names, config, args, device).items():
            results[name][config] = r
    if "act" in results:
        for name in names:
            for config in configs:
                r, ref = results[name][config], results["act"][config]
                r["train_step_vs_act"] = r["train_step_s"] / ref["train_step_s"]
                r["inference_vs_act"] = r["inference_ms_per_step"] / ref["inference_ms_per_step"]
    out = {
        "benchmark": "model",
        "device": torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu",
        "torch_threads": torch.get_num_threads(),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "configs": {
            c: {"overrides": CONFIGS[c][0], "image_hw": CONFIGS[c][1], "cameras": CAMERAS} for c in configs
        },
        "defaults": dataclasses.asdict(ModelConfig(camera_names=CAMERAS)),
        "models": results,
    }
    print(json.dumps(out, indent=2))
