"""experiments/gpu_check.py: its plan, its no-CUDA refusal and (slow) its whole dry run on the CPU."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "experiments" / "gpu_check.py"
_spec = importlib.util.spec_from_file_location("gpu_check", SCRIPT)
gpu_check = sys.modules["gpu_check"] = importlib.util.module_from_spec(_spec)  # dataclasses look it up
_spec.loader.exec_module(gpu_check)


def test_the_cuda_plan_fits_eight_minutes_at_paper_sizes(tmp_path: Path) -> None:
    plan = gpu_check.make_plan(False, tmp_path, budget_s=480, cores=16)
    assert set(plan.limits) == {"tests", "bench", "record", "train", "eval"}
    assert sum(plan.limits.values()) <= 480 - 20
    record = gpu_check.record_cmd(plan)
    assert "workers=16" in record and "render_size=[480,640]" in record and "episode_len=40" not in record
    train = gpu_check.train_cmd(plan, 300, episodes=32)
    assert {"model=iace_split", "train=paper", "train.max_steps=300", "train.val_fraction=0.2"} <= set(train)
    assert not any(
        a.startswith(("model.hidden_dim", "train.device")) for a in train
    )  # paper sizes, auto device
    assert "device=cuda" in gpu_check.eval_cmd(plan) and "--tiny" not in gpu_check.bench_cmd(plan)
    assert "-m" in gpu_check.tests_cmd(plan) and "cuda" in gpu_check.tests_cmd(plan)
    small = gpu_check.make_plan(False, tmp_path, budget_s=240)
    assert sum(small.limits.values()) == pytest.approx(220)


def test_training_steps_follow_the_measured_step_time() -> None:
    # 90 s phase, 45 s start-up, 20 ms a step, 20% margin: 1800 steps
    assert gpu_check.fitting_steps(90, 20.0, dry=False) == 1800
    assert gpu_check.fitting_steps(90, 10_000.0, dry=False) == 10  # a floor, so the path still runs
    assert gpu_check.fitting_steps(90, None, dry=False) == 200
    assert gpu_check.fitting_steps(90, 20.0, dry=True) == 2


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the refusal on a machine without CUDA")
def test_without_cuda_it_says_so_in_one_line_and_exits_nonzero(tmp_path: Path) -> None:
    r = subprocess.run([sys.executable, str(SCRIPT), "--work", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()] and "no CUDA device" in r.stderr
    assert not any(tmp_path.iterdir())  # nothing run, nothing written


@pytest.mark.slow
def test_dry_run_goes_through_every_phase(tmp_path: Path) -> None:
    """About a minute on 2 cores: tiny bench, 2 short demos, 2 paper-profile steps of a tiny model, 1 eval."""
    out = tmp_path / "report.json"
    cmd = [sys.executable, str(SCRIPT), "--dry", "--work", str(tmp_path / "work"), "--out", str(out)]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    report = json.loads(out.read_text())
    phases = report["phases"]
    assert r.returncode == 0, (r.stdout[-2000:], {k: v.get("log_tail") for k, v in phases.items()})
    assert (
        report["mode"] == "dry"
        and report["ok"]
        and list(phases) == ["tests", "bench", "record", "train", "eval"]
    )
    assert len(phases["tests"]["outcomes"]) == 5  # collected; skipped here, run on a GPU
    bench = phases["bench"]["results"]
    variants = bench["models"]["iace_split"]["variants"]
    assert variants["eager"]["train_step_ms"] > 0 and variants["bf16"]["train_step_ms"] > 0
    assert (
        bench["headline"]["achieved_tflops"] > 0 and bench["models"]["iace_split"]["select_action"]["ms"] > 0
    )
    assert phases["record"]["episodes"] == 2
    run = phases["train"]["run"]
    assert run["status"] == "complete" and run["step"] == 2 and run["profile"] == "paper"
    assert phases["eval"]["results"]["episodes"] == 1
    assert report["environment"]["torch"] == torch.__version__
