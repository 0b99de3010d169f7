import numpy as np
import pytest
import torch

from act_iace.data.normalize import NormStats
from act_iace.evaluation.attention import attention_from_checkpoint, iace_attention
from act_iace.models import ModelConfig, build_model
from act_iace.policy import Policy

TINY = dict(hidden_dim=32, dim_feedforward=64, nheads=2, enc_layers=1, local_enc_layers=1, iace_layers=2,
            chunk_size=4, latent_dim=8, pretrained_backbone=False)  # fmt: skip


def _model(name: str, **kw):
    torch.manual_seed(0)
    return build_model(ModelConfig(name=name, **{**TINY, **kw}), load_pretrained=False)


def test_segments_and_weights():
    att = iace_attention(_model("iace_split"), torch.zeros(1, 14), torch.rand(1, 4, 3, 64, 32))
    # 64x32 image -> 2x1 = 2 tokens per camera; arm segment: CLS, z, qpos_arm + 2 wrist tokens = 5;
    # global: CLS_G, qpos + 2 scene cameras x 2 tokens = 6
    assert att.bounds == {"left": (0, 5), "right": (5, 10), "global": (10, 16)}
    assert len(att.weights) == 2 and att.weights[0].shape == (16, 16)
    np.testing.assert_allclose(att.weights[-1].sum(axis=1), 1.0, atol=1e-5)
    mass = att.segment_mass()
    np.testing.assert_allclose(mass.sum(axis=1), 1.0, atol=1e-5)
    assert mass[0, 1] > 0  # left queries do look at the right arm's tokens


def test_cls_input_mode_and_hooks_removed():
    m = _model("iace_single", iace_input="cls")
    att = iace_attention(m, torch.zeros(1, 14), torch.rand(1, 4, 3, 32, 32))
    assert att.bounds["left"] == (0, 1) and att.bounds["right"] == (1, 2)
    assert all(not layer.self_attn._forward_hooks for layer in m.iace.layers)


@pytest.mark.parametrize("name", ["act", "noiace_split"])
def test_models_without_iace_are_refused(name):
    with pytest.raises(ValueError, match="no IACE encoder"):
        iace_attention(_model(name), torch.zeros(1, 14), torch.rand(1, 4, 3, 32, 32))


def test_from_checkpoint(tmp_path):
    cfg = ModelConfig(name="iace_split", **TINY)
    z, o = np.zeros(14, np.float32), np.ones(14, np.float32)
    Policy(cfg, NormStats(z, o, z, o), load_pretrained=False).save(tmp_path)
    obs = {
        "qpos": np.zeros(14),
        "images": np.random.default_rng(0).integers(0, 255, (4, 3, 32, 32), np.uint8),
    }
    att = attention_from_checkpoint(tmp_path, obs)
    assert att.weights[0].shape == (12, 12)


def test_pick_attention_run(tmp_path, make_run):
    from act_iace.analysis.runs import find_runs
    from act_iace.evaluation.attention import pick_attention_run

    make_run(tmp_path, "act", "lift_board", 0, None)
    split = make_run(tmp_path, "iace_split", "lift_board", 0, None)
    assert pick_attention_run(find_runs(tmp_path)) is None  # no checkpoint yet
    (split / "checkpoints" / "best").mkdir(parents=True)
    (split / "checkpoints" / "best" / "policy.json").write_text("{}")
    assert pick_attention_run(find_runs(tmp_path)) == split / "checkpoints" / "best"
