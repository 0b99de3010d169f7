import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def pytest_collection_modifyitems(config, items):
    """`@pytest.mark.cuda` tests skip, with the reason, where no CUDA device is visible."""
    cuda_items = [item for item in items if "cuda" in item.keywords]
    if not cuda_items:
        return
    import pytest
    import torch

    if not torch.cuda.is_available():
        skip = pytest.mark.skip(reason="needs a CUDA device (torch.cuda.is_available() is False)")
        for item in cuda_items:
            item.add_marker(skip)


# Synthetic run directories in the layout of docs/interfaces.md, for the analysis and evaluation tests.
def write_run(
    root: Path,
    model: str,
    task: str,
    seed: int,
    stage_successes: dict[str, int] | None,
    *,
    episodes: int = 25,
    kind: str = "async",
    successes: int | None = None,
    status: str = "complete",
    checkpoint: str = "best",
    name: str | None = None,
) -> Path:
    """One run dir; ``stage_successes=None`` writes a run without eval results."""
    d = root / "2026-01-01" / (name or f"00-00-00_{model}_{task}_s{seed}")
    d.mkdir(parents=True)
    (d / "run.json").write_text(json.dumps({"model": model, "task": task, "seed": seed, "status": status}))
    (d / "config.yaml").write_text(f"model:\n  name: {model}\ntask:\n  name: {task}\nseed: {seed}\n")
    if stage_successes is not None:
        stages = list(stage_successes)
        res = {
            "model": model, "task": task, "kind": kind, "seed": seed, "checkpoint": checkpoint,
            "episodes": episodes, "stages": stages, "stage_successes": stage_successes,
            "successes": stage_successes[stages[-1]] if successes is None else successes,
            "eval_seeds": list(range(100000, 100000 + episodes)),
            "execution": {"mode": "ensemble", "k": 0.01},
            "latency_ms": {"mean": 1.0, "p50": 1.0, "p95": 1.0},
        }  # fmt: skip
        (d / "eval").mkdir()
        (d / "eval" / "eval_results.json").write_text(json.dumps(res))
    return d


@pytest.fixture
def make_run():
    """``make_run(root, model, task, seed, stage_successes, **kw)`` -> run dir (see ``write_run``)."""
    return write_run


@pytest.fixture
def lock_holder():
    """``lock_holder(lock, directory)`` -> a live process that has acquired ``lock`` (a class's dotted path,
    e.g. ``act_iace.recording.DemoDirLock``) on ``directory`` and holds it; ``.kill()`` it (SIGKILL, as a
    crash ends it) to leave its lock file behind. Still-running holders are killed when the test ends."""
    procs: list[subprocess.Popen] = []

    def hold(lock: str, directory: Path) -> subprocess.Popen:
        module, name = lock.rsplit(".", 1)
        code = (f"import sys, time; from {module} import {name}; {name}(sys.argv[1]).acquire(); "
                "print('locked', flush=True); time.sleep(120)")  # fmt: skip
        env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
        proc = subprocess.Popen(
            [sys.executable, "-c", code, str(directory)], env=env, stdout=subprocess.PIPE, text=True
        )
        procs.append(proc)
        assert proc.stdout.readline().strip() == "locked"
        return proc

    yield hold
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=30)
        proc.stdout.close()
