"""Shared parts: config validation, YAML files, loss terms, backbone weights, positional embeddings."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
import torchvision
import yaml
from safetensors.torch import save_file
from torchvision.ops.misc import FrozenBatchNorm2d

from act_iace.models import MODELS, ModelConfig, gaussian_kl, masked_l1
from act_iace.models.backbone import ResNet18Backbone
from act_iace.models.config import tiny_config
from act_iace.models.position import sine_2d

CONF = Path(__file__).resolve().parents[2] / "conf" / "model"


@pytest.mark.parametrize(
    "override,field",
    [({"hidden_dim": 30, "nheads": 4}, "hidden_dim"), ({"chunk_size": 0}, "chunk_size"),
     ({"arm_dim": 14}, "arm_dim"), ({"iace_memory": "x"}, "iace_memory"),
     ({"camera_names": []}, "camera_names"), ({"dropout": 1.5}, "dropout"),
     ({"backbone": "resnet50"}, "backbone")],
)  # fmt: skip
def test_config_errors_name_the_field(override: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"^ModelConfig\.{field}: "):
        tiny_config("act", **override)


def test_config_from_dict_rejects_unknown_keys() -> None:
    with pytest.raises(ValueError, match=r"unknown keys \['hiden_dim'\]"):
        ModelConfig.from_dict({"name": "act", "hiden_dim": 3})


@pytest.mark.parametrize("name", list(MODELS))
def test_model_yaml_is_its_name_and_builds_with_the_defaults(name: str) -> None:
    """The YAML holds only what differs from ModelConfig (its schema); from_sections takes the task's part."""
    data = yaml.safe_load((CONF / f"{name}.yaml").read_text())
    assert data == {"name": name}
    task = {"name": "t", "state_dim": 14, "cameras": ["cam_high", "cam_left_wrist", "cam_right_wrist"]}
    cfg = ModelConfig.from_sections(data, task)
    assert cfg.camera_names == task["cameras"] and cfg == ModelConfig(name=name, camera_names=task["cameras"])


def test_masked_l1_ignores_padded_steps() -> None:
    pred = torch.zeros(2, 3, 2)
    target = torch.tensor([[[1.0, 2.0], [3.0, 4.0], [100.0, 100.0]], [[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]])
    is_pad = torch.tensor([[False, False, True], [False, False, False]])
    # valid steps: 2 + 3 = 5, x 2 dims = 10 values summing to 10 + 6.
    assert masked_l1(pred, target, is_pad).item() == pytest.approx(16.0 / 10)
    assert masked_l1(pred, target, None).item() == pytest.approx(target.mean().item())


def test_kl_matches_hand_computation() -> None:
    mu = torch.tensor([[0.5, -1.0, 0.0], [2.0, 0.0, 0.3]])
    logvar = torch.tensor([[0.0, 0.2, -0.5], [1.0, -1.0, 0.0]])
    per_sample = []
    for m_row, lv_row in zip(mu.tolist(), logvar.tolist()):
        s = 0.0
        for m, lv in zip(m_row, lv_row):
            var = torch.tensor(lv).exp().item()
            s += 0.5 * (var + m * m - 1.0 - lv)  # KL(N(m, var) || N(0, 1))
        per_sample.append(s)
    assert gaussian_kl(mu, logvar).item() == pytest.approx(sum(per_sample) / 2, rel=1e-6)
    ref = torch.distributions.kl_divergence(
        torch.distributions.Normal(mu, (0.5 * logvar).exp()), torch.distributions.Normal(0.0, 1.0)
    )
    assert gaussian_kl(mu, logvar).item() == pytest.approx(ref.sum(-1).mean().item(), rel=1e-6)


def test_backbone_warns_offline_and_never_downloads(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("TORCH_HOME", str(tmp_path))
    with pytest.warns(UserWarning, match="no download is attempted"):
        backbone = ResNet18Backbone(tiny_config("act", pretrained_backbone=True))
    assert not backbone.pretrained_loaded
    assert not any(tmp_path.rglob("*.pth"))


def test_backbone_loads_explicit_weights_and_uses_frozen_bn(tmp_path) -> None:
    ref = torchvision.models.resnet18(weights=None)
    path = tmp_path / "r18.safetensors"
    save_file({k: v.contiguous() for k, v in ref.state_dict().items()}, str(path))
    backbone = ResNet18Backbone(tiny_config("act", pretrained_backbone=True, backbone_weights=str(path)))
    assert backbone.pretrained_loaded
    torch.testing.assert_close(backbone.body[0].weight, ref.conv1.weight, rtol=0, atol=0)
    assert isinstance(backbone.body[1], FrozenBatchNorm2d)
    with pytest.raises(FileNotFoundError, match="backbone_weights"):
        ResNet18Backbone(tiny_config("act", pretrained_backbone=True, backbone_weights=str(tmp_path / "no")))


def test_backbone_normalises_and_freezes() -> None:
    backbone = ResNet18Backbone(tiny_config("act", freeze_backbone=True))
    assert not any(p.requires_grad for p in backbone.parameters())
    x = torch.rand(1, 3, 64, 64)
    manual = backbone.body(
        (x - torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1))
        / torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
    )
    torch.testing.assert_close(backbone(x), manual)
    assert backbone(x).shape == (1, 512, 2, 2)


def test_backbone_group_norm_and_three_stages() -> None:
    backbone = ResNet18Backbone(tiny_config("act", backbone_norm="group_norm", backbone_stages=3))
    norms = [m for m in backbone.modules() if isinstance(m, torch.nn.GroupNorm)]
    assert norms and not any(isinstance(m, FrozenBatchNorm2d) for m in backbone.modules())
    assert all(m.num_channels // m.num_groups == 16 for m in norms if m.num_channels >= 16)
    assert backbone.num_channels == 256
    assert backbone(torch.rand(2, 3, 96, 128)).shape == (2, 256, 6, 8)  # stride 16


def test_group_norm_backbone_takes_the_convolutions_of_explicit_weights(tmp_path) -> None:
    ref = torchvision.models.resnet18(weights=None)
    path = tmp_path / "r18.safetensors"
    save_file({k: v.contiguous() for k, v in ref.state_dict().items()}, str(path))
    cfg = tiny_config("act", pretrained_backbone=True, backbone_weights=str(path), backbone_norm="group_norm")
    backbone = ResNet18Backbone(cfg)
    assert backbone.pretrained_loaded
    torch.testing.assert_close(backbone.body[4][0].conv1.weight, ref.layer1[0].conv1.weight, rtol=0, atol=0)


def test_sine_2d_is_unique_per_cell() -> None:
    pos = sine_2d(3, 4, 32)
    assert pos.shape == (12, 32)
    assert torch.cdist(pos, pos).add(torch.eye(12) * 10).min() > 1e-3
