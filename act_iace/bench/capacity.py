"""Capacity of every model at a training profile: parameters and FLOPs of one training step.

    python -m act_iace.bench capacity [--profile cpu] [--models act,iace_split] [--format md|json]
        [--variant 'capmatch:iace_single,iace_split:model.local_enc_layers=1'] [--override key=value ...]

The configuration is composed from `conf/` exactly as `train.py model=<m> train=<profile>` composes it
(act_iace.training.run_config), so the sizes (hidden width, layers, chunk, cameras, image size, batch) are
the profile's, not restated here. A *variant* adds overrides to some models (default: the capacity-matched
IACE, one local encoder layer per arm: with the 2 IACE layers, 4 encoder layers like ACT's encoder).

FLOPs are counted by `torch.utils.flop_counter.FlopCounterMode` (matrix multiplications and convolutions;
one multiply-add = 2 FLOPs) over `Policy.compute_loss` + `backward()` on one batch of the profile's batch
size in training mode (the CVAE encoder included); once more from the backbone's features (the feature
cache's path: everything but the backbone, which is shared by every model), and over one inference
forward (`predict_chunk`, batch 1, no CVAE). The optimizer step and elementwise ops are not counted.
Counting runs the step once, in fp32 on the CPU, whatever `train.amp` says: the count does not depend on
the precision.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch
from torch.utils.flop_counter import FlopCounterMode

from act_iace.bench.model import _batch, _stats
from act_iace.models import MODELS, count_parameters
from act_iace.policy import Policy
from act_iace.user_errors import UserError

CONF = Path(__file__).resolve().parents[2] / "conf"  # the repository's config tree (editable install)
DEFAULT_VARIANTS = ("capmatch:iace_single,iace_split:model.local_enc_layers=1",)
SIZES = ("hidden_dim", "dim_feedforward", "enc_layers", "local_enc_layers", "iace_layers", "dec_layers",
         "chunk_size", "backbone_stages")  # fmt: skip
PARTS = {  # top-level model modules -> the column they are counted in
    "backbone": "backbone",
    "cvae": "cvae",
    "encoder": "encoders",
    "local_encoders": "encoders",
    "iace": "encoders",
    "decoders": "decoders",
}


def compose_run_config(model: str, profile: str, overrides: Sequence[str] = (), conf: Path = CONF) -> Any:
    """The RunConfig train.py would build for `model=<model> train=<profile> <overrides>`."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from act_iace.config import register_resolvers
    from act_iace.training.run_config import run_config_from_dict

    if not (conf / "config.yaml").is_file():
        raise UserError(f"--conf: {conf} holds no config.yaml (the repository's conf/ directory)")
    register_resolvers()
    with initialize_config_dir(config_dir=str(conf.resolve()), version_base="1.3"):
        cfg = compose(config_name="config", overrides=[f"model={model}", f"train={profile}", *overrides])
    values = OmegaConf.to_container(cfg, resolve=True)
    return run_config_from_dict(values)


def step_flops(policy: Policy, batch: dict[str, torch.Tensor]) -> int:
    """FLOPs of one training step's forward + backward (compute_loss, then backward) on `batch`."""
    policy.train()
    with FlopCounterMode(display=False) as counter:
        loss, _ = policy.compute_loss(batch)
        loss.backward()
    policy.zero_grad(set_to_none=True)
    return int(counter.get_total_flops())


def inference_flops(policy: Policy, obs: dict[str, torch.Tensor]) -> int:
    """FLOPs of one inference forward (a new action chunk, batch 1)."""
    params = [p for p in policy.parameters() if p.requires_grad]
    for p in params:  # FlopCounterMode's module tracker fails on grad-requiring leaves under no_grad
        p.requires_grad_(False)
    try:
        with FlopCounterMode(display=False) as counter:
            policy.predict_chunk(obs)
    finally:
        for p in params:
            p.requires_grad_(True)
    return int(counter.get_total_flops())


def parameter_parts(model: torch.nn.Module) -> dict[str, int]:
    """Parameters by part (PARTS); "other": the rest (projections, embeddings, heads)."""
    parts = {col: 0 for col in dict.fromkeys(PARTS.values())}
    for name, child in model.named_children():
        if name in PARTS:
            parts[PARTS[name]] += count_parameters(child)
    total = count_parameters(model)
    return {"total": total, **parts, "other": total - sum(parts.values())}


def measure(model: str, profile: str = "cpu", overrides: Sequence[str] = (), conf: Path = CONF) -> dict:
    """Parameters (by part) and FLOPs of one model at a profile; see the module docstring."""
    cfg = compose_run_config(model, profile, overrides, conf)
    torch.manual_seed(0)
    policy = Policy(cfg.model, _stats(cfg.model.state_dim), load_pretrained=False)
    hw = tuple(cfg.task.image_size)
    batch = _batch(cfg.model, hw, cfg.train.batch_size, torch.device("cpu"))
    obs = {"qpos": batch["qpos"][:1], "images": batch["images"][:1]}
    with torch.no_grad():  # the backbone's output, as the feature cache feeds it (uint8 -> [0, 1])
        feats = policy.model.image_features(batch["images"].float() / 255.0)
    no_backbone = {**{k: v for k, v in batch.items() if k != "images"}, "features": feats}
    m = cfg.model
    return {
        "model": model,
        "overrides": list(overrides),
        "params": parameter_parts(policy.model),
        "train_flops_per_step": step_flops(policy, batch),
        "train_flops_without_backbone": step_flops(policy, no_backbone),
        "inference_flops": inference_flops(policy, obs),
        "batch": cfg.train.batch_size,
        "image_hw": list(hw),
        "cameras": list(m.camera_names),
        "sizes": {k: getattr(m, k) for k in SIZES},
    }


def parse_variant(text: str) -> tuple[str, list[str], list[str]]:
    """``LABEL:MODEL[,MODEL]:OVERRIDE[ OVERRIDE]`` -> (label, models, overrides)."""
    parts = text.split(":", 2)
    if len(parts) != 3 or not parts[0] or not parts[2].split():
        raise UserError(f"--variant: {text!r} is not LABEL:MODEL[,MODEL]:OVERRIDE[ OVERRIDE]")
    models = [m for m in parts[1].split(",") if m]
    unknown = [m for m in models if m not in MODELS]
    if unknown or not models:
        raise UserError(f"--variant: {text!r}: unknown models {unknown}; known: {', '.join(MODELS)}")
    return parts[0], models, parts[2].split()


def _m(n: int) -> str:
    return f"{n / 1e6:.2f}"


def to_markdown(rows: list[dict], profile: str) -> str:
    ref = next((r for r in rows if r["name"] == "act"), None)
    first = rows[0]
    lines = [
        f"Profile `{profile}`: batch {first['batch']}, {len(first['cameras'])} cameras "
        f"{first['image_hw'][0]}x{first['image_hw'][1]}, sizes {first['sizes']}. Params in millions; "
        "GFLOP of one training step (forward + backward, CVAE included), of the same step without the "
        "backbone (from its features), and of one inference forward (batch 1); torch FlopCounterMode.",
        "",
        "| model | params (M) | backbone | encoders | decoders | CVAE | other | train GFLOP/step | "
        "vs act | without backbone | vs act | inference GFLOP |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["params"]
        cols = [_m(p.get(k, 0)) for k in ("total", "backbone", "encoders", "decoders", "cvae", "other")]
        for key in ("train_flops_per_step", "train_flops_without_backbone"):
            cols.append(f"{r[key] / 1e9:.1f}")
            cols.append(f"{r[key] / ref[key]:.2f}" if ref else "—")
        cols.append(f"{r['inference_flops'] / 1e9:.2f}")
        lines.append(f"| {r['name']} | " + " | ".join(cols) + " |")
    variants = [f"`{r['name']}`: {' '.join(r['overrides'])}" for r in rows if r["overrides"]]
    if variants:
        lines += ["", "Overrides: " + "; ".join(variants) + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> None:
    p = argparse.ArgumentParser(prog="python -m act_iace.bench capacity", description=__doc__.splitlines()[0])
    p.add_argument("--profile", default="cpu", help="conf/train/<profile>")
    p.add_argument("--models", default=",".join(MODELS), help="comma-separated registry names")
    p.add_argument(
        "--variant",
        action="append",
        default=None,
        help=f"LABEL:MODELS:OVERRIDES, repeatable (default: {DEFAULT_VARIANTS[0]!r}; 'none': no variant)",
    )
    p.add_argument("--override", action="append", default=[], help="a config override for every model")
    p.add_argument(
        "--conf", type=Path, default=CONF, help="the config tree (default: the repository's conf/)"
    )
    p.add_argument("--format", choices=("md", "json"), default="md")
    args = p.parse_args(argv)  # fmt: skip
    names = [n for n in args.models.split(",") if n]
    unknown = [n for n in names if n not in MODELS]
    if unknown:
        raise UserError(f"--models: unknown {unknown}; known: {', '.join(MODELS)}")
    variants = [v for v in (args.variant or DEFAULT_VARIANTS) if v != "none"]
    jobs = [(n, n, []) for n in names]
    for label, models, overrides in map(parse_variant, variants):
        jobs += [(f"{m}[{label}]", m, overrides) for m in models if m in names]
    rows = []
    for name, model, overrides in jobs:
        print(f"capacity: {name} ...", file=sys.stderr, flush=True)
        rows.append({"name": name, **measure(model, args.profile, [*args.override, *overrides], args.conf)})
    if args.format == "json":
        print(json.dumps({"benchmark": "capacity", "profile": args.profile, "rows": rows}, indent=1))
    else:
        sys.stdout.write(to_markdown(rows, args.profile))
