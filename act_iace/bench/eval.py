"""Evaluation benchmark: rollout episodes/min per frame pipeline and worker count, and per-step latency.

    python -m act_iace.bench eval [--episodes 6] [--max-steps 100] [--workers 1,2]
                                  [--source-size 240,320] [--latency-configs paper,cpu] [--device cuda]

Throughput: the same checkpoint (random `cpu`-profile weights: speed does not depend on success) is
evaluated on `--task`, same seeds and steps, with each frame pipeline: `native` renders at the policy's
image size (what evaluation did before frame parity), `parity` renders at `--source-size` and makes
each frame as the training cache did (JPEG q90 round trip, area resize). Ratios: parity / native at
each worker count, and 2 / 1 workers, both including worker start-up and in steady state
(workers x 60 / mean episode wall time).
Latency: `Policy.select_action` at batch 1 in temporal-ensembling mode (forward + ensembling), per model,
at the paper config (hidden 512, ff 3200, chunk 100, 4 cameras 480x640) and the `cpu` profile (hidden 256,
ff 1024, chunk 50, 3 cameras 96x128); real time at 25 Hz means < 40 ms per step. Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from act_iace.data.normalize import NormStats
from act_iace.data.observation import ObservationSpec
from act_iace.evaluation.latency import summarize_ms
from act_iace.evaluation.rollout import EvalSettings, evaluate
from act_iace.models import MODELS, ModelConfig
from act_iace.policy import PAPER_EXECUTION, Policy
from aloha_spec import CAMERAS as ALOHA_CAMERAS

CAMS4 = list(ALOHA_CAMERAS)
CAMS3 = ["cam_high", "cam_left_wrist", "cam_right_wrist"]
CONFIGS = {
    "paper": ({}, CAMS4, (480, 640)),
    "cpu": (dict(hidden_dim=256, dim_feedforward=1024, enc_layers=4, local_enc_layers=2, iace_layers=2,
                 chunk_size=50, freeze_backbone=True), CAMS3, (96, 128)),
}  # fmt: skip


def _stats(dim: int = 14) -> NormStats:
    z, o = np.zeros(dim, np.float32), np.ones(dim, np.float32)
    return NormStats(qpos_mean=z, qpos_std=o, action_mean=z, action_std=o)


def _policy(name: str, config: str, device: str) -> tuple[Policy, list[str], tuple[int, int]]:
    kw, cams, hw = CONFIGS[config]
    cfg = ModelConfig(name=name, camera_names=cams, pretrained_backbone=False, **kw)
    return (
        Policy(cfg, _stats(), PAPER_EXECUTION, load_pretrained=False).to(device).eval(),
        cams,
        hw,
    )


def latency(name: str, config: str, steps: int, device: str) -> dict:
    policy, cams, hw = _policy(name, config, device)
    g = torch.Generator().manual_seed(0)
    images = torch.randint(0, 256, (1, len(cams), 3, *hw), dtype=torch.uint8, generator=g)
    obs = {"qpos": torch.randn(1, 14, generator=g), "images": images}
    policy.reset()
    times = []
    with torch.inference_mode():
        for i in range(steps + 2):  # two warm-up steps
            t0 = time.perf_counter()
            policy.select_action(obs)
            if device.startswith("cuda"):
                torch.cuda.synchronize()
            if i >= 2:
                times.append((time.perf_counter() - t0) * 1e3)
    return summarize_ms(times)


def _bench_checkpoint(root: Path, task: str, hw: tuple[int, int], source: tuple[int, int] | None) -> Path:
    policy, cams, _ = _policy("act", "cpu", "cpu")
    jpeg = None if source is None else 90
    policy.observation = ObservationSpec(task, tuple(cams), hw, source_size=source, jpeg_quality=jpeg)
    return policy.save(root / ("native" if source is None else "parity"))


def _timed_eval(checkpoint: Path, episodes: int, max_steps: int, workers: int) -> dict:
    # ensembling: a model query every step, the heaviest execution
    s = EvalSettings(episodes=episodes, mode="ensemble", workers=workers, videos=0, max_steps=max_steps,
                     fresh=True, checkpoint=str(checkpoint))  # fmt: skip
    t0 = time.perf_counter()
    res = evaluate(None, s, log=lambda *_: None)
    wall = time.perf_counter() - t0
    lines = (checkpoint / "eval" / "episodes.jsonl").read_text().splitlines()
    ep_wall = float(np.mean([json.loads(x)["wall_s"] for x in lines]))
    return {
        "episodes_per_min": round(60 * episodes / wall, 3),  # includes worker start-up
        # steady state: every worker busy, start-up excluded
        "steady_episodes_per_min": round(60 * workers / ep_wall, 3),
        "episode_wall_s": round(ep_wall, 3),
        "wall_s": round(wall, 2),
        "policy_latency_ms": res["latency_ms"],
    }


def throughput(
    task: str, episodes: int, max_steps: int, hw: tuple[int, int], source: tuple[int, int], workers: list[int]
) -> dict:
    out: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        for pipeline, src in (("native", None), ("parity", source)):
            ckpt = _bench_checkpoint(Path(tmp), task, hw, src)
            for w in workers:
                out[f"{pipeline}_workers_{w}"] = _timed_eval(ckpt, episodes, max_steps, w)
    for w in workers:
        n, p = out[f"native_workers_{w}"], out[f"parity_workers_{w}"]
        out[f"parity_vs_native_workers_{w}"] = round(p["episodes_per_min"] / n["episodes_per_min"], 3)
        out[f"steady_parity_vs_native_workers_{w}"] = round(
            p["steady_episodes_per_min"] / n["steady_episodes_per_min"], 3
        )
    if {1, 2} <= set(workers):
        for pipeline in ("native", "parity"):
            w1, w2 = out[f"{pipeline}_workers_1"], out[f"{pipeline}_workers_2"]
            out[f"{pipeline}_ratio_2_vs_1"] = round(w2["episodes_per_min"] / w1["episodes_per_min"], 3)
    return out


def main(argv: list[str]) -> None:
    ap = argparse.ArgumentParser(prog="python -m act_iace.bench eval")
    ap.add_argument("--task", default="transfer_cube")
    ap.add_argument("--episodes", type=int, default=6)
    ap.add_argument("--max-steps", type=int, default=100, help="policy steps per episode (25 Hz)")
    ap.add_argument("--image-size", default="96,128")
    ap.add_argument("--source-size", default="240,320", help="H,W the parity pipeline renders at")
    ap.add_argument("--workers", default="1,2", help="comma list of eval worker counts")
    ap.add_argument("--latency-configs", default="paper,cpu", help="comma list of paper,cpu; empty = skip")
    ap.add_argument("--latency-steps", type=int, default=10)
    ap.add_argument("--models", default=",".join(MODELS))
    ap.add_argument("--device", default="cpu", help="latency only; rollouts run on the CPU")
    ap.add_argument("--threads", type=int, default=None, help="torch threads for the latency part")
    ap.add_argument("--skip-throughput", action="store_true")
    args = ap.parse_args(argv)
    torch.manual_seed(0)
    hw = tuple(int(x) for x in args.image_size.split(","))
    result: dict = {"benchmark": "eval", "torch_threads": torch.get_num_threads(), "device": args.device}
    if not args.skip_throughput:
        src = tuple(int(x) for x in args.source_size.split(","))
        workers = [int(w) for w in args.workers.split(",")]
        tp = throughput(args.task, args.episodes, args.max_steps, hw, src, workers)
        result["throughput"] = {"task": args.task, "episodes": args.episodes, "max_steps": args.max_steps,
                                "image_size": list(hw), "source_size": list(src), **tp}  # fmt: skip
    if args.threads:
        torch.set_num_threads(args.threads)
        result["latency_threads"] = args.threads
    lat = {}
    for config in [c for c in args.latency_configs.split(",") if c]:
        lat[config] = {m: latency(m, config, args.latency_steps, args.device) for m in args.models.split(",")}
        for s in lat[config].values():
            s["real_time_25hz"] = s["p95"] < 40.0
    result["latency_ms"] = lat
    print(json.dumps(result))
