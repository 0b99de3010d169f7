"""Device benchmark of every model at the paper config (`make gpu-check` runs it on a CUDA device).

    python -m act_iace.bench gpu [--device cuda] [--models act,iace_split] [--budget-s 150] [--tiny]

Per model: ms per training step in four variants (`eager` fp32, `bf16` autocast, `compiled` fp32,
`compiled_bf16`), each as the trainer runs it (channels-last backbone and images, the trainer's fused
AdamW param groups, normalisation + CVAE forward + L1/KL + backward + step), the peak GPU memory of each,
and ms per `select_action` at batch 1 (eager fp32, ensembling mode, as eval.py runs it). Achieved TFLOP/s
= 3 x forward FLOPs (`act_iace.models.summary`, FlopCounterMode: matmuls and convolutions) per step
time; backward counted as twice the forward, an estimate. Compiled variants run last, as far as the time
budget reaches. A variant that raises is recorded with its error and the others go on. `--tiny` is the
CPU-sized plumbing check (`experiments/gpu_check.py --dry`). Prints one JSON object; never fails on a time.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import time
from typing import Any

import numpy as np
import torch

from act_iace.bench.model import CAMERAS, CONFIGS, _batch, _stats
from act_iace.models import MODELS, ModelConfig, count_parameters
from act_iace.models.summary import model_summary
from act_iace.policy import PAPER_EXECUTION, Policy
from act_iace.training.optim import OptimConfig, build_optimizer

TINY = (dict(hidden_dim=32, dim_feedforward=64, nheads=2, enc_layers=1, local_enc_layers=1, iace_layers=1,
             dec_layers=1, chunk_size=8, latent_dim=8), (24, 32))  # fmt: skip
VARIANTS = ("eager", "bf16", "compiled", "compiled_bf16")
# Dense bf16 tensor-core peaks from NVIDIA's data sheets (TFLOP/s); matched on torch's device name.
PEAK_BF16_TFLOPS = (("H100 PCIe", 756.0), ("H100 NVL", 835.0), ("H100", 989.4), ("H200", 989.4),
                    ("GH200", 989.4), ("B200", 2250.0), ("A100", 312.0), ("L40S", 362.0))  # fmt: skip


def peak_bf16_tflops(device_name: str) -> float | None:
    """The device's dense bf16 peak, or None for a device not in the table."""
    return next((peak for key, peak in PEAK_BF16_TFLOPS if key in device_name), None)


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _peak_mib(device: torch.device) -> float | None:
    return torch.cuda.max_memory_allocated(device) / 2**20 if device.type == "cuda" else None


class _Subject:
    """One model as the trainer runs it: channels-last backbone, trainer optimizer, one fixed batch."""

    def __init__(self, cfg: ModelConfig, hw: tuple[int, int], batch: int, device: torch.device) -> None:
        torch.manual_seed(0)
        self.policy = Policy(cfg, _stats(cfg.state_dim), PAPER_EXECUTION).to(device)
        self.policy.model.backbone.to(memory_format=torch.channels_last)
        self.opt = build_optimizer(self.policy, OptimConfig())
        self.batch = _batch(cfg, hw, batch, device)
        images = self.batch["images"]  # (B, N, 3, H, W) uint8, NHWC per image as Trainer._to_device makes it
        self.batch["images"] = images.permute(0, 1, 3, 4, 2).contiguous().permute(0, 1, 4, 2, 3)
        self.obs = {"qpos": self.batch["qpos"][:1], "images": images[:1]}
        self.device = device

    def train_step(self, bf16: bool) -> float:
        self.policy.train()
        amp = torch.autocast(self.device.type, dtype=torch.bfloat16) if bf16 else contextlib.nullcontext()
        _sync(self.device)
        t0 = time.perf_counter()
        with amp:
            loss, _ = self.policy.compute_loss(self.batch)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        _sync(self.device)
        if not torch.isfinite(loss.detach()):
            raise FloatingPointError(f"non-finite loss {float(loss)}")
        return time.perf_counter() - t0

    def control_step(self) -> float:
        t0 = time.perf_counter()
        self.policy.select_action(self.obs)  # returns a host array: includes the device -> host copy
        return time.perf_counter() - t0


def _time_train(s: _Subject, bf16: bool, warmup: int, steps: int, flops: float) -> dict[str, Any]:
    if s.device.type == "cuda":
        torch.cuda.reset_peak_memory_stats(s.device)
    t0 = time.perf_counter()
    for _ in range(warmup):  # allocations, AdamW state, cuDNN plans; compilation for compiled variants
        s.train_step(bf16)
    warm_s = time.perf_counter() - t0
    times = [s.train_step(bf16) for _ in range(steps)]
    step_s = float(np.median(times))
    return {
        "train_step_ms": step_s * 1e3,
        "train_step_ms_min": min(times) * 1e3,
        "warmup_s": warm_s,
        "peak_memory_mib": _peak_mib(s.device),
        "tflops_achieved": flops / step_s / 1e12,
    }


def _time_control(s: _Subject, steps: int) -> dict[str, Any]:
    s.policy.reset()
    times = [s.control_step() for _ in range(steps + 1)][1:]  # the first call: warm-up
    return {"ms": float(np.median(times)) * 1e3, "ms_max": max(times) * 1e3}


def _guarded(fn, *args) -> dict[str, Any]:
    try:
        return fn(*args)
    except Exception as e:  # one broken variant must not hide the others' numbers
        return {"error": f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"[:500]}


def bench_models(args: argparse.Namespace, device: torch.device) -> dict[str, Any]:
    overrides, hw = TINY if args.tiny else CONFIGS["paper"]
    names = [n for n in args.models.split(",") if n]
    deadline = time.monotonic() + args.budget_s
    results: dict[str, dict[str, Any]] = {}
    cfgs = {
        n: ModelConfig(name=n, camera_names=CAMERAS, pretrained_backbone=False, **overrides) for n in names
    }
    for name, cfg in cfgs.items():  # FLOPs on the meta device: no memory, seconds
        summary = model_summary(cfg, hw, batch=args.batch)
        results[name] = {
            "params": None,
            "gflops_train_forward": summary["gflops_train_forward"],
            "gflops_inference": summary["gflops_inference"],
            "variants": {v: {"skipped": "time budget spent"} for v in VARIANTS},
        }
        if not args.compile:
            results[name]["variants"].update({v: {"skipped": "--no-compile"} for v in VARIANTS[2:]})
    # eager fp32, bf16 and select_action for every model first; compilation (slow) after, while time
    # lasts, each compiled variant on a fresh model (fp32 and bf16 graphs would share one recompile limit)
    rounds = [("eager", "bf16")] + ([("compiled",), ("compiled_bf16",)] if args.compile else [])
    for variants in rounds:
        for name, cfg in cfgs.items():
            if time.monotonic() > deadline:
                break
            r = results[name]
            s = _Subject(cfg, hw, args.batch, device)
            r["params"] = count_parameters(s.policy.model)
            if variants[0].startswith("compiled"):
                s.policy.model.compile(backend=args.compile_backend)
            for variant in variants:
                if time.monotonic() > deadline:
                    break
                flops = 3e9 * r["gflops_train_forward"]
                bf16 = variant.endswith("bf16")
                r["variants"][variant] = _guarded(_time_train, s, bf16, args.warmup, args.steps, flops)
            if variants[0] == "eager" and time.monotonic() < deadline:
                r["select_action"] = _guarded(_time_control, s, args.infer_steps)
            del s
            if device.type == "cuda":
                torch.cuda.empty_cache()
    return results


def headline(results: dict[str, Any], device_name: str) -> dict[str, Any]:
    """The one achieved-TFLOP/s figure: iace_split (else the first model) at its fastest bf16 variant."""
    name = "iace_split" if "iace_split" in results else next(iter(results), None)
    if name is None:
        return {}
    timed = {v: r for v, r in results[name]["variants"].items() if "bf16" in v and "train_step_ms" in r}
    if not timed:
        return {"model": name, "achieved_tflops": None, "why": "no bf16 variant measured"}
    variant = min(timed, key=lambda v: timed[v]["train_step_ms"])
    achieved, peak = timed[variant]["tflops_achieved"], peak_bf16_tflops(device_name)
    return {
        "model": name,
        "variant": variant,
        "train_step_ms": timed[variant]["train_step_ms"],
        "achieved_tflops": achieved,
        "peak_bf16_dense_tflops": peak,
        "fraction_of_peak": achieved / peak if peak else None,
    }


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench gpu")
    p.add_argument("--models", default=",".join(MODELS), help="comma-separated registry names")
    p.add_argument("--device", default="cuda")
    p.add_argument("--batch", type=int, default=8, help="training batch (the paper: 8)")
    p.add_argument("--warmup", type=int, default=3, help="untimed training steps per variant")
    p.add_argument("--steps", type=int, default=10, help="timed training steps per variant")
    p.add_argument("--infer-steps", type=int, default=20, help="timed select_action calls per model")
    p.add_argument("--budget-s", type=float, default=150.0, help="stop starting measurements after this")
    p.add_argument("--compile-backend", default="inductor", help="torch.compile backend (dry runs: eager)")
    p.add_argument("--no-compile", dest="compile", action="store_false", help="skip the compiled variants")
    p.add_argument("--tiny", action="store_true", help="CPU-sized models and images (plumbing check)")
    p.add_argument("--out", help="also write the JSON here")
    args = p.parse_args(argv)
    unknown = [n for n in args.models.split(",") if n and n not in MODELS]
    if unknown:
        p.error(f"--models: unknown {unknown}; known: {', '.join(MODELS)}")
    device = torch.device(args.device)
    name = torch.cuda.get_device_name(device) if device.type == "cuda" else "cpu"
    if device.type == "cuda":
        torch.backends.cudnn.benchmark = True  # the fastest kernels: a benchmark, not a resumable run
    t0 = time.perf_counter()
    results = bench_models(args, device)
    out = {
        "benchmark": "gpu",
        "device": name,
        "config": "tiny" if args.tiny else "paper",
        "image_hw": (TINY if args.tiny else CONFIGS["paper"])[1],
        "cameras": CAMERAS,
        "batch": args.batch,
        "steps": args.steps,
        "warmup": args.warmup,
        "compile_backend": args.compile_backend,
        "cudnn_benchmark": device.type == "cuda",
        "headline": headline(results, name),
        "models": results,
        "seconds": time.perf_counter() - t0,
    }
    text = json.dumps(out, indent=2)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    print(text)
