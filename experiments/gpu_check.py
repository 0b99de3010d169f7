"""`make gpu-check`: run every CUDA path once on one CUDA device, in at most 8 minutes, and write one JSON.

    python experiments/gpu_check.py [--dry] [--work DIR] [--out FILE] [--budget-s 480]

Phases, each a subprocess under its own time limit (scaled to --budget-s; the default limits sum to 460 s):
  tests   `pytest -m cuda`: bf16 autocast, train.compile=true, channels-last, torchrun + NCCL, CUDA resume
  bench   `python -m act_iace.bench gpu`: every model at the paper config (4 x 480x640, hidden 512,
          batch 8), ms per training step eager / compiled / bf16, peak memory, select_action ms, TFLOP/s
  record  record.py transfer_cube at 480x640, one worker per CPU core (killed at its limit: the
          episodes finished by then, written atomically, are the dataset)
  train   train.py model=iace_split train=paper, as many steps as the bench's step time says fit
  eval    eval.py on that run, one worker per core, on the GPU
The JSON holds each phase's command, status (ok / failed / timeout / skipped), seconds and results, the
device and the versions. Without CUDA the script says so in one line and exits 2. `--dry` runs the same
plan on the CPU at toy sizes (tiny models, 24x32 images, short episodes, a step or two; the cuda tests
collected and skipped, the compiled variants skipped), so the plumbing cannot rot: CI runs it
(tests/test_gpu_check.py). Exit status: 0 when every phase is ok, else 1.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
TASK, MODEL = "transfer_cube", "iace_split"
LIMITS_S = {"tests": 100, "bench": 150, "record": 60, "train": 90, "eval": 60}  # sum 460 of 480
TRAIN_STARTUP_S = 45.0  # decode the demos, build the model, CUDA init: before the first step
TINY_MODEL = ["model.hidden_dim=32", "model.dim_feedforward=64", "model.nheads=2", "model.enc_layers=1",
              "model.local_enc_layers=1", "model.iace_layers=1", "model.dec_layers=1", "model.chunk_size=8",
              "model.latent_dim=8", "model.pretrained_backbone=false"]  # fmt: skip


@dataclass
class Plan:
    dry: bool
    work: Path
    budget_s: float
    cores: int
    limits: dict[str, float] = field(default_factory=dict)

    @property
    def hw(self) -> tuple[int, int]:
        return (24, 32) if self.dry else (480, 640)

    @property
    def demos(self) -> Path:
        return self.work / "data" / TASK

    @property
    def run_dir(self) -> Path:
        return self.work / "run"


def make_plan(dry: bool, work: Path, budget_s: float = 480.0, cores: int | None = None) -> Plan:
    """Phase limits scaled so that they sum to budget - 20 s (JSON, process start-up)."""
    scale = max(budget_s - 20.0, 1.0) / sum(LIMITS_S.values())
    limits = {k: v * scale for k, v in LIMITS_S.items()}
    return Plan(dry, work, budget_s, cores or os.cpu_count() or 1, limits)


def fitting_steps(limit_s: float, step_ms: float | None, dry: bool) -> int:
    """Optimizer steps that fit the train phase after start-up (200 when the bench measured nothing)."""
    if dry:
        return 2
    if not step_ms:
        return 200
    return max(10, int((limit_s - TRAIN_STARTUP_S) / (step_ms / 1e3) * 0.8))  # 20% margin: logging, ckpt


def tests_cmd(p: Plan) -> list[str]:
    junit = p.work / "cuda_tests.xml"
    return [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-m",
        "cuda",
        "-p",
        "no:cacheprovider",
        f"--junitxml={junit}",
        "tests/training/test_cuda_paths.py",
    ]


def bench_cmd(p: Plan) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "act_iace.bench",
        "gpu",
        "--out",
        str(p.work / "bench.json"),
        "--budget-s",
        f"{max(p.limits['bench'] - 20.0, 1.0):.0f}",
    ]
    if p.dry:
        cmd += [
            "--device",
            "cpu",
            "--tiny",
            "--models",
            MODEL,
            "--batch",
            "2",
            "--warmup",
            "0",
            "--steps",
            "1",
            "--infer-steps",
            "1",
            "--no-compile",
        ]
    return cmd


def record_cmd(p: Plan) -> list[str]:
    h, w = p.hw
    n, workers = (2, min(2, p.cores)) if p.dry else (2 * p.cores, p.cores)
    cmd = [
        sys.executable,
        "record.py",
        f"task={TASK}",
        f"num_episodes={n}",
        f"out_dir={p.demos}",
        f"render_size=[{h},{w}]",
        f"workers={workers}",
    ]
    return cmd + (["episode_len=40", "max_retries=0"] if p.dry else [])


def train_cmd(p: Plan, steps: int, episodes: int) -> list[str]:
    h, w = p.hw
    val = 0.2 if episodes >= 5 else 0.0  # too few demos for a held-out split
    cmd = [
        sys.executable,
        "train.py",
        f"model={MODEL}",
        f"task={TASK}",
        "train=paper",
        f"task.dataset_dir={p.demos}",
        f"task.image_size=[{h},{w}]",
        f"hydra.run.dir={p.run_dir}",
        "train.epochs=null",
        f"train.max_steps={steps}",
        f"train.val_fraction={val}",
        f"train.val_every_steps={steps}",
        f"train.ckpt_every_steps={steps}",
        "++train.progress=false",
        f"train.log_every_steps={max(1, steps // 10)}",
    ]
    if p.dry:
        cmd += [*TINY_MODEL, "train.device=cpu", "train.num_workers=0", "train.batch_size=2"]
    return cmd


def eval_cmd(p: Plan) -> list[str]:
    n = 1 if p.dry else p.cores
    cmd = [
        sys.executable,
        "eval.py",
        f"run_dir={p.run_dir}",
        f"episodes={n}",
        f"workers={n}",
        "videos=0",
        f"device={'cpu' if p.dry else 'cuda'}",
        "fresh=true",
    ]
    return cmd + (["max_steps=5", "chunk_steps=null"] if p.dry else [])  # dry: TINY_MODEL's chunk of 8, whole


def run_phase(name: str, cmd: list[str], limit_s: float, log_dir: Path) -> dict[str, Any]:
    """Run `cmd` in its own process group; at the limit the whole group is killed (recorder workers too)."""
    log = log_dir / f"{name}.log"
    t0 = time.monotonic()
    with open(log, "w") as f:
        proc = subprocess.Popen(cmd, cwd=REPO, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            rc = proc.wait(timeout=limit_s)
            status = "ok" if rc == 0 else "failed"
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            rc, status = proc.wait(), "timeout"
    tail = log.read_text(errors="replace").strip().splitlines()[-15:]
    return {
        "status": status,
        "returncode": rc,
        "seconds": time.monotonic() - t0,
        "limit_s": limit_s,
        "command": " ".join(cmd),
        "log": str(log),
        "log_tail": tail if status != "ok" else tail[-3:],
    }


def junit_outcomes(path: Path) -> dict[str, str]:
    """test name -> passed / failed / error / skipped, from pytest's JUnit XML."""
    if not path.is_file():
        return {}
    out = {}
    for case in ET.parse(path).getroot().iter("testcase"):
        kinds = [c.tag for c in case if c.tag in ("failure", "error", "skipped")]
        out[case.get("name", "?")] = {"failure": "failed"}.get(kinds[0], kinds[0]) if kinds else "passed"
    return out


def _json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def environment() -> dict[str, Any]:
    import mujoco
    import torch
    import torchvision

    env: dict[str, Any] = {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "torchvision": torchvision.__version__,
        "mujoco": mujoco.__version__,
        "cuda": torch.version.cuda,
        "cpu_cores": os.cpu_count(),
        "host": platform.node(),
    }
    if torch.cuda.is_available():
        prop = torch.cuda.get_device_properties(0)
        env.update(
            device=torch.cuda.get_device_name(0),
            capability=f"{prop.major}.{prop.minor}",
            memory_gib=prop.total_memory / 2**30,
            device_count=torch.cuda.device_count(),
            cudnn=torch.backends.cudnn.version(),
            nccl=".".join(map(str, torch.cuda.nccl.version())),
        )
        if shutil.which("nvidia-smi"):
            q = ["nvidia-smi", "--query-gpu=driver_version", "--format=csv,noheader"]
            r = subprocess.run(q, capture_output=True, text=True, timeout=20)
            env["driver"] = r.stdout.strip().splitlines()[0] if r.returncode == 0 and r.stdout else None
    else:
        env["device"] = "cpu"
    return env


def check(p: Plan) -> dict[str, Any]:
    """Run the five phases in order; every phase runs even when an earlier one failed, where it can."""
    p.work.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    report: dict[str, Any] = {
        "gpu_check": 1,
        "mode": "dry" if p.dry else "cuda",
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "budget_s": p.budget_s,
        "environment": environment(),
        "phases": {},
    }
    phases = report["phases"]

    def phase(name: str, cmd: list[str]) -> dict[str, Any]:
        print(f"gpu_check [{time.monotonic() - t0:5.0f} s] {name} (limit {p.limits[name]:.0f} s)", flush=True)
        phases[name] = run_phase(name, cmd, p.limits[name], p.work)
        return phases[name]

    tests = phase("tests", tests_cmd(p))
    tests["outcomes"] = junit_outcomes(p.work / "cuda_tests.xml")
    skipped = [k for k, v in tests["outcomes"].items() if v == "skipped"]
    if not p.dry and skipped and tests["status"] == "ok":  # on a CUDA machine a skip is a failure
        tests.update(status="failed", why=f"skipped on a CUDA device: {skipped}")
    phase("bench", bench_cmd(p))
    phases["bench"]["results"] = bench = _json(p.work / "bench.json")  # after the phase, not before
    step_ms = (bench or {}).get("models", {}).get(MODEL, {}).get("variants", {}).get("bf16", {})
    step_ms = step_ms.get("train_step_ms") if isinstance(step_ms, dict) else None
    rec = phase("record", record_cmd(p))
    episodes = len(list(p.demos.glob("episode_*.hdf5")))
    rec["episodes"] = episodes
    if rec["status"] == "timeout" and episodes:
        rec["status"] = "ok"  # by design: the recorder runs until its limit
    if episodes == 0:
        phases["train"] = {"status": "skipped", "why": "no demonstrations recorded"}
        phases["eval"] = {"status": "skipped", "why": "no trained run"}
    else:
        steps = fitting_steps(p.limits["train"], step_ms, p.dry)
        train = phase("train", train_cmd(p, steps, episodes))
        train.update(planned_steps=steps, run=_json(p.run_dir / "run.json"))
        lines = (
            (p.run_dir / "metrics.jsonl").read_text().splitlines()
            if (p.run_dir / "metrics.jsonl").is_file()
            else []
        )
        train["last_metrics"] = json.loads(lines[-1]) if lines else None
        if train["status"] == "ok":
            phase("eval", eval_cmd(p))
            phases["eval"]["results"] = _json(p.run_dir / "eval" / "eval_results.json")
        else:
            phases["eval"] = {"status": "skipped", "why": "training did not finish"}
    report["total_s"] = time.monotonic() - t0
    report["ok"] = all(ph["status"] == "ok" for ph in phases.values())
    return report


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="experiments/gpu_check.py", description=__doc__.splitlines()[0])
    ap.add_argument("--dry", action="store_true", help="the CPU plumbing check at toy sizes (what CI runs)")
    ap.add_argument("--work", type=Path, help="demos, run, logs (default outputs/gpu_check/<time>)")
    ap.add_argument("--out", type=Path, help="the JSON (default <work>/gpu_check.json)")
    ap.add_argument("--budget-s", type=float, default=480.0, help="wall-clock budget of all phases")
    args = ap.parse_args(argv)
    import torch

    if not args.dry and not torch.cuda.is_available():
        print(
            "gpu_check: no CUDA device (torch.cuda.is_available() is False); --dry runs the CPU check",
            file=sys.stderr,
        )
        return 2
    work = (args.work or REPO / "outputs" / "gpu_check" / time.strftime("%Y-%m-%d_%H-%M-%S")).resolve()
    plan = make_plan(args.dry, work, args.budget_s)
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    report = check(plan)
    out = args.out or work / "gpu_check.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2, default=str) + "\n")
    summary = {k: v["status"] for k, v in report["phases"].items()}
    print(f"gpu_check: {'ok' if report['ok'] else 'FAILED'} in {report['total_s']:.0f} s {summary} -> {out}")
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "experiments/gpu_check.py"))
