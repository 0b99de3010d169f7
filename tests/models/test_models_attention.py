"""`act_iace.models.attention`: torch's attention function, and a dropout with torch's distribution."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from act_iace.models import build_model
from act_iace.models.attention import Dropout, MultiheadAttention, dropout, keep_mask
from act_iace.models.config import tiny_config


def _pair(e: int = 16, h: int = 4) -> tuple[MultiheadAttention, torch.nn.MultiheadAttention]:
    ours = MultiheadAttention(e, h, dropout=0.1)
    ref = torch.nn.MultiheadAttention(e, h, dropout=0.1, batch_first=True)
    ref.load_state_dict(ours.state_dict())  # same parameter names and shapes
    return ours.eval().double(), ref.eval().double()


@pytest.mark.parametrize("kind", ["self", "cross", "first_query"])
def test_attention_equals_torch(kind: str) -> None:
    torch.manual_seed(0)
    ours, ref = _pair()
    x, mem = torch.randn(3, 7, 16).double(), torch.randn(3, 5, 16).double()
    pad = torch.zeros(3, 5 if kind == "cross" else 7, dtype=torch.bool)
    pad[0, -2:] = True
    if kind == "self":
        args = (x, x, x + 1.0)
    elif kind == "cross":
        args = (x, mem + 0.5, mem)
    else:
        args = (x[:, :1], x, x - 1.0)
    out, w = ours(*args, key_padding_mask=pad)
    out_ref, w_ref = ref(*args, key_padding_mask=pad)
    torch.testing.assert_close(out, out_ref)
    torch.testing.assert_close(w, w_ref)
    assert ours(*args, need_weights=False)[1] is None


def test_attention_init_matches_torch_under_the_same_seed() -> None:
    torch.manual_seed(3)
    ours = MultiheadAttention(32, 4)
    torch.manual_seed(3)
    ref = torch.nn.MultiheadAttention(32, 4, batch_first=True)
    for k, v in ref.state_dict().items():
        torch.testing.assert_close(ours.state_dict()[k], v, rtol=0, atol=0)


def test_keep_mask_rate_and_scale() -> None:
    torch.manual_seed(0)
    x = torch.empty(1_000_003)
    m = keep_mask(x, 0.1)
    scale = 65536 / round(0.9 * 65536)
    values = torch.unique(m).tolist()
    assert len(values) == 2 and values[0] == 0.0 and values[1] == pytest.approx(scale, rel=1e-6)
    rate = (m > 0).double().mean().item()
    assert abs(rate - 0.9) < 5 * (0.9 * 0.1 / x.numel()) ** 0.5  # 5 sigma of a Bernoulli(0.9) mean
    assert abs(m.double().mean().item() - 1.0) < 2e-3  # expectation preserved
    # every 16-bit lane of the 64-bit words is used: no lane position is biased
    lanes = (m > 0)[: 4 * (x.numel() // 4)].view(-1, 4).double().mean(0)
    assert torch.all((lanes - 0.9).abs() < 0.003), lanes


@pytest.mark.parametrize("p", [0.5, 0.25])
def test_keep_mask_other_rates(p: float) -> None:
    torch.manual_seed(1)
    rate = (keep_mask(torch.empty(400_000), p) > 0).double().mean().item()
    assert abs(rate - (1 - p)) < 5 * ((1 - p) * p / 400_000) ** 0.5


def test_dropout_gradient_is_the_mask_and_eval_is_identity() -> None:
    torch.manual_seed(0)
    x = torch.randn(4, 50, 8, requires_grad=True)
    torch.manual_seed(5)
    y = dropout(x, 0.2, training=True)
    y.sum().backward()
    torch.manual_seed(5)
    mask = keep_mask(x.detach(), 0.2)
    torch.testing.assert_close(y.detach(), x.detach() * mask, rtol=0, atol=0)
    torch.testing.assert_close(x.grad, mask, rtol=0, atol=0)  # same seed, same mask
    assert dropout(x, 0.2, training=False) is x
    module = Dropout(0.2).eval()
    assert module(x) is x
    with pytest.raises(ValueError, match="p must be in"):
        Dropout(1.0)


def test_slow_path_is_torch_dropout() -> None:
    x = torch.randn(1000)
    torch.manual_seed(2)
    a = dropout(x, 0.3, training=True, fast=False)
    torch.manual_seed(2)
    torch.testing.assert_close(a, F.dropout(x, 0.3, True), rtol=0, atol=0)


def test_model_uses_torch_dropout_when_asked() -> None:
    fast = build_model(tiny_config("act", dropout=0.1))
    slow = build_model(tiny_config("act", dropout=0.1, fast_dropout=False))
    assert all(m.fast for m in fast.modules() if isinstance(m, Dropout))
    assert not any(m.fast for m in slow.modules() if isinstance(m, Dropout))
    assert not any(m.fast_dropout for m in slow.modules() if isinstance(m, MultiheadAttention))
    assert set(fast.state_dict()) == set(slow.state_dict())


def test_attention_weights_by_default_only_in_eval_mode() -> None:
    attn = MultiheadAttention(16, 4, dropout=0.0)
    x = torch.randn(2, 5, 16)
    assert attn.train()(x, x, x)[1] is None
    assert attn.train()(x, x, x, need_weights=True)[1].shape == (2, 5, 5)
    assert attn.eval()(x, x, x)[1].shape == (2, 5, 5)
