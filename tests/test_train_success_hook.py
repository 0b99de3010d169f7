"""train.py's rank-by-success hook runs the eval profile's execution: one that cannot run on the model
being trained is refused when training starts, not at its first checkpoint."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import train
from act_iace.training import load_run_config
from act_iace.user_errors import UserError

CONF = Path(__file__).resolve().parents[1] / "conf"


def _hooks(*overrides: str) -> list:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["train=smoke", "train.success_episodes=1", *overrides])
    return train.success_hooks(load_run_config(OmegaConf.to_container(cfg, resolve=True)))


def test_a_chunk_steps_longer_than_the_trained_chunk_is_refused_at_start():
    with pytest.raises(UserError) as err:
        _hooks()  # the default profile's chunk_steps 25; train=smoke predicts chunks of 8
    assert str(err.value) == (
        "train.success_episodes: eval.chunk_steps: 25 is longer than the model's chunk_size 8; give "
        "chunk_steps <= 8, or null to play whole chunks"
    )
    for fits in ("eval.chunk_steps=8", "eval.chunk_steps=null", "eval=ensemble", "model.chunk_size=25"):
        assert len(_hooks(fits)) == 1, fits
