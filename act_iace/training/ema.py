"""An exponential moving average (EMA) of the weights, kept beside the raw ones (`train.ema_decay`).

After every optimizer step, under `torch.no_grad()`, every floating parameter of the model (trainable or
frozen, the backbone included) moves its average toward it:

    ema <- d_k * ema + (1 - d_k) * param,    d_k = min(ema_decay, 1 - (1 + k) ** -ema_power)

for the k-th update (k = 0 first), Diffusion Policy's warmup-adjusted decay (its `EMAModel`, inv_gamma 1):
d_0 = 0, so the average starts at the weights after the first step and not at the random init, and its
horizon grows with the run until `ema_decay` caps it. `ema_power=None` uses `ema_decay` from the first
update on. The average is held in fp32 on the parameters' device. Buffers are not averaged: the averaged
policy takes them from the raw model when it is saved (a training BatchNorm's running statistics are
copied, as in Diffusion Policy and robomimic; the zoo's persistent buffers, FrozenBatchNorm's, are
constant anyway; integer buffers are never averaged).

The EMA reads the raw weights and nothing else: no RNG draw, no write to a parameter, no change to the
order of the training step's operations, so a run with it trains bit-identically to one without
(tests/training/test_ema.py). Its state (the averages and the update count) is part of
`checkpoints/last`'s training state, so a resumed run continues it exactly.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from torch import nn


def ema_decay_at(update: int, decay: float, power: float | None) -> float:
    """The decay of the `update`-th update (0 = the first): `min(decay, 1 - (1 + update) ** -power)`."""
    if power is None:
        return decay
    return min(decay, 1.0 - (1.0 + update) ** -power)


class WeightEMA:
    """The EMA of `model`'s floating parameters (see the module docstring)."""

    def __init__(self, model: nn.Module, decay: float, power: float | None) -> None:
        self.decay, self.power, self.updates = decay, power, 0
        # clone keeps each parameter's strides (channels-last convolutions), so the lerp walks both alike
        self.averages = {
            name: p.detach().clone().float() for name, p in model.named_parameters() if p.is_floating_point()
        }

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """One update from `model`'s current parameters (call after the optimizer step)."""
        params = dict(model.named_parameters())
        live = [params[name].detach() for name in self.averages]
        live = [p if p.dtype == torch.float32 else p.float() for p in live]
        weight = 1.0 - ema_decay_at(self.updates, self.decay, self.power)
        torch._foreach_lerp_(list(self.averages.values()), live, weight)
        self.updates += 1

    def averaged_state(self, model: nn.Module) -> dict[str, torch.Tensor]:
        """`model.state_dict()`, every averaged parameter replaced by its average (buffers as they are)."""
        return {k: self.averages.get(k, v) for k, v in model.state_dict().items()}

    def describe(self) -> dict[str, Any]:
        """What the averaged policy's policy.json records (`"averaging"`)."""
        return {"kind": "ema", "decay": self.decay, "power": self.power, "updates": self.updates}

    # ---- training state (checkpoints/last) ---------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {**self.describe(), "averages": dict(self.averages)}

    def load_state_dict(self, state: dict[str, Any] | None, source: Path) -> None:
        """Continue the average saved in `source`'s training state; refuse one that is not this EMA's."""
        if state is None:
            raise ValueError(f"train.ema_decay: {source} holds no EMA state (trained without an EMA)")
        saved = (state["decay"], state["power"])
        if saved != (self.decay, self.power) or set(state["averages"]) != set(self.averages):
            raise ValueError(
                f"train.ema_decay: {source} holds the EMA of decay {saved[0]}, power {saved[1]} over "
                f"{len(state['averages'])} tensors, not this run's ({self.decay}, {self.power}, "
                f"{len(self.averages)})"
            )
        for name, value in state["averages"].items():
            self.averages[name].copy_(value)  # into tensors laid out like the parameters
        self.updates = int(state["updates"])
