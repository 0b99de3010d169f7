"""handover_bag: stage detectors on constructed bag states (order matters), seeding, the soft bag rests and
squashes, demonstrator (slow)."""

import mujoco
import numpy as np
import pytest

import sim_envs
from sim_envs.demo import run_demo
from sim_envs.tasks import cloth
from sim_envs.tasks.handover_bag import BAG, HandoverBag

LEFT, RIGHT, BOTH = (
    {"left": True, "right": False},
    {"left": False, "right": True},
    {"left": True, "right": True},
)
NOBODY = {"left": False, "right": False}


def bag_at(z_bottom: float) -> np.ndarray:
    pos = cloth.rest_positions(BAG)
    pos[:, 2] += z_bottom - pos[:, 2].min()
    return pos


@pytest.fixture(scope="module")
def task():
    return HandoverBag()


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("handover_bag", render=False)
    yield e
    e.close()


def test_grasp_is_the_left_arm_holding_the_bag_in_the_air(task):
    assert task.detect(bag_at(0.004), NOBODY, {}) == {"grasp": False, "handover": False}
    assert task.detect(bag_at(0.1), LEFT, {})["grasp"]
    assert not task.detect(bag_at(0.004), LEFT, {})["grasp"]  # held but still on the table
    assert not task.detect(bag_at(0.1), RIGHT, {})["grasp"]  # the wrong arm


def test_handover_needs_the_grasp_first_and_the_right_arm_alone(task):
    air = bag_at(0.1)
    assert task.detect(air, RIGHT, {"grasp": True})["handover"]
    assert not task.detect(air, RIGHT, {})["handover"]  # order: the right arm picked it up itself
    assert not task.detect(air, BOTH, {"grasp": True})["handover"]  # not let go yet
    assert not task.detect(bag_at(0.004), RIGHT, {"grasp": True})["handover"]  # dropped onto the table
    tilted = air.copy()
    tilted[0, 2] = 0.01  # one corner dragging on the table
    assert not task.detect(tilted, RIGHT, {"grasp": True})["handover"]


def test_bag_rests_on_the_table_and_same_seed_same_state(env):
    env.reset(3)
    a = env.data.qpos.copy()
    flex = env.task.flex(env)
    action = env.start_action()
    for _ in range(40):
        env.step(action)
    pos = flex.positions(env.data)
    assert pos[:, 2].min() > 0.5 * BAG.radius
    height = pos[:, 2].max() - pos[:, 2].min()
    assert 0.6 * BAG.size[2] < height < 1.1 * BAG.size[2]  # soft: it settles, but does not collapse
    env.reset(3)
    assert np.array_equal(a, env.data.qpos)
    env.reset(4)
    assert not np.allclose(a, env.data.qpos)


def test_stage_flags_read_the_simulated_bag(env):
    env.reset(0)
    assert env.task.stage_flags(env, {}) == {"grasp": False, "handover": False}
    env.task.flex(env).set_positions(env.model, env.data, bag_at(0.15))
    mujoco.mj_forward(env.model, env.data)
    assert env.task.stage_flags(env, {"grasp": True}) == {
        "grasp": False,
        "handover": False,
    }  # nobody holds it


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
