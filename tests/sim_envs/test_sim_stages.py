"""Stage detectors of the two ACT anchors on constructed states (arms placed by IK, objects set by hand)."""

import numpy as np
import pytest

import sim_envs
from sim_envs.demo import quat_from_axes

DOWN_L = quat_from_axes([0, 0, -1], [0, 1, 0])  # left gripper pointing down, closing along world y
DOWN_R = quat_from_axes([0, 0, -1], [0, -1, 0])
SIDE_L = quat_from_axes([1, 0, 0], [0, 0, 1])  # left gripper horizontal, closing vertically
PAD = 0.015  # finger pads sit this far beyond the grasp site along the fingers
FACE = 0.0224  # left-finger slide position at which the pad's inner face is on the gripper centre line


@pytest.fixture(scope="module")
def cube_env():
    e = sim_envs.make_env("transfer_cube", render=False)
    yield e
    e.close()


@pytest.fixture(scope="module")
def ins_env():
    e = sim_envs.make_env("insertion", render=False)
    yield e
    e.close()


def test_cube_at_rest_reaches_no_stage(cube_env, sim_helpers):
    cube_env.reset(0)
    assert not any(sim_helpers.flags_now(cube_env).values())


@pytest.mark.parametrize("z, lifted", [(0.2, True), (0.02, False)])
def test_cube_pinched_by_right(cube_env, sim_helpers, z, lifted):
    cube_env.reset(0)
    box = np.array([0.1, 0.5, z])
    sim_helpers.set_free(cube_env, "box_joint", box)
    sim_helpers.place_arm(cube_env, "right", box + [0, 0, PAD], DOWN_R, FACE + 0.02 - 0.0005)
    f = sim_helpers.flags_now(cube_env)
    assert f == {"touch": True, "lift": lifted, "transfer": False}


@pytest.mark.parametrize("right_touches", [False, True])
def test_cube_held_by_left(cube_env, sim_helpers, right_touches):
    cube_env.reset(0)
    box = np.array([0.0, 0.5, 0.22])
    sim_helpers.set_free(cube_env, "box_joint", box)
    sim_helpers.place_arm(cube_env, "left", box - [PAD, 0, 0], SIDE_L, FACE + 0.02 - 0.0005)
    if right_touches:
        sim_helpers.place_arm(cube_env, "right", box + [0, 0, PAD], DOWN_R, FACE + 0.02 - 0.0005)
    f = sim_helpers.flags_now(cube_env)
    assert f["transfer"] is (not right_touches)


def test_cube_grazing_one_left_finger_is_no_transfer(cube_env, sim_helpers):
    cube_env.reset(0)
    box = np.array([0.0, 0.5, 0.22])
    sim_helpers.set_free(cube_env, "box_joint", box + [0, 0, 0.007])  # off-centre along the closing axis
    sim_helpers.place_arm(cube_env, "left", box - [PAD, 0, 0], SIDE_L, 0.047)  # faces 2.5 cm from the centre
    f = sim_helpers.flags_now(cube_env)
    assert cube_env.touching("vx300s_left/10_left_gripper_finger", "red_box") != cube_env.touching(
        "vx300s_left/10_right_gripper_finger", "red_box"
    )
    assert f["transfer"] is False


def test_insertion_objects_at_rest_reach_no_stage(ins_env, sim_helpers):
    ins_env.reset(0)
    assert not any(sim_helpers.flags_now(ins_env).values())


def test_insertion_both_grasped_in_air(ins_env, sim_helpers):
    ins_env.reset(0)
    sock, peg = np.array([-0.12, 0.5, 0.2]), np.array([0.12, 0.5, 0.2])
    sim_helpers.set_free(ins_env, "socket_joint", sock)
    sim_helpers.set_free(ins_env, "peg_joint", peg)
    sim_helpers.place_arm(ins_env, "left", sock + [0, 0, PAD], DOWN_L, FACE + 0.022 - 0.0005)
    sim_helpers.place_arm(ins_env, "right", peg + [0, 0, PAD], DOWN_R, FACE + 0.01 - 0.0005)
    assert sim_helpers.flags_now(ins_env) == {"grasp": True, "contact": False, "insert": False}
    sim_helpers.set_free(ins_env, "socket_joint", sock - [0, 0, 0.178])  # socket back on the table
    assert sim_helpers.flags_now(ins_env)["grasp"] is False


@pytest.mark.parametrize("depth, inserted", [(0.0205, True), (-0.03, False)])
def test_insertion_peg_in_socket(ins_env, sim_helpers, depth, inserted):
    """Peg along the socket axis: `depth` into the bore (touching the pin at 2 cm) or resting on top."""
    ins_env.reset(0)
    sock = np.array([-0.1, 0.5, 0.2])
    sim_helpers.set_free(ins_env, "socket_joint", sock)
    if inserted:
        peg = sock + [0.06 + 0.06 - depth, 0, 0]
    else:
        peg = sock + [0.05, 0, 0.022 + 0.01 - 0.0005]  # lying across the socket's top wall
    sim_helpers.set_free(ins_env, "peg_joint", peg)
    f = sim_helpers.flags_now(ins_env)
    assert f == {"grasp": False, "contact": True, "insert": inserted}


def test_stages_latch(cube_env, sim_helpers):
    cube_env.reset(0)
    box = np.array([0.1, 0.5, 0.2])
    sim_helpers.set_free(cube_env, "box_joint", box)
    sim_helpers.place_arm(cube_env, "right", box + [0, 0, PAD], DOWN_R, FACE + 0.02 - 0.0005)
    cube_env.control_step(cube_env.qpos14())  # touching now: latched
    assert cube_env.reached["touch"]
    sim_helpers.set_free(cube_env, "box_joint", [0.1, 0.3, 0.02])  # moved away from the gripper
    cube_env.control_step(cube_env.qpos14())
    assert cube_env.reached["touch"] and not cube_env.task.stage_flags(cube_env, cube_env.reached)["touch"]
