"""The fused AdamW resumes bit-exactly, channels-last conv weights included."""

import torch
from torch import nn

from act_iace.training.optim import load_optimizer_state
from act_iace.training.state_io import load_state, save_state


def _model() -> nn.Module:
    torch.manual_seed(0)
    return nn.Sequential(nn.Conv2d(3, 8, 3), nn.Flatten(), nn.Linear(8 * 6 * 6, 4)).to(
        memory_format=torch.channels_last
    )


def _step(model: nn.Module, opt: torch.optim.Optimizer, i: int) -> None:
    x = torch.randn(2, 3, 8, 8, generator=torch.Generator().manual_seed(i))
    opt.zero_grad()
    model(x.contiguous(memory_format=torch.channels_last)).pow(2).sum().backward()
    opt.step()


def _resumed(tmp_path, restride: bool) -> list[torch.Tensor]:
    model = _model()
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2, fused=True)
    for i in range(3):
        _step(model, opt, i)
    save_state(tmp_path, "s", {"model": model.state_dict(), "opt": opt.state_dict()})
    state = load_state(tmp_path, "s")  # tensors come back contiguous
    model = _model()
    model.load_state_dict(state["model"])
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2, fused=True)
    if restride:
        load_optimizer_state(opt, state["opt"])
    else:
        opt.load_state_dict(state["opt"])
    for i in range(3, 6):
        _step(model, opt, i)
    return [p.detach().clone() for p in model.parameters()]


def test_fused_adamw_resume_is_bit_exact_with_restrided_state(tmp_path):
    model = _model()
    assert not model[0].weight.is_contiguous()  # the case that matters: a channels-last weight
    opt = torch.optim.AdamW(model.parameters(), lr=1e-2, fused=True)
    for i in range(6):
        _step(model, opt, i)
    straight = [p.detach().clone() for p in model.parameters()]
    resumed = _resumed(tmp_path, restride=True)
    assert all(torch.equal(a, b) for a, b in zip(straight, resumed))
    # and the plain load_state_dict really is what goes wrong, so the check above can fail
    (tmp_path / "naive").mkdir()
    naive = _resumed(tmp_path / "naive", restride=False)
    assert not torch.equal(straight[0], naive[0])
