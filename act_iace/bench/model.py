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
from act_iace.policy import ExecutionConfig, Policy

CAMERAS = ["cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist"]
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


def _time_train(policy: Policy, batch: dict, steps: int, device: torch.device) -> float:
    opt = torch.optim.AdamW(policy.parameters(), lr=1e-5, weight_decay=1e-4)
    policy.train()
    times = []
    for _ in range(steps + 1):  # the first step is warm-up (allocations, lazy AdamW state)
        _sync(device)
        t0 = time.perf_counter()
        loss, _ = policy.compute_loss(batch)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        _sync(device)
        times.append(time.perf_counter() - t0)
    return float(np.median(times[1:]))


def _time_inference(policy: Policy, batch: dict, steps: int, device: torch.device) -> float:
    obs = {"qpos": batch["qpos"][:1], "images": batch["images"][:1]}
    policy.reset()
    times = []
    for _ in range(steps + 1):
        _sync(device)
        t0 = time.perf_counter()
        policy.select_action(obs)  # returns a host array: includes the device -> host copy
        times.append(time.perf_counter() - t0)
    return float(np.median(times[1:])) * 1e3


def bench_model(name: str, config: str, args: argparse.Namespace, device: torch.device) -> dict:
    overrides, hw = CONFIGS[config]
    cfg = ModelConfig(name=name, camera_names=CAMERAS, pretrained_backbone=False, **overrides)
    torch.manual_seed(0)
    policy = Policy(cfg, _stats(cfg.state_dim), ExecutionConfig(mode="ensemble")).to(device)
    steps = args.paper_steps if config == "paper" else args.steps
    batch_size = args.paper_batch if config == "paper" else args.batch
    batch = _batch(cfg, hw, batch_size, device)
    return {
        "params": count_parameters(policy.model),
        "batch": batch_size,
        "train_step_s": _time_train(policy, batch, steps, device),
        "inference_ms_per_step": _time_inference(policy, batch, args.infer_steps, device),
    }


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench model")
    p.add_argument("--models", default=",".join(MODELS), help="comma-separated registry names")
    p.add_argument("--skip-paper", action="store_true", help="skip the (slow on CPU) paper config")
    p.add_argument("--steps", type=int, default=2, help="timed training steps, cpu config")
    p.add_argument("--paper-steps", type=int, default=1, help="timed training steps, paper config")
    p.add_argument("--batch", type=int, default=2, help="training batch, cpu config")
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
        for name in names:
            results[name][config] = bench_model(name, config, args, device)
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
        "configs": {c: {"overrides": CONFIGS[c][0], "image_hw": CONFIGS[c][1], "cameras": CAMERAS} for c in configs},
        "defaults": dataclasses.asdict(ModelConfig(camera_names=CAMERAS)),
        "models": results,
    }
    print(json.dumps(out, indent=2))
