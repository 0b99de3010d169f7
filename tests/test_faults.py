"""Fault tests: record.py, train.py and eval.py killed with SIGKILL, rerun, and compared with one
uninterrupted run of the same command (docs/reliability.md).

Real processes and real signals: a kill point (`ACT_IACE_KILL_AT`, act_iace/kill_points.py) makes the
process SIGKILL itself at an exact place (inside a file write, between two renames), and the test kills
a parent from outside while its workers run. The pipeline is tiny: 4 transfer_cube demos of 40 steps at
24x32, the smoke model for 12 steps, 2 evaluation episodes of 12 steps.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import imageio.v2 as imageio
import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from act_iace.data.summary import summarize

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[1]
KILLED = -signal.SIGKILL

RECORD = ["record.py", "task=transfer_cube", "num_episodes=4", "render_size=[24,32]", "episode_len=40",
          "max_retries=0", "compress=true"]  # fmt: skip
TRAIN = ["train.py", "model=act", "task=transfer_cube", "train=smoke", "task.image_size=[24,32]",
         "train.epochs=null", "train.max_steps=12", "train.ckpt_every_steps=3",
         "train.val_every_steps=3"]  # fmt: skip
# train=smoke predicts chunks of 8: played whole (the default profile's chunk_steps=25 is longer than one)
EVAL = ["eval.py", "episodes=2", "workers=1", "max_steps=12", "videos=2", "threads=1", "chunk_steps=null"]


def _env(kill_at: str | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "ACT_IACE_KILL_AT")}
    env.update(PYTHONPATH=str(REPO), OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    env.setdefault("MUJOCO_GL", "egl")
    if kill_at:
        env["ACT_IACE_KILL_AT"] = kill_at
    return env


def _run(args: list[str], kill_at: str | None = None, expect: int = 0) -> subprocess.CompletedProcess:
    res = subprocess.run(
        [sys.executable, *args], cwd=REPO, env=_env(kill_at), capture_output=True, text=True, timeout=400
    )
    assert res.returncode == expect, f"{args} -> {res.returncode}, wanted {expect}:\n{res.stderr[-3000:]}"
    return res


def _files(root: Path) -> list[str]:
    """Every file of a run or data directory, minus logs, Hydra's own copy and TensorBoard events."""
    skip = (".hydra", "tb")
    return sorted(
        str(p.relative_to(root))
        for p in root.rglob("*")
        if p.is_file() and p.relative_to(root).parts[0] not in skip and p.suffix != ".log"
    )


def _episode(path: Path) -> dict:
    out: dict = {}
    with h5py.File(path, "r") as f:
        out["attrs"] = {k: np.asarray(v).tolist() for k, v in f.attrs.items()}
        f.visititems(lambda k, v: out.__setitem__(k, v[()]) if isinstance(v, h5py.Dataset) else None)
    return out


def _same_episodes(a: Path, b: Path) -> None:
    names = [p.name for p in sorted(a.glob("episode_*.hdf5"))]
    assert names == [f"episode_{i}.hdf5" for i in range(4)]
    assert [p.name for p in sorted(b.glob("episode_*.hdf5"))] == names  # none missing, none extra
    assert summarize(b, decode=True)["episodes"] == 4  # every file validates, every frame decodes
    for name in names:
        x, y = _episode(a / name), _episode(b / name)
        assert x.keys() == y.keys() and x["attrs"] == y["attrs"], name
        for key in x:
            if key != "attrs":
                assert np.array_equal(x[key], y[key]), f"{name}: {key} differs"


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, Path]:
    """The uninterrupted pipeline: record (1 worker), train, evaluate."""
    root = tmp_path_factory.mktemp("reference")
    data, run = root / "data", root / "run"
    _run([*RECORD, f"out_dir={data}", "workers=1"])
    _run([*TRAIN, f"task.dataset_dir={data}", f"hydra.run.dir={run}"])
    _run([*EVAL, f"run_dir={run}"])
    return {"data": data, "run": run}


def _children(pid: int) -> list[int]:
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        found += [int(c) for c in (task / "children").read_text().split()]
    return found


def test_record_survives_kills(reference, tmp_path):
    out = tmp_path / "data"
    cmd = [*RECORD, f"out_dir={out}", "workers=2"]
    # 1: worker w records episodes w and w + 2; each is killed halfway through its second file's write.
    # The parent must notice the first death (a dead worker reports nothing) and stop, not wait for ever.
    # Which worker dies first is a race (the other may be anywhere, and dies with the parent), so the
    # checks hold for either: the first to die left its first episode whole and its second as a .tmp.
    res = _run(cmd, kill_at="episode_write#2", expect=1)
    assert "died (exit code -9)" in res.stderr
    first_dead = [w for w in (0, 1) if (out / f"episode_{w + 2}.hdf5.tmp").is_file()]
    assert first_dead, sorted(p.name for p in out.iterdir())
    for w in first_dead:
        assert (out / f"episode_{w}.hdf5").is_file()
        assert not (out / f"episode_{w + 2}.hdf5").exists()  # the half-written file never took its name

    # 2: the parent killed from outside while its two workers record: they must not outlive it
    proc = subprocess.Popen([sys.executable, *cmd], cwd=REPO, env=_env(None), stderr=subprocess.DEVNULL)
    deadline, workers = time.time() + 600, []  # a loaded machine imports slowly
    while time.time() < deadline and len(workers) < 2:
        workers = _children(proc.pid) if proc.poll() is None else []
        time.sleep(0.05)
    assert len(workers) >= 2, "the recorder never started its workers"
    time.sleep(1.0)  # inside the workers' env setup / first rollout
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait(timeout=30) == KILLED
    deadline = time.time() + 30
    while time.time() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.1)
    assert not any(Path(f"/proc/{w}").exists() for w in workers), "workers outlived the killed recorder"

    # 3: the same command again finishes the job; stale temporaries are gone
    _run(cmd)
    _same_episodes(reference["data"], out)
    assert _files(out) == _files(reference["data"])


def _losses(run: Path) -> dict[int, float]:
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    steps = [r["step"] for r in records if "train/loss" in r]
    assert len(steps) == len(set(steps)), "a step was logged twice"
    return {r["step"]: r["train/loss"] for r in records if "train/loss" in r}


def _same_tensors(a: Path, b: Path) -> None:
    x, y = load_file(a), load_file(b)
    assert x.keys() == y.keys()
    assert all(torch.equal(x[k], y[k]) for k in x), f"{b}: tensors differ from {a}"


def test_train_survives_kills(reference, tmp_path):
    run = tmp_path / "run"
    first = [*TRAIN, f"task.dataset_dir={reference['data']}", f"hydra.run.dir={run}"]
    again = ["train.py", f"resume={run}"]
    _run(first, kill_at="checkpoint_write#3", expect=KILLED)  # policy files written, training state not
    assert json.loads((run / "run.json").read_text())["status"] == "running"
    assert list((run / "checkpoints").glob(".*.tmp*")), "the kill did not land inside a checkpoint write"
    _run(again, kill_at="checkpoint_swap#1", expect=KILLED)  # old checkpoint renamed away, new not in
    assert list((run / "checkpoints").glob(".*.old"))
    _run(again, kill_at="write:run.json#2", expect=KILLED)  # run.json's temporary written, not renamed
    assert list(run.glob(".run.tmp*.json"))
    _run(again)

    full = reference["run"]
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 12
    for name in ("last/policy.safetensors", "last/train_state.safetensors", "best/policy.safetensors"):
        _same_tensors(full / "checkpoints" / name, run / "checkpoints" / name)  # bit-exact on CPU
    assert _losses(run) == _losses(full)
    assert _files(run) == [f for f in _files(full) if not f.startswith("eval/")]  # nothing stale left


def _episodes(run: Path) -> dict[int, dict]:
    recs = [json.loads(x) for x in (run / "eval" / "episodes.jsonl").read_text().splitlines() if x.strip()]
    assert len(recs) == len({r["seed"] for r in recs}), "an episode was recorded twice"
    return {r["seed"]: {k: r[k] for k in ("stages", "success", "steps", "video")} for r in recs}


def _results(run: Path) -> dict:
    res = json.loads((run / "eval" / "eval_results.json").read_text())
    return {k: v for k, v in res.items() if k not in ("latency_ms", "wall_s", "episodes_per_min")}


def _frames(video: Path) -> np.ndarray:
    return np.stack(imageio.mimread(video))


def test_eval_survives_kills(reference, tmp_path):
    full = reference["run"]
    run = tmp_path / "run"
    shutil.copytree(full, run, ignore=shutil.ignore_patterns("eval"))
    cmd = [*EVAL, f"run_dir={run}"]
    _run(cmd, kill_at="eval_episode#2", expect=KILLED)  # episode 2 rolled out, its record not written
    assert len(_episodes(run)) == 1
    # the redone episode's video written to its temporary, not renamed (run 1's copy of it stays)
    _run(cmd, kill_at="write:episode_001_seed100001.mp4#1", expect=KILLED)
    assert list((run / "eval" / "videos").glob(".episode_001_seed100001.tmp*.mp4"))
    _run(cmd, kill_at="write:eval_results.json#1", expect=KILLED)  # all episodes in, results not renamed
    assert not (run / "eval" / "eval_results.json").exists() and list((run / "eval").glob(".*.tmp*"))
    _run(cmd)

    assert _episodes(run) == _episodes(full)
    assert _results(run) == _results(full)
    for video in sorted((full / "eval" / "videos").glob("*.mp4")):  # the same rollouts, frame by frame
        assert np.array_equal(_frames(video), _frames(run / "eval" / "videos" / video.name)), video.name
    assert _files(run / "eval") == _files(full / "eval")
