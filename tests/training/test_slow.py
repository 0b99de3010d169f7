"""Multi-process end-to-end tests: resume after SIGKILL, DDP over gloo, joblib multirun (marked slow)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file

from act_iace.training.checkpoint import read_train_state

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "1"}


def _assert_same_tensors(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> None:
    assert a.keys() == b.keys()
    different = [k for k in a if not torch.equal(a[k], b[k])]
    assert not different, f"{len(different)} tensors differ, e.g. {different[:3]}"


def _train_losses(run: Path) -> dict[int, float]:
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    return {r["step"]: r["train/loss"] for r in records if "train/loss" in r}


@pytest.mark.parametrize("variant", ["end_to_end", "feature_cache", "cpu_recipe"])
def test_resume_after_sigkill_matches_an_uninterrupted_run(
    tiny_dataset: Path, tmp_path: Path, run_train, variant
):
    common = [
        "model=iace_split",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "train.epochs=null",
        "train.max_steps=40",
        "train.ckpt_every_steps=3",
        "train.val_every_steps=4",
    ]
    if variant == "feature_cache":
        common += ["model.freeze_backbone=true", "train.feature_cache=true"]
    if variant == "cpu_recipe":  # the cpu profile's parts: GroupNorm, layer3 cut, random shift, bf16 if any
        common += [
            "model.backbone_norm=group_norm",
            "model.backbone_stages=3",
            "model.backbone_trainable=all",
        ]
        common += ["train.augment_shift=2", "train.amp=true", "train.keep_every_steps=10"]
    full, killed = tmp_path / "full", tmp_path / "killed"
    run_train([*common, f"hydra.run.dir={full}"], cwd=tmp_path)

    proc = subprocess.Popen(
        [sys.executable, str(REPO / "train.py"), *common, f"hydra.run.dir={killed}"],
        cwd=tmp_path,
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    last, step_at_kill, deadline = killed / "checkpoints" / "last", 0, time.time() + 180
    while time.time() < deadline and proc.poll() is None:
        if (last / "train_state.json").exists():
            try:
                step_at_kill = read_train_state(last)["progress"]["step"]
            except (OSError, ValueError, KeyError):  # swapped away under us; try again
                step_at_kill = 0
            if step_at_kill >= 9:
                os.kill(proc.pid, signal.SIGKILL)
                break
        time.sleep(0.02)
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, (
        f"run was not killed mid-way: {proc.stderr.read().decode()[-2000:]}"
    )
    assert json.loads((killed / "run.json").read_text())["status"] == "running"
    assert 9 <= read_train_state(last)["progress"]["step"] < 40

    run_train([f"resume={killed}"], cwd=tmp_path)
    info = json.loads((killed / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 40
    for name in ("policy.safetensors", "train_state.safetensors"):
        _assert_same_tensors(load_file(full / "checkpoints/last" / name), load_file(last / name))
    _assert_same_tensors(
        load_file(full / "checkpoints/best/policy.safetensors"),
        load_file(killed / "checkpoints/best/policy.safetensors"),
    )
    assert _train_losses(killed) == _train_losses(full)  # every step logged once, same values
    if variant == "cpu_recipe":  # snapshots written before and after the kill equal the uninterrupted ones
        for step in (10, 20, 30, 40):
            snap = f"checkpoints/step_{step:06d}/policy.safetensors"
            _assert_same_tensors(load_file(full / snap), load_file(killed / snap))


def test_ddp_two_ranks_end_with_identical_weights(tiny_dataset: Path, tmp_path: Path):
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--standalone",
        "--nproc_per_node=2",
        str(REPO / "tests/training/ddp_worker.py"),
        str(tiny_dataset),
        str(tmp_path),
    ]
    proc = subprocess.run(cmd, cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-4000:]
    w0, w1 = load_file(tmp_path / "rank0.safetensors"), load_file(tmp_path / "rank1.safetensors")
    _assert_same_tensors(w0, w1)
    o0, o1 = (json.loads((tmp_path / f"rank{r}.json").read_text()) for r in (0, 1))
    assert o0["world_size"] == o1["world_size"] == 2
    assert not set(o0["order"]) & set(o1["order"])  # each rank trains on its own share of the data
    assert sorted(o0["order"] + o1["order"]) == list(range(20))  # 2 train episodes x 10 frames
    # rank 0 alone writes checkpoints; they hold the synchronised weights
    _assert_same_tensors(load_file(tmp_path / "run/checkpoints/last/policy.safetensors"), w0)


def test_joblib_multirun_grid(tiny_dataset: Path, tmp_path: Path, run_train, find_runs):
    args = [
        "-m",
        "hydra/launcher=local",
        "hydra.launcher.n_jobs=2",
        "model=act,noiace_split",
        "seed=0,1",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
    ]
    proc = run_train(args, cwd=tmp_path, timeout=400)
    assert "Joblib" in proc.stdout + proc.stderr
    runs = find_runs(tmp_path / "outputs")
    tags = sorted(r.name for r in runs)
    assert tags == [
        "act_transfer_cube_s0",
        "act_transfer_cube_s1",
        "noiace_split_transfer_cube_s0",
        "noiace_split_transfer_cube_s1",
    ]
    assert all(json.loads((r / "run.json").read_text())["status"] == "complete" for r in runs)


def test_train_benchmark_prints_one_json_object(capsys):
    from act_iace.bench.train import main

    main(
        [
            "--models",
            "act",
            "--steps",
            "3",
            "--warmup",
            "0",
            "--episodes",
            "2",
            "--length",
            "20",
            "--workers",
            "0",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert set(out["subjects"]) == {"baseline_original_act", "act", "act+cache"}
    assert set(out["ratio_vs_baseline"]) == {"act", "act+cache"}
    for subject in out["subjects"].values():
        assert subject["samples_per_s"] > 0 and subject["gflop_per_step"] > 0
    # the baseline computes 6 dead decoder layers forward; the cached run skips the backbone
    flops = {k: v["gflop_per_step"] for k, v in out["subjects"].items()}
    assert flops["baseline_original_act"] > flops["act"] > flops["act+cache"]


def test_rank_by_success_keeps_top_checkpoints_and_changes_no_weights(
    tiny_dataset: Path, tmp_path: Path, run_train
):
    """train.success_episodes > 0: every checkpoint is rolled out in the real sim env (spawned workers),
    the best is kept under checkpoints/top/, eval.py checkpoint=top evaluates it, and the training
    itself is bit-identical to a run without the hook (its RNG use is undone)."""
    common = [
        "model=act",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "train.epochs=null",
        "train.max_steps=4",
        "train.ckpt_every_steps=2",
    ]
    plain, ranked = tmp_path / "plain", tmp_path / "ranked"
    run_train([*common, f"hydra.run.dir={plain}"], cwd=tmp_path)
    # eval.chunk_steps=null: smoke's chunks of 8 played whole (the profile's 25 is longer than one)
    hook = [
        "train.success_episodes=1",
        "train.success_workers=1",
        "train.success_top_k=1",
        "eval.chunk_steps=null",
    ]
    run_train([*common, *hook, f"hydra.run.dir={ranked}"], cwd=tmp_path, timeout=400)
    top = json.loads((ranked / "checkpoints" / "top.json").read_text())
    assert len(top) == 1 and top[0]["step"] in (2, 4) and 0.0 <= top[0]["score"] <= 1.0
    assert [p.name for p in (ranked / "checkpoints" / "top").iterdir()] == [f"step_{top[0]['step']}"]
    scores = [json.loads(x) for x in (ranked / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in scores if "hook/score" in r] == [2, 4]
    _assert_same_tensors(
        load_file(ranked / "checkpoints" / "last" / "policy.safetensors"),
        load_file(plain / "checkpoints" / "last" / "policy.safetensors"),
    )
    assert _train_losses(ranked) == _train_losses(plain)
    proc = subprocess.run(
        [sys.executable, str(REPO / "eval.py"), f"run_dir={ranked}", "checkpoint=top", "episodes=1",
         "workers=1", "videos=0", "max_steps=3", "chunk_steps=null"],
        cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = json.loads((ranked / "eval" / "eval_results.json").read_text())
    assert results["checkpoint"] == "top" and results["eval_seeds"] == [100000]


def test_torchrun_train_py_leaves_one_run_directory(tiny_dataset: Path, tmp_path: Path, run_train):
    """Every rank composes its own run directory (timestamps can differ by a second; here the rank is in
    the name, so they always differ); only rank 0's stays, the others leave nothing behind."""
    launcher = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2"]
    args = ["train=smoke", f"task.dataset_dir={tiny_dataset}", "train.epochs=null", "train.max_steps=2"]
    run_train(
        [*args, "hydra.run.dir=outputs/run_r${oc.env:RANK}"], cwd=tmp_path, launcher=launcher, timeout=300
    )
    assert sorted(p.name for p in (tmp_path / "outputs").iterdir()) == ["run_r0"]
    run = tmp_path / "outputs" / "run_r0"
    assert json.loads((run / "run.json").read_text())["world_size"] == 2
    assert (run / ".hydra" / "config.yaml").is_file() and (run / "checkpoints" / "last").is_dir()


def test_a_tiny_cpu_recipe_learns_on_tiny_data(tiny_dataset: Path, tmp_path: Path, run_train):
    """The `cpu` profile at tiny sizes: the L1 falls; the policy is the recipe's (GroupNorm, no layer4)."""
    from act_iace.policy import Policy
    from act_iace.training.precision import cpu_bf16_flags

    run = tmp_path / "recipe"
    tiny = ["model.hidden_dim=32", "model.dim_feedforward=64", "model.nheads=2", "model.enc_layers=1"]
    tiny += [
        "model.local_enc_layers=1",
        "model.iace_layers=1",
        "model.chunk_size=8",
        "task.image_size=[24,32]",
    ]
    run_train(
        ["model=iace_split", "train=cpu", f"task.dataset_dir={tiny_dataset}", *tiny, "train.max_steps=150",
         "train.warmup_steps=10", "train.val_every_steps=75", "train.log_every_steps=10", "model.kl_weight=1",
         "train.batch_size=8", "model.optim.lr=1e-3", "model.optim.lr_backbone=1e-3", f"hydra.run.dir={run}"],
        cwd=tmp_path,
    )  # fmt: skip
    records = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    l1 = [r["train/l1"] for r in records if "train/l1" in r]
    assert sum(l1[-3:]) < 0.7 * sum(l1[:3]), l1  # 0.58 measured (bf16, AMX)
    info = json.loads((run / "run.json").read_text())
    assert info["precision"] == ("bf16" if cpu_bf16_flags() else "fp32")
    policy = Policy.load(run / "checkpoints" / "last")
    assert policy.model_cfg.backbone_norm == "group_norm" and policy.model_cfg.backbone_stages == 3
    keys = policy.model.state_dict().keys()
    assert not any(".body.7." in k for k in keys)  # layer4 is not built
    assert all(not isinstance(m, torch.nn.BatchNorm2d) for m in policy.model.modules())


def test_a_signal_saves_the_step_it_came_in_and_the_rerun_matches_an_uninterrupted_run(
    tiny_dataset: Path, tmp_path: Path, run_train
):
    common = [
        "model=act",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "train.epochs=null",
        "train.max_steps=16",
        "train.ckpt_every_steps=3",
        "train.val_every_steps=4",
    ]
    full = tmp_path / "full"
    run_train([*common, f"hydra.run.dir={full}"], cwd=tmp_path)
    for signame, code in (("SIGTERM", 143), ("SIGINT", 130)):
        stopped = tmp_path / signame
        # the signal arrives at the end of step 7, between the periodic checkpoints of steps 6 and 9
        env = {**ENV, "ACT_IACE_KILL_AT": f"train_step#7@{signame}"}
        env.pop("HYDRA_FULL_ERROR")  # the user's view: one line, not a traceback
        proc = subprocess.run(
            [sys.executable, str(REPO / "train.py"), *common, f"hydra.run.dir={stopped}"],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=240,
        )
        assert proc.returncode == code, proc.stderr[-3000:]
        said = f"train.py: stopped by {signame} after step 7, saved in {stopped}/checkpoints/last; continue "
        assert said + f"with python train.py resume={stopped}\n" in proc.stderr
        assert "Traceback" not in proc.stderr
        info = json.loads((stopped / "run.json").read_text())
        assert info["status"] == "interrupted" and info["step"] == 7 and info["stopped_by"] == signame
        assert read_train_state(stopped / "checkpoints" / "last")["progress"]["step"] == 7
        assert max(_train_losses(stopped)) == 7

    stopped = tmp_path / "SIGTERM"
    run_train([f"resume={stopped}"], cwd=tmp_path)  # what the grid and learn.py do with it
    info = json.loads((stopped / "run.json").read_text())
    assert info["status"] == "complete" and info["step"] == 16
    for name in ("policy.safetensors", "train_state.safetensors"):
        _assert_same_tensors(
            load_file(full / "checkpoints/last" / name), load_file(stopped / "checkpoints/last" / name)
        )
    assert _train_losses(stopped) == _train_losses(full)


def _state(pid: int) -> str:
    """The process state letter from /proc/<pid>/stat (`T`: stopped)."""
    stat = Path(f"/proc/{pid}/stat").read_text()
    return stat[stat.rindex(")") + 2]


def test_a_paused_run_leaves_the_pause_out_of_its_training_time(tiny_dataset: Path, tmp_path: Path):
    run = tmp_path / "paused"
    args = [
        "model=act",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "train.epochs=null",
        "train.max_steps=8",
        "train.log_every_steps=1",
        "train.val_every_steps=100",
        "train.ckpt_every_steps=100",
        f"hydra.run.dir={run}",
    ]  # fmt: skip (step 4: no validation)
    env = {**ENV, "ACT_IACE_KILL_AT": "train_step#3@SIGSTOP"}  # the run stops itself after step 3
    proc = subprocess.Popen([sys.executable, str(REPO / "train.py"), *args], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 240
    while _state(proc.pid) != "T":
        assert proc.poll() is None and time.monotonic() < deadline, "train.py did not stop at step 3"
        time.sleep(0.1)
    seen = time.monotonic()  # stopped by now, for 0.1 s at most before (the poll)
    time.sleep(5.0)
    os.kill(proc.pid, signal.SIGCONT)
    pause = time.monotonic() - seen
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err[-3000:]
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "complete" and pause - 0.3 <= info["train_paused_s"] <= pause + 1.0
    rows = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    logged = [r["time"] for r in rows if "train/loss" in r]  # wall clock at steps 1..8, the pause inside
    assert info["train_wall_s"] < logged[-1] - logged[0] - pause + 2.0  # + step 1; the pause is not counted
    speeds = [r["train/samples_per_s"] for r in rows if "train/samples_per_s" in r]
    assert len(speeds) == 8 and speeds[3] > 0.3 * max(speeds)  # step 4's interval held the pause
