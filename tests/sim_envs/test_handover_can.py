import numpy as np
import pytest
from constructed_state import flags, place_arm, set_joint

import sim_envs
from sim_envs.demo import Plan, down_quat, jitter_plan, plan_to_actions, run_demo
from sim_envs.scene import gripper_to_finger
from sim_envs.tasks.handover_can import CAN_HALF_HEIGHT, SIDE_GRASP, TOP_GRASP_DZ

SIDE_QUAT = np.array([1.0, 0.0, 0.0, 0.0])
FINGER_ON_CAN = 0.0455  # finger slide position that presses the pads 1 mm into the 4.8 cm can


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("handover_can", render=False)
    yield e
    e.close()


def test_sampled_initial_state_is_where_the_task_needs_it(env):
    env.reset(5)
    s = env.initial_state
    assert 0.06 <= s["can_joint"][0] <= 0.16 and -0.2 <= s["can_target_x"][0] <= -0.1


def test_objects_rest_where_sampled(env):
    """The sampled initial state is at rest: holding the start pose for 1 s moves no object."""
    for seed in (0, 1):
        env.reset(seed)
        before = {b: env.body_pos(b) for b in ["can"]}
        for _ in range(50):
            env.step(env.start_action())
        for b, p in before.items():
            assert np.linalg.norm(env.body_pos(b) - p) < 0.003, (seed, b)


def test_stage_flags_on_constructed_states(env):
    none = {"grasp": False, "handover": False, "place": False}
    env.reset(0)
    assert flags(env, none) == none  # can standing at its start

    # right fingers around the top of the can, can 10 cm in the air
    can = np.array([0.05, 0.5, 0.16])
    set_joint(env, "can_joint", [*can, 1, 0, 0, 0])
    place_arm(env, "right", can + [0, 0, TOP_GRASP_DZ], down_quat(0.0), FINGER_ON_CAN)
    assert flags(env, none) == {"grasp": True, "handover": False, "place": False}

    # left fingers around the lower part as well: not a handover while the right still touches it
    place_arm(env, "left", can + SIDE_GRASP, SIDE_QUAT, FINGER_ON_CAN)
    assert not flags(env, {**none, "grasp": True})["handover"]
    # right opened and moved away: handover, but only after a grasp
    place_arm(env, "right", can + [0.12, 0, 0.1], down_quat(0.0), float(gripper_to_finger(1.0)))
    assert flags(env, {**none, "grasp": True})["handover"]
    assert not flags(env, none)["handover"]

    # can released upright on the target disc: place (after handover only)
    env.reset(0)
    tx, ty = env.initial_state["can_target_x"][0], env.initial_state["can_target_y"][0]
    set_joint(env, "can_joint", [tx + 0.01, ty, CAN_HALF_HEIGHT - 0.0005, 1, 0, 0, 0])
    after = {"grasp": True, "handover": True, "place": False}
    assert flags(env, after)["place"]
    assert not flags(env, none)["place"]
    set_joint(env, "can_joint", [tx + 0.08, ty, CAN_HALF_HEIGHT - 0.0005, 1, 0, 0, 0])  # off target
    assert not flags(env, after)["place"]
    lying = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]  # fallen over on the target
    set_joint(env, "can_joint", [tx, ty, 0.024, *lying])
    assert not flags(env, after)["place"]


def _run_without(env, seed, side):
    """The scripted plan with one arm's waypoints removed (that arm holds its start pose)."""
    env.reset(seed)
    plan = env.task.demo_plan(env, env.initial_state, np.random.default_rng([seed, 1]), 0.0)
    plan = Plan(left=[] if side == "left" else plan.left, right=[] if side == "right" else plan.right)
    info = {}
    for a in plan_to_actions(env, jitter_plan(plan, np.random.default_rng(0), 0.0)):
        _, info = env.step(a)
    return info


def test_order_matters_left_alone_cannot_take_the_can(env):
    info = _run_without(env, 1, "right")  # the left arm reaches for the handover point first
    assert info["stages"] == {"grasp": False, "handover": False, "place": False}
    info = _run_without(env, 1, "left")  # grasped and brought over, but nobody takes it
    assert info["stages"]["grasp"] and not info["stages"]["handover"] and not info["success"]


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
    assert all(len(r.action) == env.spec.episode_len for r in results)
