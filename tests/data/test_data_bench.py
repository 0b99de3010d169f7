"""The data benchmark runs end to end at toy size and prints one JSON object (no timing asserted)."""

from __future__ import annotations

import json

from act_iace.bench import data as bench_data


def test_bench_data_smoke(capsys):
    args = "--episodes 2 --length 8 --height 48 --width 64 --image-size 24 32 --batch-size 2 --workers 0"
    bench_data.main(
        [
            *args.split(),
            "--warmup",
            "1",
            "--batches",
            "2",
            "--naive-batches",
            "2",
            "--chunk-size",
            "3",
            "--rounds",
            "1",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert out["benchmark"] == "data" and out["cache_frames"] == 8
    assert out["cache_mb"] == round(8 * 4 * 24 * 32 * 3 / 1e6 + (2 * 8 * 14 * 4 + 3 * 8) / 1e6, 1)
    assert out["cached_samples_per_s"] > 0 and out["naive_samples_per_s"] > 0 and out["ratio"] > 0
    assert out["cached_inline_samples_per_s"] > 0 and out["cached_dataloader_processes_samples_per_s"] > 0
