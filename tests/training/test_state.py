"""Checkpoint state without pickle, atomic checkpoint swap, resumable data order, run-dir bookkeeping."""

from __future__ import annotations

import os
import random

import numpy as np
import pytest
import torch

from act_iace.config import TrainConfig
from act_iace.training.checkpoint import read_train_state, resolve_checkpoint, write_checkpoint
from act_iace.training.hooks import TopKBySuccess
from act_iace.training.optim import OptimConfig, WarmupCosine, build_optimizer, build_scheduler
from act_iace.training.run_dir import RunDir
from act_iace.training.sampler import ResumableSampler
from act_iace.training.state_io import load_state, rng_state, save_state, set_rng_state


def _model_and_optim(steps: int = 3):
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(4, 8), torch.nn.ReLU(), torch.nn.Linear(8, 2))
    model.backbone = torch.nn.Linear(2, 2)  # a "backbone" group with its own lr
    opt = build_optimizer(model, OptimConfig(lr=1e-2, lr_backbone=1e-3))
    sched = build_scheduler(opt, TrainConfig(scheduler="cosine", warmup_steps=2, max_steps=10), 10)
    for _ in range(steps):
        loss = model(torch.randn(5, 4)).pow(2).mean() + model.backbone(torch.randn(3, 2)).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    return model, opt, sched


def test_optimizer_scheduler_state_round_trip_without_pickle(tmp_path):
    model, opt, sched = _model_and_optim()
    assert [g["lr"] for g in opt.param_groups][1] != opt.param_groups[0]["lr"]
    save_state(tmp_path, "s", {"optimizer": opt.state_dict(), "scheduler": sched.state_dict(), "n": 3})
    assert not list(tmp_path.glob("*.pt")) and not list(tmp_path.glob("*.pkl"))
    state = load_state(tmp_path, "s")
    model2, opt2, sched2 = _model_and_optim(steps=0)
    model2.load_state_dict(model.state_dict())
    opt2.load_state_dict(state["optimizer"])
    sched2.load_state_dict(state["scheduler"])
    x = torch.randn(5, 4)
    for m, o, s in ((model, opt, sched), (model2, opt2, sched2)):
        loss = m(x).pow(2).mean()
        o.zero_grad()
        loss.backward()
        o.step()
        s.step()
    for a, b in zip(model.parameters(), model2.parameters()):
        assert torch.equal(a, b)
    assert sched.get_last_lr() == sched2.get_last_lr() and state["n"] == 3


def test_rng_state_round_trip(tmp_path):
    random.seed(1), np.random.seed(2), torch.manual_seed(3)
    save_state(tmp_path, "rng", {"rng": rng_state()})
    expected = (random.random(), np.random.rand(), torch.rand(3))
    random.seed(9), np.random.seed(9), torch.manual_seed(9)
    set_rng_state(load_state(tmp_path, "rng")["rng"])
    got = (random.random(), np.random.rand(), torch.rand(3))
    assert expected[0] == got[0] and expected[1] == got[1] and torch.equal(expected[2], got[2])


def test_warmup_cosine_schedule():
    f = WarmupCosine("cosine", warmup=2, total=10)
    assert [f(0), f(1)] == [0.5, 1.0] and f(2) == pytest.approx(1.0) and f(10) == pytest.approx(0.0)
    assert WarmupCosine("constant", 0, 10)(7) == 1.0


def test_checkpoint_swap_is_atomic_and_recovers(tmp_path):
    target = tmp_path / "checkpoints" / "last"

    def writer(tag):
        return lambda d: (d / "policy.json").write_text(tag)

    write_checkpoint(target, writer("one"), {"progress": {"step": 1}})
    write_checkpoint(target, writer("two"), {"progress": {"step": 2}})
    assert (target / "policy.json").read_text() == "two"
    assert read_train_state(target)["progress"]["step"] == 2
    assert sorted(p.name for p in target.parent.iterdir()) == ["last"]  # no temp or old dirs left
    os.replace(target, target.with_name(".last.old"))  # a kill between the two renames
    assert resolve_checkpoint(target).name == ".last.old"
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        resolve_checkpoint(tmp_path / "checkpoints" / "best")


@pytest.mark.parametrize("world", [1, 2])
def test_sampler_resumes_mid_epoch(world):
    data = list(range(23))
    for rank in range(world):
        full = ResumableSampler(data, num_replicas=world, rank=rank, seed=5)
        full.set_position(3, 0)
        order = list(full)
        resumed = ResumableSampler(data, num_replicas=world, rank=rank, seed=5)
        resumed.set_position(3, 8)
        assert list(resumed) == order[8:] and len(resumed) == len(order) - 8
        other = ResumableSampler(data, num_replicas=world, rank=rank, seed=5)
        other.set_position(4, 0)
        assert list(other) != order  # the order changes per epoch


def test_metrics_truncated_on_resume(tmp_path):
    rd = RunDir(tmp_path)
    for step in (1, 2, 3, 4):
        rd.append_metrics({"step": step, "train/loss": 1.0 / step})
    with open(rd.metrics, "a") as f:
        f.write('{"step": 5, "train/lo')  # torn by a kill
    rd.truncate_metrics(after_step=2)
    assert [r["step"] for r in rd.read_metrics()] == [1, 2]
    info = rd.write_run_json("running", model="act")
    assert info["status"] == "running" and rd.read_run_json()["model"] == "act"
    with pytest.raises(ValueError, match="status 'done'"):
        rd.write_run_json("done")


def test_top_k_hook_keeps_the_best_scores(tmp_path):
    last = tmp_path / "checkpoints" / "last"
    scores = iter([0.2, 0.9, 0.5, 0.1])
    hook = TopKBySuccess(lambda d: next(scores), k=2)
    for step in (10, 20, 30, 40):
        write_checkpoint(
            last,
            lambda d, s=step: [(d / n).write_text(str(s)) for n in ("policy.json", "policy.safetensors")],
        )
        hook(step, last)
    top = sorted(p.name for p in (tmp_path / "checkpoints" / "top").iterdir())
    assert top == ["step_20", "step_30"]
    assert (tmp_path / "checkpoints" / "top" / "step_20" / "policy.json").read_text() == "20"


def test_top_k_hook_restores_the_rng_streams(tmp_path):
    last = tmp_path / "checkpoints" / "last"
    write_checkpoint(last, lambda d: [(d / n).write_text("x") for n in ("policy.json", "policy.safetensors")])

    def greedy_score(_):  # a scorer that draws from every stream (e.g. builds a model, samples seeds)
        torch.rand(100), np.random.rand(10), random.random()
        return 0.5

    torch.manual_seed(1), np.random.seed(1), random.seed(1)
    TopKBySuccess(greedy_score, k=1)(10, last)
    after_hook = (torch.rand(3), np.random.rand(3), random.random())
    torch.manual_seed(1), np.random.seed(1), random.seed(1)
    untouched = (torch.rand(3), np.random.rand(3), random.random())
    torch.testing.assert_close(after_hook[0], untouched[0], rtol=0, atol=0)
    np.testing.assert_array_equal(after_hook[1], untouched[1])
    assert after_hook[2] == untouched[2]
