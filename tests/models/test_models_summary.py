"""The parameter / FLOP table: meta-device counting equals counting a real CPU forward."""

from __future__ import annotations

import dataclasses

import torch
from torch.utils.flop_counter import FlopCounterMode

from act_iace.models import MODELS, build_model, count_parameters
from act_iace.models.config import tiny_config
from act_iace.models.summary import format_table, model_summary, summary_table


def test_meta_flops_equal_real_forward_flops() -> None:
    cfg = tiny_config("iace_split")
    row = model_summary(cfg, image_hw=(64, 64), batch=2)
    model = build_model(cfg).eval()
    with FlopCounterMode(display=False) as counter:
        model(torch.zeros(2, 14), images=torch.zeros(2, 4, 3, 64, 64))
    assert row["gflops_inference"] * 1e9 == counter.get_total_flops()
    assert row["params_M"] * 1e6 == count_parameters(model)
    assert row["gflops_train_forward"] > row["gflops_inference"] > row["gflops_backbone"] > 0


def test_table_lists_every_model() -> None:
    rows = summary_table(dataclasses.replace(tiny_config("act")), image_hw=(32, 32))
    assert [r["model"] for r in rows] == list(MODELS)
    text = format_table(rows)
    assert all(f"| {name} |" in text for name in MODELS)
