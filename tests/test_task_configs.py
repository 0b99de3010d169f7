"""conf/task/<name>.yaml and the sim task registry describe the same tasks (one name, one truth)."""

from pathlib import Path

import pytest
from omegaconf import OmegaConf

import sim_envs

CONF = Path(__file__).resolve().parents[1] / "conf" / "task"
TASK_FILES = sorted(CONF.glob("*.yaml"))


def test_every_sim_task_has_a_config_and_back():
    assert {p.stem for p in TASK_FILES} == set(sim_envs.TASKS)


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: p.stem)
def test_task_config_matches_sim_task(path):
    cfg = OmegaConf.load(path)
    task = sim_envs.TASKS[path.stem]
    assert cfg.name == task.name == path.stem
    assert cfg.kind == task.kind
    assert list(cfg.stages) == list(task.stages)
    assert cfg.episode_len == task.episode_len, (
        f"{path.name}: episode_len {cfg.episode_len} != sim task's {task.episode_len}"
    )
