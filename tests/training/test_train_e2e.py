"""End to end through `train.py` (subprocesses, real HDF5, real checkpoints, tiny sizes)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from act_iace.config import TrainConfig, register_resolvers
from act_iace.data.observation import ObservationSpec
from act_iace.data.split import split_episodes
from act_iace.models import MODELS
from act_iace.policy import Policy
from act_iace.training import run_config_from_dict
from act_iace.training.checkpoint import read_train_state
from act_iace.training.data_setup import build_data
from act_iace.training.feature_cache import FeatureCache
from act_iace.training.precision import cpu_name
from aloha_spec import CAMERAS

REPO = Path(__file__).resolve().parents[2]


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def test_all_five_models_train_from_one_command(tiny_dataset: Path, tmp_path: Path, run_train, find_runs):
    models = ",".join(sorted(MODELS))
    run_train(["-m", f"model={models}", "train=smoke", f"task.dataset_dir={tiny_dataset}"], cwd=tmp_path)
    runs = find_runs(tmp_path / "outputs")
    assert sorted(read_json(r / "run.json")["model"] for r in runs) == sorted(MODELS)
    for run in runs:
        info = read_json(run / "run.json")
        assert info["status"] == "complete" and info["step"] == info["total_steps"] > 0, info
        assert run.name.endswith(f"{info['model']}_transfer_cube_s0")
        for name in ("config.yaml", "norm_stats.json", "split.json", "metrics.jsonl"):
            assert (run / name).is_file(), name
        assert list((run / "tb").glob("events.out.tfevents.*"))
        metrics = [line for line in (run / "metrics.jsonl").read_text().splitlines()]
        assert any('"val/loss"' in m for m in metrics) and any('"train/kl"' in m for m in metrics)
        assert read_train_state(run / "checkpoints" / "last")["progress"]["step"] == info["step"]
        policy = Policy.load(run / "checkpoints" / "best")
        assert policy.model_cfg.name == info["model"]
        assert policy.observation == ObservationSpec(
            "transfer_cube", CAMERAS, (24, 32), stride=2, source_size=(24, 32), jpeg_quality=None
        )  # raw 24x32 frames in the files, nothing resized
        assert policy.trained_on == {"seed": 0, "demo_seeds": [0, 1, 2]}
        obs = {"qpos": torch.zeros(1, 14), "images": torch.zeros(1, 4, 3, 24, 32, dtype=torch.uint8)}
        assert policy.predict_chunk(obs).shape == (1, 8, 14)


def test_non_finite_loss_stops_and_keeps_the_last_good_checkpoint(
    tiny_dataset: Path, tmp_path: Path, run_train, find_runs
):
    # lr 1e30 makes the weights ~1e30 after one step, so the second forward overflows to inf/NaN
    args = [
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "model.optim.lr=1e30",
        "train.ckpt_every_steps=1",
        "train.val_every_steps=1",
        "model.dropout=0",
    ]
    proc = run_train(args, cwd=tmp_path, check=False)
    assert proc.returncode != 0
    assert "non-finite loss at step 2" in proc.stderr
    (run,) = find_runs(tmp_path / "outputs")
    info = read_json(run / "run.json")
    assert info["status"] == "failed" and "non-finite loss at step 2" in info["error"]
    assert read_train_state(run / "checkpoints" / "last")["progress"]["step"] == 1
    state = Policy.load(run / "checkpoints" / "last").model.state_dict()
    assert all(torch.isfinite(v).all() for v in state.values())


def _tiny_cfg(dataset: Path, *overrides: str):
    register_resolvers()
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose(
            config_name="config", overrides=["train=smoke", f"task.dataset_dir={dataset}", *overrides]
        )
    return run_config_from_dict(OmegaConf.to_container(cfg, resolve=True))


def test_cached_features_give_the_same_loss_as_images(tiny_dataset: Path):
    cfg = _tiny_cfg(
        tiny_dataset, "model=iace_split", "model.freeze_backbone=true", "train.feature_cache=true"
    )
    data = build_data(cfg)
    torch.manual_seed(0)
    policy = Policy(cfg.model, data.norm_stats).eval()
    cache = FeatureCache.build(policy.model.image_features, data.frames, batch_size=7)
    assert cache.num_frames == data.frames.shape[0]
    batch = torch.utils.data.default_collate([data.train[i] for i in (0, 5, 11)])
    with torch.no_grad():
        loss_images, _ = policy.compute_loss(batch)
        loss_features, _ = policy.compute_loss(cache.attach(batch, "cpu"))
    assert "images" not in cache.attach(batch, "cpu")
    torch.testing.assert_close(loss_features, loss_images, rtol=1e-5, atol=1e-6)


def test_feature_cache_run_learns(tiny_dataset: Path, tmp_path: Path, run_train, find_runs):
    args = [
        "model=act",
        "train=smoke",
        f"task.dataset_dir={tiny_dataset}",
        "model.freeze_backbone=true",
        "train.feature_cache=true",
        "train.epochs=null",
        "train.max_steps=40",
        "train.val_every_steps=20",
        "model.kl_weight=0",
        "model.optim.lr=3e-3",
    ]
    run_train(args, cwd=tmp_path)
    (run,) = find_runs(tmp_path / "outputs")
    losses = [
        r["train/l1"]
        for r in map(json.loads, (run / "metrics.jsonl").read_text().splitlines())
        if "train/l1" in r
    ]
    assert len(losses) == 40
    assert sum(losses[-5:]) / 5 < 0.85 * sum(losses[:5]) / 5, losses


def test_snapshots_keep_the_policy_and_its_training_time(tiny_dataset: Path, tmp_path: Path, run_train):
    run = tmp_path / "run"
    args = ["train=smoke", f"task.dataset_dir={tiny_dataset}", "train.epochs=null", "train.max_steps=7"]
    run_train([*args, "train.keep_every_steps=3", f"hydra.run.dir={run}"], cwd=tmp_path)
    snaps = sorted((run / "checkpoints").glob("step_*"))
    assert [s.name for s in snaps] == ["step_000003", "step_000006", "step_000007"]  # and the final step
    times = [read_json(s / "train_time.json") for s in snaps]
    assert [t["step"] for t in times] == [3, 6, 7]
    assert 0 < times[0]["train_wall_s"] <= times[1]["train_wall_s"] <= times[2]["train_wall_s"]
    assert times[0]["precision"] in ("bf16", "fp32")
    info = read_json(run / "run.json")
    assert info["precision"] == "fp32"  # the smoke profile has amp off
    assert info["train_wall_s"] == times[-1]["train_wall_s"]  # run.json keeps the whole training time
    assert info["cpu"] == cpu_name()  # the machine that decided the precision
    final, last = (
        Policy.load(snaps[-1]).model.state_dict(),
        Policy.load(run / "checkpoints/last").model.state_dict(),
    )
    assert all(torch.equal(final[k], last[k]) for k in final)
    val = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert any("val/l1_first" in r for r in val)  # the first-frame chunk error is logged with validation


def test_split_seed_fixes_the_validation_split_across_training_seeds(tiny_dataset: Path):
    n, fraction = 3, 0.34  # tiny_dataset's episodes, the smoke profile's val_fraction
    other = next(s for s in range(1, 50) if split_episodes(n, fraction, s) != split_episodes(n, fraction, 0))
    by_seed = build_data(_tiny_cfg(tiny_dataset, f"seed={other}")).split
    assert (by_seed.train, by_seed.val, by_seed.seed) == (*split_episodes(n, fraction, other), other)
    for seed in (0, other):  # split_seed=0: both training seeds hold out what seed 0 would
        split = build_data(_tiny_cfg(tiny_dataset, f"seed={seed}", "train.split_seed=0")).split
        assert (split.train, split.val, split.seed) == (*split_episodes(n, fraction, 0), 0)


def test_negative_split_seed_is_one_clear_error():
    with pytest.raises(ValueError, match=r"train\.split_seed: must be >= 0 or null, got -1"):
        TrainConfig(split_seed=-1)
