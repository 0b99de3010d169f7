"""The composition is pinned: what `train.py` composes for every training profile x model x a few tasks, and
what `record.py` composes, is `composed_configs.json`, every key of it (what `--cfg job` prints, resolved).

The fixture was written from the conf/ that trained the committed results (before the network sizes moved
to conf/model_size and the YAMLs stopped repeating their schema defaults), so moving a key between files
cannot change a value. The `eval` section is left out: it is the eval group's (conf/eval/), which these
files do not compose. A deliberate change of a composed value rewrites the fixture from the new conf/
(`python tests/conf/test_conf_composition.py [conf_dir]`) and names the key in its commit message.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from act_iace.config import register_resolvers
from act_iace.recording import register_record_schema

CONF = Path(__file__).resolve().parents[2] / "conf"
FIXTURE = Path(__file__).with_name("composed_configs.json")
PROFILES = ("cpu", "cpu_b16", "paper", "smoke")
MODELS = ("act", "iace_single", "iace_split", "noiace_single", "noiace_split")
TASKS = ("transfer_cube", "handover_can", "fold_towel")
NOT_PINNED = ("eval",)  # composed from conf/eval/, which has its own owner and tests


def composed(conf: Path, config_name: str, overrides: list[str]) -> dict[str, Any]:
    register_resolvers()
    register_record_schema()
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        cfg = OmegaConf.to_container(compose(config_name, overrides), resolve=True)
    return {k: v for k, v in cfg.items() if k not in NOT_PINNED}


def profile_sections(conf: Path, profile: str) -> dict[str, Any]:
    """`train=<profile>` with every model and task, stored once per section: `model` by model, `task` by
    task, the rest once (checked here to depend on nothing else, so the fixture loses nothing)."""
    out: dict[str, Any] = {"model": {}, "task": {}}
    for model in MODELS:
        for task in TASKS:
            cfg = composed(conf, "config", [f"train={profile}", f"model={model}", f"task={task}"])
            for section, name in (("model", model), ("task", task)):
                value = cfg.pop(section)
                assert out[section].setdefault(name, value) == value, (profile, model, task, section)
            rest = out.setdefault("rest", cfg)
            assert rest == cfg, (profile, model, task)
    return out


def flat(tree: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(tree, dict):
        return {prefix: tree}
    return {k: v for key, sub in tree.items() for k, v in flat(sub, f"{prefix}{key}.").items()} or {
        prefix: {}
    }


def assert_same(now: Any, pinned: Any, what: str) -> None:
    a, b = flat(now), flat(pinned)
    differ = {
        k: (b.get(k, "<absent>"), a.get(k, "<absent>"))
        for k in sorted(set(a) | set(b))
        if a.get(k, a) != b.get(k, b)
    }
    assert not differ, f"{what}: pinned vs now {differ}"


@pytest.fixture(scope="module")
def pinned() -> dict[str, Any]:
    return json.loads(FIXTURE.read_text())


@pytest.mark.parametrize("profile", PROFILES)
def test_each_profile_composes_what_it_did(profile: str, pinned: dict[str, Any]):
    want = pinned["train"][profile]
    for model in MODELS:
        for task in TASKS:
            now = composed(CONF, "config", [f"train={profile}", f"model={model}", f"task={task}"])
            expect = {**want["rest"], "model": want["model"][model], "task": want["task"][task]}
            assert_same(now, expect, f"train={profile} model={model} task={task}")


def test_the_default_profile_is_cpu(pinned: dict[str, Any]):
    now = composed(CONF, "config", ["model=iace_split"])
    want = pinned["train"]["cpu"]
    assert_same(
        now,
        {**want["rest"], "model": want["model"]["iace_split"], "task": want["task"]["transfer_cube"]},
        "default",
    )


@pytest.mark.parametrize("task", TASKS)
def test_record_composes_what_it_did(task: str, pinned: dict[str, Any]):
    assert_same(composed(CONF, "record", [f"task={task}"]), pinned["record"][task], f"record task={task}")


def write_fixture(conf: Path) -> None:
    data = {
        "train": {p: profile_sections(conf, p) for p in PROFILES},
        "record": {t: composed(conf, "record", [f"task={t}"]) for t in TASKS},
    }
    FIXTURE.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")


if __name__ == "__main__":
    write_fixture(Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else CONF)


def test_a_profile_picks_its_size_and_the_command_line_wins():
    """`train=paper` pulls `model_size=paper` by itself; `model_size=cpu` beside it keeps the paper's recipe
    (an ImageNet backbone from layer2 up, lr 1e-5) on the CPU network."""
    paper = composed(CONF, "config", ["train=paper"])["model"]
    mixed = composed(CONF, "config", ["train=paper", "model_size=cpu"])["model"]
    cpu = composed(CONF, "config", ["train=cpu"])["model"]
    assert (paper["hidden_dim"], paper["backbone_norm"]) == (512, "frozen_bn")
    size = ("hidden_dim", "dim_feedforward", "local_enc_layers", "iace_input", "chunk_size", "backbone_norm")
    assert {k: mixed[k] for k in size} == {k: cpu[k] for k in size} != {k: paper[k] for k in size}
    recipe = ("pretrained_backbone", "backbone_trainable", "optim")
    assert {k: mixed[k] for k in recipe} == {k: paper[k] for k in recipe} != {k: cpu[k] for k in recipe}
