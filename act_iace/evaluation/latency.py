"""Summaries of per-control-step inference latency."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def summarize_ms(values_ms: Sequence[float]) -> dict[str, float | int]:
    """``{"mean", "p50", "p95", "max", "n"}`` of latencies in milliseconds (NaN-free input)."""
    if len(values_ms) == 0:
        return {"mean": float("nan"), "p50": float("nan"), "p95": float("nan"), "max": float("nan"), "n": 0}
    a = np.asarray(values_ms, dtype=np.float64)
    return {
        "mean": round(float(a.mean()), 4),
        "p50": round(float(np.percentile(a, 50)), 4),
        "p95": round(float(np.percentile(a, 95)), 4),
        "max": round(float(a.max()), 4),
        "n": int(a.size),
    }
