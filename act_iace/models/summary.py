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


def summary_table(
    base: ModelConfig | None = None, image_hw: tuple[int, int] = (480, 640)
) -> list[dict[str, Any]]:
    base = base or ModelConfig(pretrained_backbone=False)
    return [model_summary(dataclasses.replace(base, name=name), image_hw) for name in MODELS]


COLUMNS = (
    ("model", "model", "{}"),
    ("params (M)", "params_M", "{:.2f}"),
    ("transformer params (M)", "params_transformer_M", "{:.2f}"),
    ("GFLOPs inference", "gflops_inference", "{:.1f}"),
    ("GFLOPs train forward", "gflops_train_forward", "{:.1f}"),
    ("of which backbone", "gflops_backbone", "{:.1f}"),
    ("transformer (inference)", "gflops_transformer_inference", "{:.1f}"),
)


def format_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of `summary_table` rows."""
    lines = ["| " + " | ".join(c[0] for c in COLUMNS) + " |", "|---" + "|---:" * (len(COLUMNS) - 1) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(fmt.format(r[key]) for _, key, fmt in COLUMNS) + " |")
    return "\n".join(lines)
