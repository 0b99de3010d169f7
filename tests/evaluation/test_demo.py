"""`make demo` end to end at toy sizes: record, train, evaluate, table, through the real entry points."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_demo_end_to_end(tmp_path):
    toy = ["--demos", "2", "--train-steps", "4", "--eval-episodes", "2", "--image-size", "24,32"]
    toy += ["--shipped-episodes", "2", "--data", str(tmp_path / "data"), "--outputs", str(tmp_path / "out")]
    cmd = [sys.executable, "experiments/demo.py", *toy]
    r = subprocess.run([*cmd, "--shipped", str(tmp_path / "none")], cwd=ROOT, capture_output=True, text=True,
                       timeout=900)  # fmt: skip
    assert r.returncode == 0, (r.stdout[-3000:], r.stderr[-3000:])
    assert "act/transfer_cube: 100%" in r.stderr and "4/4" in r.stderr  # the training progress bar
    assert "| act | " in r.stdout and "transfer_cube: transfer" in r.stdout
    assert "is not here; skipping it" in r.stdout
    assert "results table: the shipped policy" not in r.stdout
    run = tmp_path / "out" / "act_transfer_cube_s0"
    assert (run / "eval" / "eval_results.json").is_file() and list((run / "eval" / "videos").glob("*.mp4"))

    # a shipped policy (here the toy one just trained, exported as policies/ holds one) is evaluated too
    export = [sys.executable, "-m", "act_iace.policy.export", str(run), "--out", str(tmp_path / "shipped")]
    assert subprocess.run(export, cwd=ROOT, capture_output=True, timeout=300).returncode == 0
    # the toy policy predicts chunks of 8, so the shipped act's 25 steps a chunk would be refused
    again = subprocess.run([*cmd, "--shipped", str(tmp_path / "shipped"), "--shipped-chunk-steps", "null"],
                           cwd=ROOT, capture_output=True, text=True, timeout=900)  # fmt: skip
    assert again.returncode == 0 and "act/transfer_cube/s0: skip" in again.stdout, again.stderr[-3000:]
    assert (
        "results table: the shipped policy" in again.stdout
        and "video of a successful episode:" in again.stdout
    )
    shipped = tmp_path / "out_shipped" / "shipped" / "eval" / "eval_results.json"
    assert shipped.is_file() and len(list(shipped.parent.glob("videos/*.mp4"))) == 2
