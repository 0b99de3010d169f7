import numpy as np
import pytest
from constructed_state import flags, place_arm, set_joint

import sim_envs
from sim_envs.demo import Plan, down_quat, plan_to_actions, run_demo
from sim_envs.tasks.hit_hammer import HAMMER_GRASP_X

FINGER_ON_HANDLE = 0.0330  # finger slide position that presses the pads 0.5 mm into the 2.2 cm handle


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("hit_hammer", render=False)
    yield e
    e.close()


def test_sampled_initial_state_is_where_the_task_needs_it(env):
    env.reset(8)
    assert env.initial_state["nail_block_joint"][0] < -0.1 < 0.1 < env.initial_state["hammer_joint"][0]


def test_objects_rest_where_sampled(env):
    """The sampled initial state is at rest: holding the start pose for 1 s moves no object."""
    for seed in (0, 1):
        env.reset(seed)
        before = {b: env.body_pos(b) for b in ["hammer", "nail_block"]}
        for _ in range(50):
            env.step(env.start_action())
        for b, p in before.items():
            assert np.linalg.norm(env.body_pos(b) - p) < 0.003, (seed, b)


def test_stage_flags_on_constructed_states(env):
    none = {"grasp": False, "hit": False}
    env.reset(0)
    assert flags(env, none) == none
    hammer = np.array([0.12, 0.5, 0.12])
    set_joint(env, "hammer_joint", [*hammer, 1, 0, 0, 0])
    grip = hammer + np.array([HAMMER_GRASP_X, 0.0, 0.01])
    place_arm(env, "right", grip, down_quat(np.pi), FINGER_ON_HANDLE)
    assert flags(env, none) == {"grasp": True, "hit": False}
    place_arm(env, "right", grip + [0, 0, 0.1], down_quat(np.pi), 0.05)  # hammer in the air, not held
    assert not flags(env, none)["grasp"]
    set_joint(env, "nail_depth", [-0.02])  # nail driven 2 cm
    assert flags(env, {"grasp": True, "hit": False})["hit"]
    assert not flags(env, none)["hit"]  # a driven nail counts only after the hammer was grasped
    set_joint(env, "nail_depth", [-0.01])
    assert not flags(env, {"grasp": True, "hit": False})["hit"]


def _run_without(env, seed, side):
    env.reset(seed)
    plan = env.task.demo_plan(env, env.initial_state, np.random.default_rng([seed, 1]), 0.0)
    plan = Plan(left=[] if side == "left" else plan.left, right=[] if side == "right" else plan.right)
    info = {}
    for a in plan_to_actions(env, plan):
        _, info = env.step(a)
    return info


def test_order_matters_the_block_must_be_positioned_first(env):
    info = _run_without(env, 0, "left")  # the hammer strikes where the nail should be: bare table
    assert info["stages"] == {"grasp": True, "hit": False}
    info = _run_without(env, 0, "right")
    assert info["stages"] == {"grasp": False, "hit": False}
    assert -env.data.qpos[env.model.joint("nail_depth").qposadr[0]] < 0.005  # placing alone drives nothing


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
