"""Policy: normalisation, loss, execution modes, checkpoints (for every registered model)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import torch

from act_iace.data.normalize import NormStats
from act_iace.models import MODELS
from act_iace.models.config import tiny_config
from act_iace.policy import (
    CONFIG_FILE,
    WEIGHTS_FILE,
    Execution,
    Policy,
    check_execution,
    offline_temporal_ensemble,
)
from act_iace.user_errors import UserError

D, K, N_CAM, H, W = 14, 6, 4, 32, 32


def norm_stats() -> NormStats:
    rng = np.random.default_rng(0)
    return NormStats(
        qpos_mean=rng.normal(size=D).astype(np.float32),
        qpos_std=rng.uniform(0.5, 2.0, size=D).astype(np.float32),
        action_mean=rng.normal(size=D).astype(np.float32),
        action_std=rng.uniform(0.5, 2.0, size=D).astype(np.float32),
    )


def make_policy(name: str, **execution) -> Policy:
    """A tiny policy (chunk K); `execution`: Execution's fields (none: the paper's temporal ensembling)."""
    torch.manual_seed(0)
    ex = Execution(**execution) if execution else None
    return Policy(tiny_config(name, chunk_size=K, dropout=0.1), norm_stats(), ex)


def batch(seed: int = 0, b: int = 2) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    is_pad = torch.zeros(b, K, dtype=torch.bool)
    is_pad[0, -2:] = True
    return {
        "qpos": torch.randn(b, D, generator=g),
        "images": torch.randint(0, 256, (b, N_CAM, 3, H, W), dtype=torch.uint8, generator=g),
        "action": torch.randn(b, K, D, generator=g),
        "is_pad": is_pad,
    }


def obs(seed: int) -> dict[str, np.ndarray]:
    x = batch(seed, b=1)
    return {"qpos": x["qpos"][0].numpy(), "images": x["images"][0].numpy()}


@pytest.mark.parametrize("name", list(MODELS))
def test_save_load_round_trip_is_bit_equal(name: str, tmp_path) -> None:
    policy = make_policy(name, mode="chunk", chunk_steps=3)
    loss, _ = policy.compute_loss(batch())
    loss.backward()  # weights are still the init ones; round trip must hold for any state
    policy.save(tmp_path / "ckpt")
    assert sorted(p.name for p in (tmp_path / "ckpt").iterdir()) == [CONFIG_FILE, WEIGHTS_FILE]
    loaded = Policy.load(tmp_path / "ckpt")
    assert loaded.model_cfg == policy.model_cfg and loaded.norm_stats == policy.norm_stats
    assert loaded.execution == policy.execution
    x = batch(1)
    assert torch.equal(loaded.predict_chunk(x), policy.predict_chunk(x))


def test_checkpoint_json_is_readable_and_load_refuses_bad_files(tmp_path) -> None:
    policy = make_policy("act")
    policy.save(tmp_path)
    meta = json.loads((tmp_path / CONFIG_FILE).read_text())
    assert meta["model"]["name"] == "act" and len(meta["norm_stats"]["qpos_mean"]) == D
    del meta["execution"]
    (tmp_path / CONFIG_FILE).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"policy\.json: execution: missing"):
        Policy.load(tmp_path)
    (tmp_path / WEIGHTS_FILE).unlink()
    with pytest.raises(FileNotFoundError, match="policy.safetensors: missing"):
        Policy.load(tmp_path)


def test_loss_parts_and_normalisation() -> None:
    policy = make_policy("iace_split")
    policy.eval()  # z = mu: the parts can be recomputed by hand
    x = batch()
    loss, parts = policy.compute_loss(x)
    assert set(parts) == {"l1", "kl", "loss"}
    torch.testing.assert_close(loss, parts["l1"] + 10.0 * parts["kl"])
    qpos_n = (x["qpos"] - torch.from_numpy(policy.norm_stats.qpos_mean)) / torch.from_numpy(
        policy.norm_stats.qpos_std
    )
    act_n = (x["action"] - policy.action_mean) / policy.action_std
    out = policy.model(qpos_n, images=x["images"].float() / 255, actions=act_n, is_pad=x["is_pad"])
    valid = ~x["is_pad"]
    torch.testing.assert_close(parts["l1"], (out.actions - act_n).abs()[valid].mean())


@pytest.mark.parametrize("name", ["act", "iace_split"])
def test_padded_steps_do_not_change_the_loss(name: str) -> None:
    policy = make_policy(name).train()  # CVAE sampling + dropout: same seed -> same noise
    x = batch()
    y = {k: v.clone() for k, v in x.items()}
    y["action"][0, -2:] += 100.0
    torch.manual_seed(7)
    a, _ = policy.compute_loss(x)
    torch.manual_seed(7)
    b, _ = policy.compute_loss(y)
    assert torch.equal(a, b)
    z = {k: v.clone() for k, v in x.items()}
    z["action"][0, 0] += 100.0  # a valid step: must change it
    torch.manual_seed(7)
    c, _ = policy.compute_loss(z)
    assert not torch.equal(a, c)


def test_cached_features_give_the_same_loss() -> None:
    policy = make_policy("noiace_single").eval()
    x = batch()
    feats = policy.model.image_features(x["images"].float() / 255)
    a, _ = policy.compute_loss(x)
    b, _ = policy.compute_loss({**x, "features": feats, "images": None})
    torch.testing.assert_close(a, b)


def test_predict_chunk_is_deterministic_and_in_raw_units() -> None:
    policy = make_policy("iace_single").train()
    o = obs(3)
    a, b = policy.predict_chunk(o), policy.predict_chunk(o)
    assert a.shape == (1, K, D) and torch.equal(a, b)
    assert policy.training  # mode restored
    qpos_n = policy.normalize_qpos(torch.from_numpy(o["qpos"]))[None]
    policy.eval()
    raw = policy.model(qpos_n, images=torch.from_numpy(o["images"])[None].float() / 255).actions
    torch.testing.assert_close(a, raw * policy.action_std + policy.action_mean)


@pytest.mark.parametrize("k", [0.01, 0.3])
def test_select_action_ensembles_like_the_offline_formula(k: float) -> None:
    policy = make_policy("noiace_split", mode="ensemble", k=k)
    steps = 2 * K + 3
    chunks = np.stack([policy.predict_chunk(obs(t))[0].numpy() for t in range(steps)])
    for _ in range(2):  # the second pass checks reset()
        policy.reset()
        online = np.stack([policy.select_action(obs(t)) for t in range(steps)])
        np.testing.assert_allclose(online, offline_temporal_ensemble(chunks, k), rtol=1e-5, atol=1e-5)


def test_chunked_execution_queries_every_n_steps() -> None:
    policy = make_policy("act", mode="chunk", chunk_steps=4)
    actions = [policy.select_action(obs(t)) for t in range(9)]
    for start in (0, 4, 8):
        chunk = policy.predict_chunk(obs(start))[0].numpy()
        for j in range(min(4, 9 - start)):
            np.testing.assert_array_equal(actions[start + j], chunk[j])
    assert actions[0].shape == (D,) and actions[0].dtype == np.float32


def test_chunk_steps_longer_than_the_chunk_are_refused_not_capped(tmp_path) -> None:
    message = r"^chunk_steps: 25 is longer than the model's chunk_size 6; give chunk_steps <= 6, or null"
    with pytest.raises(UserError, match=message):
        make_policy("act", mode="chunk", chunk_steps=25)
    make_policy("act", mode="chunk", chunk_steps=K).save(tmp_path)  # the longest that fits
    longer = "^" + re.escape(f"{tmp_path / CONFIG_FILE}: execution: chunk_steps: 7 is longer than")
    with pytest.raises(UserError, match=longer):
        Policy.load(tmp_path, execution=Execution("chunk", chunk_steps=K + 1))
    with pytest.raises(UserError, match=longer):
        check_execution(tmp_path, Execution("chunk", chunk_steps=K + 1))  # the same, without a model
    check_execution(tmp_path, Execution("chunk", chunk_steps=K))


def test_a_policy_json_of_before_the_execution_type_loads(tmp_path) -> None:
    """policy.json files written by ExecutionConfig hold every field, `n_steps` for `chunk_steps`."""
    make_policy("act").save(tmp_path)
    meta = json.loads((tmp_path / CONFIG_FILE).read_text())
    assert meta["execution"] == {"mode": "ensemble", "k": 0.01}
    for old, new in (
        ({"mode": "chunk", "k": 0.02, "n_steps": 3}, Execution("chunk", 0.02, 3)),
        ({"mode": "ensemble", "k": 0.01, "n_steps": None}, Execution("ensemble", 0.01)),
    ):
        (tmp_path / CONFIG_FILE).write_text(json.dumps({**meta, "execution": old}))
        assert Policy.load(tmp_path).execution == new
    (tmp_path / CONFIG_FILE).write_text(json.dumps({**meta, "execution": {"mode": "chunk", "steps": 3}}))
    with pytest.raises(UserError, match=r"policy\.json: execution: unknown keys \['steps'\]"):
        Policy.load(tmp_path)


def test_whole_chunks_query_once_per_chunk() -> None:
    policy = make_policy("act", mode="chunk").eval()  # chunk_steps None: the chunk size, 6
    calls = []
    real = policy.predict_chunk
    policy.predict_chunk = lambda obs: calls.append(1) or real(obs)
    x = batch(0, b=1)
    for _ in range(13):
        policy.select_action({"qpos": x["qpos"], "images": x["images"]})
    assert len(calls) == 3  # steps 0, 6 and 12


def test_select_action_refuses_a_batch() -> None:
    policy = make_policy("act")
    x = batch(0, b=2)
    with pytest.raises(ValueError, match="select_action: obs must hold one observation, got a batch of 2"):
        policy.select_action({"qpos": x["qpos"], "images": x["images"]})
