"""The grid end to end at toy sizes, through the real entry points: record 2 demos, train 6 smoke steps,
evaluate 2 short episodes in both execution modes, export, rebuild the tables; a rerun skips. train=smoke
predicts chunks of 8 steps, so the chunked mode is `chunk:4` (the default `chunk:25` is longer than one)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_tiny_grid_end_to_end(tmp_path):
    results = tmp_path / "results"
    grid = [
        sys.executable, str(ROOT / "experiments" / "grid.py"), "model=act", "task=transfer_cube", "seed=0",
        "train=smoke", "demos=2", "episodes=2", "eval=quick", f"data={tmp_path / 'data'}",
        f"outputs={tmp_path / 'out'}", f"results={results}",
        'record_args=["render_size=[24,32]","workers=1"]',
        'eval_overrides=["workers=1","videos=0","max_steps=5"]', "eval_modes=[chunk:4,ensemble]",
    ]  # fmt: skip
    r = subprocess.run(grid, cwd=tmp_path, capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    assert "grid act/transfer_cube/s0: train (record 2 of 2 demos" in r.stdout
    cell = results / "act_transfer_cube_s0"
    files = sorted(str(p.relative_to(cell)) for p in cell.rglob("*") if p.is_file())
    assert files == ["config.yaml", "eval/eval_results.json", "eval/eval_results_chunk4.json",
                     "eval/eval_results_ensemble.json", "metrics.jsonl", "norm_stats.json", "run.json",
                     "split.json"]  # fmt: skip
    docs = {t: json.loads((cell / f"eval/eval_results_{t}.json").read_text()) for t in ("chunk4", "ensemble")}
    assert docs["chunk4"]["execution"] == {"mode": "chunk", "chunk_steps": 4}
    assert docs["ensemble"]["execution"]["mode"] == "ensemble"
    assert all(len(d["per_episode_success"]) == 2 and d["checkpoint"] == "last" for d in docs.values())
    assert json.loads((cell / "eval/eval_results.json").read_text()) == docs["chunk4"]
    assert (tmp_path / "out" / "act_transfer_cube_s0" / "checkpoints" / "last").is_dir()  # weights stay there
    table = [sys.executable, "-m", "act_iace.analysis.table", str(results), "--mode", "ensemble"]
    t = subprocess.run(table, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert t.returncode == 0 and "| act |" in t.stdout and "temporal ensembling" in t.stdout, t.stderr
    again = subprocess.run(grid, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0 and "grid act/transfer_cube/s0: skip" in again.stdout, again.stderr[-2000:]
