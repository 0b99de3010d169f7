"""Function-preserving shortcuts: the CLS-only last CVAE layer, the frozen stem, the zero decoder target."""

from __future__ import annotations

import pytest
import torch

from act_iace.models import build_model
from act_iace.models.backbone import ResNet18Backbone
from act_iace.models.config import ModelConfig, tiny_config
from act_iace.models.transformer import Decoder, Encoder


@pytest.mark.parametrize("pre_norm", [False, True])
@pytest.mark.parametrize("layers", [0, 1, 3])
def test_encoder_forward_first_equals_full_token0(pre_norm: bool, layers: int) -> None:
    torch.manual_seed(0)
    cfg = tiny_config("act", pre_norm=pre_norm, enc_layers=layers, dropout=0.0)
    enc = Encoder(cfg, layers).eval()
    if pre_norm and layers:  # a non-trivial final norm, so a wrong order would show
        torch.nn.init.normal_(enc.norm.weight, 1.0, 0.3)
    src, pos = torch.randn(3, 9, 32), torch.randn(1, 9, 32)
    mask = torch.zeros(3, 9, dtype=torch.bool)
    mask[0, 6:], mask[2, 3:] = True, True
    for kpm in (None, mask):
        full = enc(src, pos, key_padding_mask=kpm)[:, 0]
        first = enc.forward_first(src, pos, key_padding_mask=kpm)
        assert first.shape == (3, 32)
        torch.testing.assert_close(first, full, rtol=1e-5, atol=1e-5)


def test_encoder_forward_first_gradients_match() -> None:
    torch.manual_seed(1)
    enc = Encoder(tiny_config("act", dropout=0.0), 2).train().double()  # float64: no rounding noise
    src, weight = torch.randn(2, 7, 32, dtype=torch.float64), torch.randn(2, 32, dtype=torch.float64)
    grads = []
    for fn in (lambda x: enc(x, None)[:, 0], lambda x: enc.forward_first(x, None)):
        enc.zero_grad()
        (fn(src) * weight).sum().backward()
        grads.append({n: p.grad.clone() for n, p in enc.named_parameters()})
    assert grads[0].keys() == grads[1].keys()
    for name in grads[0]:
        torch.testing.assert_close(grads[1][name], grads[0][name], rtol=1e-9, atol=1e-12, msg=name)


@pytest.mark.parametrize("pre_norm", [False, True])
@pytest.mark.parametrize("valid", [(6, 3), (4, 2), (1, 1)])
def test_cvae_matches_full_computation(pre_norm: bool, valid: tuple[int, int]) -> None:
    """CLS-only last layer and dropped all-padded trailing steps == the full encoder's token 0."""
    torch.manual_seed(2)
    model = build_model(tiny_config("act", pre_norm=pre_norm, enc_layers=2)).eval()
    cvae = model.cvae
    qpos, actions = torch.randn(2, 14), torch.randn(2, 6, 14)
    is_pad = torch.arange(6)[None] >= torch.tensor(valid)[:, None]
    mu, logvar = cvae(qpos, actions, is_pad)
    tokens = torch.cat(
        (cvae.cls.expand(2, -1, -1), cvae.qpos_proj(qpos)[:, None], cvae.action_proj(actions)), 1
    )
    mask = torch.cat((torch.zeros(2, 2, dtype=torch.bool), is_pad), 1)
    ref_mu, ref_logvar = cvae.to_latent(cvae.encoder(tokens, cvae.pos, key_padding_mask=mask)[:, 0]).chunk(
        2, -1
    )
    torch.testing.assert_close(mu, ref_mu, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(logvar, ref_logvar, rtol=1e-5, atol=1e-5)


def _stem_params(backbone: ResNet18Backbone) -> list[torch.nn.Parameter]:
    return list(backbone.stem.parameters())


def test_backbone_trainable_default_is_act_layer2_plus() -> None:
    backbone = ResNet18Backbone(tiny_config("act"))
    assert backbone.stem_frozen()
    trainable = {n.split(".")[1] for n, p in backbone.named_parameters() if p.requires_grad}
    assert trainable == {"5", "6", "7"}  # body = conv1, bn1, relu, maxpool, layer1, layer2, layer3, layer4
    full = ResNet18Backbone(tiny_config("act", backbone_trainable="all"))
    assert all(p.requires_grad for p in full.parameters())
    with pytest.raises(ValueError, match=r"^ModelConfig\.backbone_trainable: unknown 'layer3\+'"):
        ModelConfig(backbone_trainable="layer3+")


def test_frozen_stem_builds_no_graph_but_same_output_and_grads() -> None:
    torch.manual_seed(3)
    frozen = ResNet18Backbone(tiny_config("act")).eval()
    images = torch.rand(2, 3, 40, 48)
    seen = []
    frozen.body[4].register_forward_hook(lambda m, i, o: seen.append(o.requires_grad))
    out = frozen(images)
    assert seen == [False] and out.requires_grad  # the stem ran without autograd, layer2-4 with it
    out.square().mean().backward()
    ref = ResNet18Backbone(tiny_config("act", backbone_trainable="all")).eval()
    ref.load_state_dict(frozen.state_dict())
    ref_out = ref(images)
    ref_out.square().mean().backward()
    torch.testing.assert_close(out, ref_out)
    for (name, p), q in zip(frozen.named_parameters(), ref.parameters()):
        if p.requires_grad:
            torch.testing.assert_close(p.grad, q.grad, msg=name)
        else:
            assert p.grad is None and q.grad is not None
    # an input that asks for its gradient still gets one through the frozen stem
    x = images.clone().requires_grad_(True)
    frozen(x).sum().backward()
    assert x.grad is not None and x.grad.abs().sum() > 0


@pytest.mark.parametrize("pre_norm", [False, True])
@pytest.mark.parametrize("training", [False, True])
def test_decoder_zero_target_shortcut_is_the_same_function(pre_norm: bool, training: bool) -> None:
    """The closed-form first self-attention == a zero target computed in full: outputs, the dropout
    masks drawn (same seed, same draws) and every parameter's gradient."""
    torch.manual_seed(4)
    cfg = tiny_config("act", pre_norm=pre_norm, dec_layers=2, dropout=0.2 if training else 0.0)
    decoder = Decoder(cfg, 6).double().train(training)
    for p in decoder.parameters():  # non-trivial biases and norms, so a dropped term would show
        torch.nn.init.normal_(p, 0.0, 0.3) if p.dim() == 1 else None
    memory, pos = torch.randn(3, 5, 32, dtype=torch.float64), torch.randn(1, 5, 32, dtype=torch.float64)
    weight = torch.randn(3, 6, 32, dtype=torch.float64)
    results = []
    for shortcut in (True, False):
        decoder.zero_target_shortcut = shortcut
        decoder.zero_grad()
        torch.manual_seed(9)
        out = decoder(memory, pos)
        (out * weight).sum().backward()
        after = torch.rand(1)  # the RNG stream advanced by the same draws
        results.append((out.detach(), {n: p.grad.clone() for n, p in decoder.named_parameters()}, after))
    (out_a, grads_a, after_a), (out_b, grads_b, after_b) = results
    assert out_a.shape == (3, 6, 32)
    torch.testing.assert_close(out_a, out_b, rtol=1e-10, atol=1e-12)
    torch.testing.assert_close(after_a, after_b, rtol=0, atol=0)
    for name in grads_b:
        torch.testing.assert_close(grads_a[name], grads_b[name], rtol=1e-9, atol=1e-11, msg=name)
    if training:  # the dropout path used the scores: the query embedding and q/k weights get gradients
        assert grads_a["queries.weight"].abs().sum() > 0
