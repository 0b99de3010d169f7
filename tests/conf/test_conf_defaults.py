"""conf/ says each thing once (CONTRIBUTING.md §2): no YAML key repeats the default of its schema, or the
value of the file it extends, and the architecture of a network size is conf/model_size's, not a profile's.

The schemas are what `act_iace.config.register_configs` and `act_iace.recording.register_record_schema`
store in Hydra's ConfigStore, read back from it: `ModelConfig` and `OptimConfig` (`model.`,
`model.optim.`), `TaskConfig` (`task.`), `TrainConfig` (`train.`), `EvalSettings` (`eval.`, conf/eval/)
and, for record.py, `RecordConfig` (the top level of conf/record.yaml). conf/evaluate.yaml's top-level keys
are aliases of the eval profile's (test_rollout_unit holds them so).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import yaml
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from act_iace.config import register_resolvers
from act_iace.recording import register_record_schema

CONF = Path(__file__).resolve().parents[2] / "conf"
REQUIRED = object()  # a field without a default (`???`): any value is a difference

# Keys that are not values of a schema, or must be repeated for Hydra to compose; each says why.
ALLOWED = {
    "defaults": "Hydra's defaults list: what the file composes, not a value",
    "hydra": "Hydra's own settings (record.yaml's run dir and output subdir), not RecordConfig's",
    "model.name": "a model file names its model (CONTRIBUTING.md §6); act's name is also the schema's",
}
# ModelConfig fields that say how a profile trains the network, not what the network is: a training
# profile may set these (and model.optim.*), and a size (conf/model_size) may not.
RECIPE = {
    "model.pretrained_backbone",
    "model.backbone_weights",
    "model.freeze_backbone",
    "model.backbone_trainable",
}
GROUPS = ("model", "model_size", "task", "train", "eval")
# conf/config.yaml's (act_iace.config)
SCHEMAS = ("schema/model", "schema/task", "schema/train", "schema/eval")
RECORD_SCHEMAS = ("record_schema", "schema/task")  # conf/record.yaml's


def _plain(value: Any) -> Any:
    return [_plain(v) for v in value] if isinstance(value, (list, tuple)) else value


def flat(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted keys of the leaves (an allowed key's subtree is one leaf)."""
    out = {}
    for key, sub in tree.items():
        name = f"{prefix}{key}"
        if isinstance(sub, dict) and sub and name not in ALLOWED:
            out.update(flat(sub, f"{name}."))
        else:
            out[name] = sub
    return out


def registered(name: str) -> dict[str, Any]:
    """The dotted keys and defaults of a schema as Hydra's ConfigStore holds it."""
    register_resolvers()
    register_record_schema()
    stored = ConfigStore.instance().load(f"{name}.yaml")
    values = flat(OmegaConf.to_container(stored.node), f"{stored.package}." if stored.package else "")
    return {k: REQUIRED if v == "???" else v for k, v in values.items()}


def package(path: Path) -> str:
    """The dotted prefix the file's keys land under: its `# @package` line, else its group's name."""
    for line in path.read_text().splitlines():
        if line.startswith("# @package"):
            name = line.split()[-1]
            return "" if name == "_global_" else f"{name}."
    return "" if path.parent == CONF else f"{path.parent.name}."


def file_values(path: Path) -> dict[str, Any]:
    """The file's values as dotted keys under its package; its defaults list is not a value."""
    tree = {k: v for k, v in (yaml.safe_load(path.read_text()) or {}).items() if k != "defaults"}
    return flat(tree, package(path))


def baseline(path: Path) -> dict[str, Any]:
    """What the file's keys would be without it: the schema's defaults, overlaid by the files of its own
    group that it extends (`defaults: [cpu]` in conf/train/cpu_b16.yaml)."""
    schemas = RECORD_SCHEMAS if path == CONF / "record.yaml" else SCHEMAS
    values = {k: v for name in schemas for k, v in registered(name).items()}
    entries = (yaml.safe_load(path.read_text()) or {}).get("defaults", []) if path.parent != CONF else []
    for parent in (e for e in entries if isinstance(e, str) and e != "_self_"):  # a config of its group
        values.update(file_values(path.with_name(f"{parent}.yaml")))
    return values


def repeats(path: Path) -> tuple[list[str], list[str]]:
    """(keys equal to their baseline, keys no schema has), allowed keys left out."""
    base, same, unknown = baseline(path), [], []
    for key, value in file_values(path).items():
        if key.split(".")[0] in ALLOWED or key in ALLOWED:
            continue
        if key not in base:
            unknown.append(key)
        elif base[key] is not REQUIRED and _same(_plain(value), base[key]):
            same.append(key)
    return same, unknown


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):  # True == 1 in Python; not here
        return type(a) is type(b) and a == b
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


YAMLS = [CONF / "record.yaml", *(p for g in GROUPS for p in sorted((CONF / g).glob("*.yaml")))]


@pytest.mark.parametrize("path", YAMLS, ids=lambda p: str(p.relative_to(CONF)))
def test_no_key_repeats_its_default(path: Path):
    same, unknown = repeats(path)
    assert not same, f"{path.relative_to(CONF.parent)}: these keys repeat their default: {same}"
    assert not unknown, f"{path.relative_to(CONF.parent)}: no schema has {unknown}"


def test_the_check_finds_a_repeat(tmp_path: Path):
    """The check above can fail: a profile repeating a default, and one repeating the profile it extends."""
    (tmp_path / "train").mkdir()
    cpu = tmp_path / "train" / "cpu.yaml"
    cpu.write_text(
        "# @package _global_\ntrain:\n  batch_size: 8\n  max_steps: 3400\nmodel:\n  optim:\n    lr: 1.0e-5\n"
    )
    child = tmp_path / "train" / "b16.yaml"
    child.write_text(
        "# @package _global_\ndefaults:\n  - cpu\n  - _self_\ntrain:\n  max_steps: 3400\n  batch_size: 16\n"
    )
    assert repeats(cpu) == (["train.batch_size", "model.optim.lr"], [])
    assert repeats(child) == (["train.max_steps"], [])


def test_a_size_is_architecture_and_a_profile_recipe():
    """conf/model_size/ holds the network (model.*, no recipe key); a profile sets no architecture key."""
    assert sorted(p.stem for p in (CONF / "model_size").glob("*.yaml")) == ["cpu", "paper", "smoke"]
    for path in (CONF / "model_size").glob("*.yaml"):
        keys = set(file_values(path))
        assert all(k.startswith("model.") and not k.startswith("model.optim.") for k in keys), path
        assert not keys & (RECIPE | {"model.name"}), path
    for path in (CONF / "train").glob("*.yaml"):
        model = {k for k in file_values(path) if k.startswith("model.")}
        assert all(k in RECIPE or k.startswith("model.optim.") for k in model), (path, model)
