"""The EMA of the weights (`train.ema_decay`, act_iace/training/ema.py): beside the raw weights, never in
their way. Real train.py runs at the smoke sizes (iace_split: dropout draws from the RNG every step)."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file
from torch import nn

from act_iace.config import TrainConfig
from act_iace.policy import EMA_DIR, Policy
from act_iace.training.checkpoint import read_train_state
from act_iace.training.ema import WeightEMA, ema_decay_at

REPO = Path(__file__).resolve().parents[2]
DECAY = 0.9
STEPS = 8  # two epochs of the tiny dataset (5 steps each): an epoch boundary inside the run
EMA = [f"train.ema_decay={DECAY}"]


def train(run: Path, *args: str, kill_at: str | None = None, expect: int = 0) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("HYDRA_FULL_ERROR", "ACT_IACE_KILL_AT")}
    env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", **({"ACT_IACE_KILL_AT": kill_at} if kill_at else {}))
    cmd = [sys.executable, str(REPO / "train.py"), *args]
    if not any(a.startswith("resume=") for a in args):
        cmd.append(f"hydra.run.dir={run}")
    proc = subprocess.run(cmd, cwd=run.parent, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == expect, f"{cmd} -> {proc.returncode}:\n{proc.stderr[-3000:]}"
    return proc


def common(dataset: Path) -> list[str]:
    return ["model=iace_split", "train=smoke", f"task.dataset_dir={dataset}", "train.epochs=null",
            f"train.max_steps={STEPS}", "train.ckpt_every_steps=3", "train.keep_every_steps=4"]  # fmt: skip


@pytest.fixture(scope="module")
def runs(tiny_dataset: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The same run with the EMA off and on."""
    root = tmp_path_factory.mktemp("ema")
    out = {"off": root / "off", "on": root / "on"}
    train(out["off"], *common(tiny_dataset))
    train(out["on"], *common(tiny_dataset), *EMA)
    return out


def metrics(run: Path) -> list[dict]:
    """Every logged record, less its wall-clock time and rate (two runs never share them, EMA or not)."""
    lines = (run / "metrics.jsonl").read_text().splitlines()
    clock = ("time", "train/samples_per_s")
    return [{k: v for k, v in json.loads(x).items() if k not in clock} for x in lines]


def same_tensors(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor]) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


POLICY_DIRS = ["last", "best", "step_000004", "step_000008"]


@pytest.mark.slow  # two real training runs (the module's `runs`): end to end, in make test-slow
def test_raw_weights_losses_and_metrics_are_bit_identical_with_the_ema_on(runs):
    off, on = runs["off"], runs["on"]
    assert len(metrics(off)) > STEPS and metrics(on) == metrics(off)  # losses, grad norm, lr, val/*
    for name in POLICY_DIRS:
        raw = load_file(on / "checkpoints" / name / "policy.safetensors")
        assert same_tensors(raw, load_file(off / "checkpoints" / name / "policy.safetensors")), name
        assert not (off / "checkpoints" / name / EMA_DIR).exists()
    # the optimizer moments, scheduler, RNG streams and data position too: all of the state but the EMA
    state_on = load_file(on / "checkpoints/last/train_state.safetensors")
    state_off = load_file(off / "checkpoints/last/train_state.safetensors")
    assert same_tensors({k: v for k, v in state_on.items() if not k.startswith("s.ema.")}, state_off)
    meta_on = read_train_state(on / "checkpoints/last")
    meta_off = read_train_state(off / "checkpoints/last")
    assert meta_on.pop("ema")["updates"] == STEPS
    for meta in (meta_on, meta_off):
        meta["progress"].pop("train_wall_s")  # wall-clock time
        meta["progress"].pop("train_paused_s")  # wall-clock too (0 unless the test was paused)
    assert meta_on["progress"] == meta_off["progress"] and meta_on["scheduler"] == meta_off["scheduler"]


@pytest.mark.slow  # two real training runs (the module's `runs`): end to end, in make test-slow
def test_every_policy_checkpoint_holds_the_average_beside_the_raw_weights(runs):
    for name in POLICY_DIRS:
        ckpt = runs["on"] / "checkpoints" / name
        averaged = Policy.load(ckpt / EMA_DIR)
        raw = Policy.load(ckpt)
        assert averaged.averaging["kind"] == "ema" and raw.averaging is None
        assert averaged.observation == raw.observation and averaged.model_cfg == raw.model_cfg
        a, r = averaged.model.state_dict(), raw.model.state_dict()
        assert a.keys() == r.keys() and any(not torch.equal(a[k], r[k]) for k in a)
    last = json.loads((runs["on"] / "checkpoints/last" / EMA_DIR / "policy.json").read_text())
    assert last["averaging"] == {"kind": "ema", "decay": DECAY, "power": 0.75, "updates": STEPS}
    # what checkpoints/last/ema holds is the training state's average at that step
    state = read_train_state(runs["on"] / "checkpoints/last")["ema"]["averages"]
    saved = load_file(runs["on"] / "checkpoints/last" / EMA_DIR / "policy.safetensors")
    assert state and all(torch.equal(saved[k], v) for k, v in state.items())


@pytest.mark.slow  # two real training runs (the module's `runs`): end to end, in make test-slow
def test_resume_after_a_kill_continues_the_average_exactly(runs, tiny_dataset: Path):
    killed = runs["on"].parent / "killed"
    train(killed, *common(tiny_dataset), *EMA, kill_at="train_step#5", expect=-9)  # last: step 3
    assert read_train_state(killed / "checkpoints/last")["progress"]["step"] == 3
    train(killed, f"resume={killed}")
    for name in ["last", "step_000004", "step_000008"]:
        for sub in ("", EMA_DIR):
            path = Path("checkpoints") / name / sub / "policy.safetensors"
            assert same_tensors(load_file(killed / path), load_file(runs["on"] / path)), path
    full = load_file(runs["on"] / "checkpoints/last/train_state.safetensors")
    assert same_tensors(load_file(killed / "checkpoints/last/train_state.safetensors"), full)


def test_the_average_is_the_hand_computed_one():
    """Constant decay 3/4 on values whose averages are exact in binary: equality, not closeness."""
    torch.manual_seed(0)
    model = nn.Sequential(nn.Linear(2, 2), nn.BatchNorm1d(2))
    params = list(model.parameters())

    def set_params(scale: float) -> list[torch.Tensor]:
        with torch.no_grad():
            for i, p in enumerate(params):
                p.copy_(torch.arange(p.numel(), dtype=torch.float32).view_as(p) * scale + i)
        return [p.detach().clone() for p in params]

    x0 = set_params(1.0)
    ema = WeightEMA(model, decay=0.75, power=None)
    x1 = set_params(2.0)
    ema.update(model)
    e1 = [0.75 * a + 0.25 * b for a, b in zip(x0, x1)]
    x2 = set_params(-4.0)
    ema.update(model)
    e2 = [0.75 * a + 0.25 * b for a, b in zip(e1, x2)]
    assert all(torch.equal(a, e) for a, e in zip(ema.averages.values(), e2)) and ema.updates == 2
    model.train()(torch.ones(4, 2))  # moves BatchNorm's running statistics and its integer counter
    state = ema.averaged_state(model)
    assert all(torch.equal(state[n], e) for n, e in zip(ema.averages, e2))
    for name in ("1.running_mean", "1.running_var", "1.num_batches_tracked"):  # copied, not averaged
        assert name not in ema.averages and torch.equal(state[name], model.state_dict()[name])
    assert state["1.num_batches_tracked"].dtype == torch.int64


def test_the_warmup_starts_the_average_at_the_first_steps_weights():
    assert ema_decay_at(0, 0.999, 0.75) == 0.0
    assert ema_decay_at(1, 0.999, 0.75) == pytest.approx(1 - 2**-0.75)  # 0.405
    assert ema_decay_at(3399, 0.999, 0.75) == pytest.approx(1 - 3400**-0.75)  # 0.9977: below the cap
    assert ema_decay_at(20000, 0.999, 0.75) == 0.999 and ema_decay_at(0, 0.999, None) == 0.999
    model = nn.Linear(3, 2)
    ema = WeightEMA(model, decay=0.999, power=0.75)
    with torch.no_grad():
        model.weight.add_(1.0)
    ema.update(model)
    assert torch.equal(ema.averages["weight"], model.weight.detach())  # d_0 = 0: the random init is gone
    before = ema.averages["weight"].clone()
    with torch.no_grad():
        model.weight.mul_(3.0)
    ema.update(model)
    d1 = 1 - 2**-0.75
    torch.testing.assert_close(ema.averages["weight"], d1 * before + (1 - d1) * model.weight.detach())


@pytest.mark.parametrize("key, value", [("ema_decay", 1.0), ("ema_decay", 0.0), ("ema_power", 0.0)])
def test_bad_decay_values_name_the_key(key: str, value: float):
    with pytest.raises(ValueError, match=rf"^train\.{key}: must be in \(0, 1"):
        TrainConfig(**{key: value})


def test_a_bad_decay_on_the_command_line_is_one_line_and_exit_2(tmp_path: Path, tiny_dataset: Path):
    proc = train(tmp_path / "run", "train=smoke", f"task.dataset_dir={tiny_dataset}", "train.ema_decay=1.5",
                 expect=2)  # fmt: skip
    assert proc.stderr.strip().splitlines() == [
        "train.py: error: config: train.ema_decay: must be in (0, 1) (null: no EMA), got 1.5"
    ]


@pytest.mark.slow  # two real training runs (the module's `runs`): end to end, in make test-slow
def test_eval_with_weights_ema_rolls_out_the_average_and_records_it(runs):
    from act_iace.evaluation.checkpoints import checkpoint_dir
    from act_iace.evaluation.rollout import EvalSettings, evaluate

    run = runs["on"]
    assert checkpoint_dir(run, "last", "ema") == run / "checkpoints/last" / EMA_DIR
    assert checkpoint_dir(run, "last") == run / "checkpoints/last"
    settings = EvalSettings(episodes=1, mode="ensemble", max_steps=2, workers=1, videos=0, checkpoint="last",
                            weights="ema")  # fmt: skip
    res = evaluate(run, settings, log=lambda *_: None)
    on_disk = json.loads((run / "eval/eval_results.json").read_text())
    assert res["weights"] == on_disk["weights"] == on_disk["settings"]["weights"] == "ema"
    (episode,) = [json.loads(x) for x in (run / "eval/episodes.jsonl").read_text().splitlines()]
    assert episode["settings"]["weights"] == "ema"  # an ema episode never resumes a raw evaluation
    raw = evaluate(run, dataclasses.replace(settings, weights="raw", fresh=True), log=lambda *_: None)
    (episode,) = [json.loads(x) for x in (run / "eval/episodes.jsonl").read_text().splitlines()]
    assert raw["weights"] == "raw" and "weights" not in episode["settings"]  # as records were before it


def eval_py(*args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "HYDRA_FULL_ERROR"}
    cmd = [sys.executable, str(REPO / "eval.py"), *args]
    return subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow  # two real training runs (the module's `runs`): end to end, in make test-slow
def test_eval_of_ema_weights_a_run_without_them_lacks_is_one_line_and_exit_2(runs):
    off = runs["off"]
    proc = eval_py(f"run_dir={off}", "checkpoint=last", "weights=ema", "episodes=1")
    assert proc.returncode == 2, proc.stderr[-2000:]
    (line,) = proc.stderr.strip().splitlines()
    last = off / "checkpoints/last"
    assert line.startswith(f"eval.py: error: weights=ema: {last} holds no averaged weights")
    assert "trained without train.ema_decay" in line
    proc = eval_py(f"run_dir={runs['on']}", "checkpoint=last", "weights=mean")
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        "eval.py: error: config: eval.weights: unknown 'mean'; known: raw, ema"
    ]
