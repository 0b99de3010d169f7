"""`make demo` end to end at toy sizes: record, train, evaluate, table, through the real entry points."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_demo_end_to_end(tmp_path):
    toy = ["--demos", "2", "--train-steps", "4", "--eval-episodes", "2", "--image-size", "24,32"]
    toy += ["--shipped-episodes", "2"]  # the committed policies/ policy, at its own (cpu profile) sizes
    cmd = [
        sys.executable,
        "experiments/demo.py",
        *toy,
        "--data",
        str(tmp_path / "data"),
        "--outputs",
        str(tmp_path / "out"),
    ]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    assert "act/transfer_cube: 100%" in r.stderr and "4/4" in r.stderr  # the training progress bar
    assert "| act | " in r.stdout and "transfer_cube: transfer" in r.stdout
    run = tmp_path / "out" / "act_transfer_cube_s0"
    assert (run / "eval" / "eval_results.json").is_file() and list((run / "eval" / "videos").glob("*.mp4"))
    assert "results table: the shipped policy" in r.stdout and "video of a successful episode:" in r.stdout
    shipped = tmp_path / "out_shipped" / "act_transfer_cube" / "eval" / "eval_results.json"
    assert shipped.is_file() and len(list(shipped.parent.glob("videos/*.mp4"))) == 2
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert again.returncode == 0 and "act/transfer_cube/s0: skip" in again.stdout
