import mujoco
import numpy as np
import pytest
from constructed_state import flags, place_arm, set_joint

import sim_envs
from sim_envs.demo import Plan, down_quat, plan_to_actions, run_demo
from sim_envs.tasks.open_lid import GRASP_DZ, HANDLE_OFFSET, LID_REST_Z

FINGER_ON_HANDLE = 0.0300  # finger slide position that presses the pads 0.5 mm into the 1.6 cm handle


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("open_lid", render=False)
    yield e
    e.close()


def _lid_with_grips(env, centre, pitch=0.0):
    set_joint(env, "lid_joint", [*centre, np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0])
    mujoco.mj_forward(env.model, env.data)
    for side, hinge in (("left", "lid_handle_left"), ("right", "lid_handle_right")):
        p = env.body_pos(hinge) + env.body_xmat(hinge) @ np.array([0.0, 0.0, GRASP_DZ - 0.005])
        place_arm(env, side, p, down_quat(0.0 if side == "left" else np.pi), FINGER_ON_HANDLE)


def test_sampled_initial_state_is_where_the_task_needs_it(env):
    env.reset(4)
    s = env.initial_state
    assert np.allclose(s["pot_joint"][:2], s["lid_joint"][:2])  # the lid starts on its pot


def test_objects_rest_where_sampled(env):
    """The sampled initial state is at rest: holding the start pose for 1 s moves no object."""
    for seed in (0, 1):
        env.reset(seed)
        before = {b: env.body_pos(b) for b in ["pot", "lid"]}
        for _ in range(50):
            env.step(env.start_action())
        for b, p in before.items():
            assert np.linalg.norm(env.body_pos(b) - p) < 0.003, (seed, b)


def test_stage_flags_on_constructed_states(env):
    none = {"grasp": False, "lift": False}
    after = {"grasp": True, "lift": False}
    env.reset(0)
    assert flags(env, none) == none and flags(env, after) == none  # lid resting on the pot
    centre = env.initial_state["lid_joint"][:3].copy()
    set_joint(env, "pot_joint", [0.0, 0.52, 0.0, 1, 0, 0, 0])
    _lid_with_grips(env, np.array([0.0, 0.52, LID_REST_Z + 0.08]))
    assert flags(env, none) == {"grasp": True, "lift": False}
    assert flags(env, after) == {"grasp": True, "lift": True}
    _lid_with_grips(env, np.array([0.0, 0.52, LID_REST_Z + 0.08]), pitch=0.4)  # 23 deg: not level
    assert not flags(env, after)["lift"]
    assert HANDLE_OFFSET > 0 and centre[2] == LID_REST_Z


@pytest.mark.parametrize("frozen", ["left", "right"])
def test_one_arm_cannot_lift_the_lid(env, frozen):
    env.reset(0)
    plan = env.task.demo_plan(env, env.initial_state, np.random.default_rng([0, 1]), 0.0)
    plan = Plan(left=[] if frozen == "left" else plan.left, right=[] if frozen == "right" else plan.right)
    ever_lifted, tilt = False, []
    for a in plan_to_actions(env, plan):
        _, info = env.step(a)
        # the lift condition itself, as if the grasp stage had been reached: never met
        ever_lifted |= env.task.stage_flags(env, {"grasp": True, "lift": False})["lift"]
        tilt.append(np.degrees(np.arccos(np.clip(env.body_xmat("lid")[2, 2], -1, 1))))
    assert not ever_lifted and not info["success"]
    assert env.body_pos("lid")[2] > LID_REST_Z + 0.03  # the one arm did raise its side ...
    assert max(tilt) > 30.0  # ... and the lid tipped about its far edge


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
