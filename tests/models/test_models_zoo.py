"""Every registered model at tiny size: shapes, backward, features= path, structure (gradients), decoders."""

from __future__ import annotations

import copy

import pytest
import torch

from act_iace.models import MODELS, build_model
from act_iace.models.config import tiny_config

CAMS = ["cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist"]
B, H, W, D, ARM = 2, 32, 64, 14, 7


def inputs(seed: int = 0, n_cam: int = 4, chunk: int = 6) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {
        "qpos": torch.randn(B, D, generator=g),
        "images": torch.rand(B, n_cam, 3, H, W, generator=g),
        "actions": torch.randn(B, chunk, D, generator=g),
        "is_pad": torch.zeros(B, chunk, dtype=torch.bool),
    }


@pytest.fixture(scope="module")
def zoo() -> dict[str, torch.nn.Module]:
    torch.manual_seed(0)
    return {name: build_model(tiny_config(name)).eval() for name in MODELS}


def test_registry_is_the_design_zoo() -> None:
    assert list(MODELS) == ["act", "iace_single", "iace_split", "noiace_single", "noiace_split"]


def test_unknown_model_lists_known_names() -> None:
    with pytest.raises(ValueError, match="unknown model 'bogus'; known: act, iace_single"):
        build_model(tiny_config("bogus"))


@pytest.mark.parametrize("name", list(MODELS))
def test_forward_backward(name: str) -> None:
    torch.manual_seed(0)
    model = build_model(tiny_config(name, dropout=0.1)).train()
    x = inputs()
    out = model(x["qpos"], images=x["images"], actions=x["actions"], is_pad=x["is_pad"])
    assert out.actions.shape == (B, 6, D)
    assert out.mu.shape == out.logvar.shape == (B, 32)
    (out.actions.square().mean() + out.mu.square().mean()).backward()
    no_grad = {
        n for n, p in model.named_parameters() if p.requires_grad and (p.grad is None or not p.grad.any())
    }
    # DETR/ACT decoders start from tgt = 0: layer 0's self-attention then mixes identical (zero) values, so
    # its q/k weights never matter and its out_proj/norm1 see zeros until the biases move. Nothing else.
    expected = {
        f"decoders.{d}.layers.0.{p}"
        for d in range(len(model.decoders))
        for p in ("self_attn.in_proj_weight", "self_attn.out_proj.weight", "norm1.weight")
    }
    assert no_grad == expected


@pytest.mark.parametrize("name", list(MODELS))
def test_inference_has_no_latent_and_is_deterministic(name: str, zoo) -> None:
    model, x = zoo[name], inputs(1)
    a = model(x["qpos"], images=x["images"])
    b = model(x["qpos"], images=x["images"])
    assert a.mu is None and a.logvar is None
    assert torch.equal(a.actions, b.actions)
    # z = 0 at inference: the same as an explicit zero latent through the decoder path.
    feats = model.image_features(x["images"])
    z_token = model.latent_proj(torch.zeros(B, 32))
    direct = model.decode(x["qpos"], model.camera_tokens(feats), z_token)
    assert torch.equal(direct, a.actions)


@pytest.mark.parametrize("name", list(MODELS))
def test_cached_features_equal_images(name: str, zoo) -> None:
    model, x = zoo[name], inputs(2)
    feats = model.image_features(x["images"])
    assert feats.shape == (B, 4, 512, 1, 2)
    torch.testing.assert_close(
        model(x["qpos"], features=feats).actions, model(x["qpos"], images=x["images"]).actions
    )


def test_use_vae_false_has_no_cvae() -> None:
    model = build_model(tiny_config("iace_split", use_vae=False)).train()
    x = inputs()
    out = model(x["qpos"], images=x["images"], actions=x["actions"], is_pad=x["is_pad"])
    assert model.cvae is None and out.mu is None


@pytest.mark.parametrize("name", ["act", "iace_single"])
def test_pre_norm_variant(name: str) -> None:
    model = build_model(tiny_config(name, pre_norm=True)).eval()
    assert model.decoders[0].layers[0].pre_norm
    x = inputs()
    assert model(x["qpos"], images=x["images"]).actions.isfinite().all()


@pytest.mark.parametrize("name", [n for n in MODELS if n != "act"])
def test_per_arm_models_need_both_wrist_cameras(name: str) -> None:
    with pytest.raises(ValueError, match="needs left_wrist_camera='cam_left_wrist'"):
        build_model(tiny_config(name, camera_names=["top"]))


def test_act_works_with_any_camera_set() -> None:
    model = build_model(tiny_config("act", camera_names=["top"])).eval()
    x = inputs(n_cam=1)
    assert model(x["qpos"], images=x["images"]).actions.shape == (B, 6, D)


def test_wrong_input_shapes_are_refused(zoo) -> None:
    x = inputs()
    with pytest.raises(ValueError, match=r"images must be \(B=2, N_cam=4"):
        zoo["act"](x["qpos"], images=x["images"][:, :3])
    with pytest.raises(ValueError, match="exactly one of images= or features="):
        zoo["act"](x["qpos"])


@pytest.mark.parametrize("name", list(MODELS))
def test_decoder_output_widths(name: str, zoo) -> None:
    model = zoo[name]
    widths = [h.out_features for h in model.heads]
    assert widths == ([ARM, D - ARM] if name.endswith("split") else [D])
    assert len(model.decoders) == len(widths)


def _input_grads(model, arm: slice, use_actions: bool = False) -> tuple[torch.Tensor, torch.Tensor]:
    x = inputs(3)
    qpos = x["qpos"].requires_grad_(True)
    images = x["images"].requires_grad_(True)
    kwargs = {"actions": x["actions"], "is_pad": x["is_pad"]} if use_actions else {}
    model(qpos, images=images, **kwargs).actions[..., arm].sum().backward()
    return qpos.grad, images.grad


LEFT, RIGHT = slice(0, ARM), slice(ARM, D)
LW, RW = CAMS.index("cam_left_wrist"), CAMS.index("cam_right_wrist")


@pytest.mark.parametrize("use_vae", [True, False])
def test_noiace_split_arms_are_independent(use_vae: bool) -> None:
    """z = 0 at inference (or no CVAE): the left chunk sees no right wrist / right qpos, and vice versa."""
    model = build_model(tiny_config("noiace_split", use_vae=use_vae)).eval()
    for out, other_q, other_cam, own_q, own_cam in (
        (LEFT, RIGHT, RW, LEFT, LW),
        (RIGHT, LEFT, LW, RIGHT, RW),
    ):
        gq, gi = _input_grads(model, out)
        assert torch.count_nonzero(gq[:, other_q]) == 0
        assert torch.count_nonzero(gi[:, other_cam]) == 0
        assert gq[:, own_q].abs().sum() > 0 and gi[:, own_cam].abs().sum() > 0
        assert gi[:, CAMS.index("cam_high")].abs().sum() > 0  # scene cameras join both local segments


def test_cvae_latent_couples_the_arms_in_training() -> None:
    """Documented caveat: with actions given, z comes from both arms, so the split is only exact at z = 0."""
    model = build_model(tiny_config("noiace_split")).train()
    gq, gi = _input_grads(model, LEFT, use_actions=True)
    assert gq[:, RIGHT].abs().sum() > 0


@pytest.mark.parametrize("name", ["iace_single", "iace_split", "noiace_single", "act"])
def test_coupled_models_see_the_other_arm(name: str, zoo) -> None:
    for out, other_q, other_cam in ((LEFT, RIGHT, RW), (RIGHT, LEFT, LW)):
        gq, gi = _input_grads(zoo[name], out)
        assert gq[:, other_q].abs().sum() > 0
        assert gi[:, other_cam].abs().sum() > 0


@pytest.mark.parametrize("iace_input,iace_memory", [("cls", "all"), ("tokens", "global"), ("cls", "global")])
def test_iace_options_keep_inter_arm_coupling(iace_input: str, iace_memory: str) -> None:
    model = build_model(tiny_config("iace_split", iace_input=iace_input, iace_memory=iace_memory)).eval()
    gq, gi = _input_grads(model, LEFT)
    assert gq[:, RIGHT].abs().sum() > 0 and gi[:, RW].abs().sum() > 0


def test_no_batch_coupling(zoo) -> None:
    """Frozen batch norm: sample 0's output does not depend on sample 1's images."""
    x = inputs(4)
    images = x["images"].requires_grad_(True)
    zoo["iace_split"](x["qpos"], images=images).actions[0].sum().backward()
    assert torch.count_nonzero(images.grad[1]) == 0 and images.grad[0].abs().sum() > 0


@pytest.mark.parametrize("name", list(MODELS))
def test_every_decoder_layer_changes_the_output(name: str, zoo) -> None:
    model, x = zoo[name], inputs(5)
    ref = model(x["qpos"], images=x["images"]).actions
    for d, decoder in enumerate(model.decoders):
        assert len(decoder.layers) == 2
        for i in range(len(decoder.layers)):
            perturbed = copy.deepcopy(model)
            with torch.no_grad():
                for p in perturbed.decoders[d].layers[i].parameters():
                    p.add_(0.5 * torch.randn_like(p))
            out = perturbed(x["qpos"], images=x["images"]).actions
            assert (out - ref).abs().max() > 1e-3, f"decoder {d} layer {i} does not reach the output"


def test_parallel_iace_reading_couples_only_through_state_and_scene() -> None:
    """iace_input="none": the IACE never reads the local encoders, so the left chunk sees the right qpos (via
    the IACE's 14-d qpos token) but not the right wrist camera."""
    model = build_model(tiny_config("iace_split", iace_input="none")).eval()
    gq, gi = _input_grads(model, LEFT)
    assert gq[:, RIGHT].abs().sum() > 0
    assert torch.count_nonzero(gi[:, RW]) == 0
