import mujoco
import numpy as np
import pytest
from constructed_state import flags, place_arm, set_joint

import sim_envs
from sim_envs.demo import Plan, down_quat, plan_to_actions, run_demo
from sim_envs.scene import finger_geoms
from sim_envs.tasks.lift_board import BOARD_GEOMS, BOARD_REST_Z, GRASP_OFFSET, LIFT_M, board_ends

FINGER_ON_BOARD = 0.0520  # finger slide position that presses the pads 0.5 mm into the 6 cm board


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("lift_board", render=False)
    yield e
    e.close()


def _board_with_grips(env, centre, pitch=0.0):
    """Board at `centre`, pitched about world y by `pitch`, with both arms' fingers around its ends."""
    quat = [np.cos(pitch / 2), 0.0, np.sin(pitch / 2), 0.0]
    set_joint(env, "board_joint", [*centre, *quat])
    mujoco.mj_forward(env.model, env.data)
    axis = env.body_xmat("board")[:, 0]
    place_arm(env, "left", centre - GRASP_OFFSET * axis, down_quat(0.0), FINGER_ON_BOARD)
    place_arm(env, "right", centre + GRASP_OFFSET * axis, down_quat(np.pi), FINGER_ON_BOARD)


def test_objects_rest_where_sampled(env):
    """The sampled initial state is at rest: holding the start pose for 1 s moves no object."""
    for seed in (0, 1):
        env.reset(seed)
        before = {b: env.body_pos(b) for b in ["board", "block_left", "block_right"]}
        for _ in range(50):
            env.step(env.start_action())
        for b, p in before.items():
            assert np.linalg.norm(env.body_pos(b) - p) < 0.003, (seed, b)


def test_stage_flags_on_constructed_states(env):
    none = {"grasp": False, "lift": False}
    env.reset(0)
    assert flags(env, none) == none  # board resting on its blocks
    _board_with_grips(env, np.array([0.0, 0.5, BOARD_REST_Z + 0.08]))
    assert flags(env, none) == {"grasp": True, "lift": False}  # lift needs a grasp before it
    assert flags(env, {"grasp": True, "lift": False}) == {"grasp": True, "lift": True}
    _board_with_grips(env, np.array([0.0, 0.5, BOARD_REST_Z + 0.08]), pitch=0.3)  # 17 deg: not level
    assert not flags(env, {"grasp": True, "lift": False})["lift"]
    env.reset(0)
    place_arm(env, "left", np.array([-0.2, 0.5, 0.3]), down_quat(0.0), 0.05)
    assert not flags(env, none)["grasp"]


def test_only_the_end_tabs_fit_in_the_open_gripper(env):
    """Fully open fingers straddle an end tab but cut into the 10 cm middle: no arm can hold the middle."""
    env.reset(0)
    set_joint(env, "board_joint", [0.0, 0.5, BOARD_REST_Z, 1, 0, 0, 0])
    place_arm(env, "left", np.array([-GRASP_OFFSET, 0.5, BOARD_REST_Z]), down_quat(0.0), 0.058)
    mujoco.mj_forward(env.model, env.data)
    assert not env.touching(finger_geoms("left"), BOARD_GEOMS)
    place_arm(env, "left", np.array([-0.08, 0.5, BOARD_REST_Z]), down_quat(0.0), 0.058)
    mujoco.mj_forward(env.model, env.data)
    assert env.touching(finger_geoms("left"), "board")


def _one_arm(env, seed, frozen):
    """Run the scripted plan with `frozen` arm's waypoints removed; record the board's pose."""
    env.reset(seed)
    plan = env.task.demo_plan(env, env.initial_state, np.random.default_rng([seed, 1]), 0.0)
    plan = Plan(left=[] if frozen == "left" else plan.left, right=[] if frozen == "right" else plan.right)
    low_end, tilt, info, ever_lifted = [], [], {}, False
    for a in plan_to_actions(env, plan):
        _, info = env.step(a)
        # the lift condition itself, as if the grasp stage had been reached: never met
        ever_lifted |= env.task.stage_flags(env, {"grasp": True, "lift": False})["lift"]
        xmat = env.body_xmat("board")
        low_end.append(min(e[2] for e in board_ends(env.body_pos("board"), xmat)))
        tilt.append(np.degrees(np.arccos(np.clip(xmat[2, 2], -1, 1))))
    return info, ever_lifted, np.array(low_end), np.array(tilt)


@pytest.mark.parametrize("frozen", ["left", "right"])
def test_one_arm_cannot_lift_the_board(env, frozen):
    info, ever_lifted, low_end, tilt = _one_arm(env, 0, frozen)
    assert not ever_lifted and not info["success"]
    assert low_end.max() < BOARD_REST_Z + LIFT_M  # the far end never leaves its block
    assert tilt.max() > 15.0  # the board pivots in the one-armed grasp


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
