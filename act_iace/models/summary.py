"""Parameter and forward-FLOP table of every registered model (`python -m act_iace.models summary`).

FLOPs are counted by `torch.utils.flop_counter.FlopCounterMode`, which reports 2 x multiply-accumulates
for matmuls and convolutions (attention included, element-wise ops and norms not). The model runs on
the `meta` device, so no memory is allocated and nothing is computed: the table takes seconds.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import torch
from torch.utils.flop_counter import FlopCounterMode

from act_iace.models import MODELS, ModelConfig, build_model, count_parameters


def _count_flops(fn) -> int:
    with FlopCounterMode(display=False) as counter:
        fn()
    return counter.get_total_flops()


def model_summary(cfg: ModelConfig, image_hw: tuple[int, int] = (480, 640), batch: int = 1) -> dict[str, Any]:
    """Params and forward FLOPs (batch `batch`) of one model: inference (z = 0) and training (with CVAE)."""
    with torch.device("meta"):
        model = build_model(cfg, load_pretrained=False)
        qpos = torch.zeros(batch, cfg.state_dim)
        images = torch.zeros(batch, len(cfg.camera_names), 3, *image_hw)
        actions = torch.zeros(batch, cfg.chunk_size, cfg.state_dim)
        is_pad = torch.zeros(batch, cfg.chunk_size, dtype=torch.bool)
        model.eval()
        backbone = _count_flops(lambda: model.image_features(images))
        infer = _count_flops(lambda: model(qpos, images=images))
        train = _count_flops(lambda: model(qpos, images=images, actions=actions, is_pad=is_pad))
    n_backbone = count_parameters(model.backbone)
    return {
        "model": cfg.name,
        "params_M": count_parameters(model) / 1e6,
        "params_transformer_M": (count_parameters(model) - n_backbone) / 1e6,
        "gflops_inference": infer / 1e9,
        "gflops_train_forward": train / 1e9,
        "gflops_backbone": backbone / 1e9,
        "gflops_transformer_inference": (infer - backbone) / 1e9,
    }


def summary_table(base: ModelConfig | None = None, image_hw: tuple[int, int] = (480, 640)) -> list[dict[str, Any]]:
    base = base or ModelConfig(pretrained_backbone=False)
    return [model_summary(dataclasses.replace(base, name=name), image_hw) for name in MODELS]


def format_table(rows: list[dict[str, Any]]) -> str:
    head = "| model | params (M) | transformer params (M) | GFLOPs inference | GFLOPs train fwd | of which backbone | transformer (inference) |"
    lines = [head, "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['model']} | {r['params_M']:.2f} | {r['params_transformer_M']:.2f} | {r['gflops_inference']:.1f} | "
            f"{r['gflops_train_forward']:.1f} | {r['gflops_backbone']:.1f} | {r['gflops_transformer_inference']:.1f} |"
        )
    return "\n".join(lines)
