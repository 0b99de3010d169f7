import json

import numpy as np
import pytest
import torch

from act_iace.data.normalize import NormStats
from act_iace.evaluation import sensitivity
from act_iace.models import ModelConfig
from act_iace.policy import Policy

TINY = dict(hidden_dim=32, dim_feedforward=64, nheads=2, enc_layers=1, local_enc_layers=1, iace_layers=1,
            chunk_size=4, latent_dim=8, pretrained_backbone=False)  # fmt: skip
CAMS = ["cam_high", "cam_left_wrist", "cam_right_wrist"]


def _policy(name: str) -> Policy:
    torch.manual_seed(0)
    z, o = np.zeros(14, np.float32), np.ones(14, np.float32)
    return Policy(
        ModelConfig(name=name, camera_names=CAMS, **TINY), NormStats(z, o, z, o), load_pretrained=False
    )


def _inputs(b: int = 4):
    rng = np.random.default_rng(0)
    return rng.normal(size=(b, 14)).astype(np.float32), rng.integers(0, 255, (b, 3, 3, 64, 64), np.uint8)


@pytest.mark.parametrize("name", ["act", "iace_split"])
def test_every_input_moves_an_untrained_policy(name):
    qpos, images = _inputs()
    s = sensitivity.swap_sensitivity(_policy(name), qpos, images)
    assert set(s) == {"spread", "qpos", *CAMS}
    assert all(v > 0 for v in s.values()), s


def test_a_camera_identical_across_episodes_has_no_effect():
    qpos, images = _inputs()
    images[:, 0] = images[0, 0]  # cam_high shows the same frame in every episode: swapping it is a no-op
    s = sensitivity.swap_sensitivity(_policy("act"), qpos, images)
    assert s["cam_high"] == 0.0
    assert s["cam_left_wrist"] > 0 and s["cam_right_wrist"] > 0


def test_needs_two_observations():
    qpos, images = _inputs(1)
    with pytest.raises(ValueError, match="at least 2"):
        sensitivity.swap_sensitivity(_policy("act"), qpos, images)


def test_cli_on_a_checkpoint_in_its_task_env(policy_run, capsys):
    ck = policy_run / "checkpoints" / "last"
    assert sensitivity.main([str(ck), "--episodes", "2", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    row = out["rows"][str(ck)]
    assert out["seeds"] == [100000, 100001]
    assert set(row) == {"spread", "qpos", "cam_high", "cam_left_wrist", "cam_right_wrist"}
    assert row["spread"] > 0  # two env seeds give two different first observations


@pytest.mark.parametrize(
    "args, message",
    [
        (["{ck}", "--episodes", "1"], "--episodes: needs at least 2"),
        (["{tmp}"], "not a checkpoint directory"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(policy_run, tmp_path, args, message):
    import subprocess
    import sys

    ck = policy_run / "checkpoints" / "last"
    argv = [a.format(ck=ck, tmp=tmp_path) for a in args]
    p = subprocess.run([sys.executable, "-m", "act_iace.evaluation.sensitivity", *argv],
                       capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 2
    assert message in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
