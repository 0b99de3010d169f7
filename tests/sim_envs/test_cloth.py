"""Cloth machinery shared by the towel and bag tasks: builders, vertex placement, geometry, grasp aid."""

import mujoco
import numpy as np
import pytest

import sim_envs
from sim_envs.demo import plan_to_actions
from sim_envs.tasks import cloth
from sim_envs.tasks.fold_towel import TOWEL


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("lift_place_towel", render=False)
    yield e
    e.close()


def test_rest_positions_match_the_compiled_flexcomp(env):
    flex = env.task.flex(env)
    assert flex.nvert == TOWEL.nvert == 64
    np.testing.assert_allclose(
        env.model.body_pos[flex.body_ids], cloth.rest_positions(env.task.flex_params), atol=1e-6
    )


def test_towel_rests_above_the_table(env):
    """Held still for 1 s, no vertex centre goes below the table top (z = 0) and the sheet stays put
    (vertices chatter on their contacts by up to ~3.5 mm vertically on mujoco 3.8.1; bounded, no drift)."""
    env.reset(0)
    flex = env.task.flex(env)
    start = flex.positions(env.data)
    action = env.start_action()
    for _ in range(50):
        env.step(action)
    pos = flex.positions(env.data)
    assert pos[:, 2].min() > 0.5 * env.task.flex_params.radius  # penetration < half the cloth radius
    assert pos[:, 2].max() < 0.012
    assert np.abs(pos - start)[:, :2].max() < 0.003
    assert flex.speeds(env.data).max() < 0.5


def test_same_seed_same_towel(env):
    flex = env.task.flex(env)
    env.reset(5)
    a = flex.positions(env.data)
    env.reset(5)
    assert np.array_equal(a, flex.positions(env.data))
    env.reset(6)
    assert not np.allclose(a, flex.positions(env.data))


def test_pose_state_rotates_about_the_centre():
    state = cloth.pose_state(TOWEL, np.array([0.1, 0.4]), np.pi / 2)
    disp = np.array([[state[f"towel_{i}_{a}"][0] for a in "xyz"] for i in range(TOWEL.nvert)])
    pos = cloth.rest_positions(TOWEL) + disp
    np.testing.assert_allclose(pos.mean(axis=0)[:2], [0.1, 0.4], atol=1e-12)
    c = pos[cloth.grid_corners(TOWEL.count)]
    # corner (-x,-y) goes to (+x,-y) relative to the centre under a quarter turn
    np.testing.assert_allclose(c[0, :2] - [0.1, 0.4], [0.12, -0.12], atol=1e-12)


def test_hull_area():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5], [0.2, 0.7]], float)
    assert cloth.hull_area(sq) == pytest.approx(1.0)
    assert cloth.hull_area(np.array([[0, 0], [1, 1], [2, 2]], float)) == pytest.approx(0.0)
    assert cloth.hull_area(cloth.rest_positions(TOWEL)[:, :2]) == pytest.approx(0.24 * 0.24)


def test_in_zone_and_off_table():
    pts = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.05], [0.3, 0.0, 0.01]])
    assert cloth.in_zone(pts, np.array([0.0, 0.0]), np.array([0.2, 0.2])).tolist() == [True, True, False]
    assert cloth.off_table(pts, 0.02).tolist() == [False, True, False]


def folded_diagonally(pos):
    return cloth.fold_diagonally(pos, TOWEL.count)


def test_diagonal_fold_detector():
    flat = cloth.rest_positions(TOWEL)
    corners = cloth.grid_corners(TOWEL.count)
    assert cloth.diagonal_fold(flat, corners, 0.24) == (False, -1)
    folded = folded_diagonally(flat)
    ok, k = cloth.diagonal_fold(folded, corners, 0.24)
    assert ok and corners[k] == 0
    # corners side by side at the same height (sheets passing through each other) are not a fold
    level = folded.copy()
    level[0, 2] = flat[63, 2]
    assert not cloth.diagonal_fold(level, corners, 0.24)[0]
    # bunched up: the fold-line corners pulled together
    bunched = folded.copy()
    bunched[[7, 56], :2] = bunched[[7, 56], :2] * 0.5 + bunched[[7, 56], :2].mean(axis=0) * 0.5
    assert not cloth.diagonal_fold(bunched, corners, 0.24)[0]


def test_set_positions_round_trip(env):
    env.reset(0)
    flex = env.task.flex(env)
    target = folded_diagonally(cloth.rest_positions(TOWEL)) + [0.05, -0.02, 0.0]
    flex.set_positions(env.model, env.data, target)
    mujoco.mj_forward(env.model, env.data)
    np.testing.assert_allclose(flex.positions(env.data), target, atol=1e-12)


def test_grasp_aid_attaches_only_to_a_closed_gripper_over_the_cloth():
    """The fold demonstrator's first 1.8 s: the left gripper closes on the corner and holds 1-4 vertices
    including that corner; the right gripper (open, far away) holds none; opening releases."""
    e = sim_envs.make_env("fold_towel", render=False)
    try:
        e.reset(0)
        flex = e.task.flex(e)
        rng = np.random.default_rng([0, 1])
        acts = plan_to_actions(e, e.task.demo_plan(e, e.initial_state, rng, 0.0), num_steps=90)
        held_at = []
        for a in acts:
            e.step(a)
            held_at.append(flex.held(e.data, "left").size)
        assert held_at[40] == 0  # still open above the corner
        left = flex.held(e.data, "left")
        assert 1 <= left.size <= 4
        corners = cloth.grid_corners(TOWEL.count)
        assert set(left.tolist()) & set(corners.tolist())
        assert flex.held(e.data, "right").size == 0
        open_action = acts[-1].copy()
        open_action[6] = 1.0
        for _ in range(15):
            e.step(open_action)
        assert flex.held(e.data, "left").size == 0
    finally:
        e.close()


def test_grasp_aid_needs_closing_pads_around_the_cloth(env, sim_helpers):
    """Closed but still fingers swept onto the towel take nothing; closing there takes the corner."""
    from sim_envs.demo import down_quat
    from sim_envs.scene import FINGER_CLOSED, FINGER_OPEN, arm_prefix

    env.reset(0)
    flex = env.task.flex(env)
    corner = flex.positions(env.data)[cloth.grid_corners(TOWEL.count)[0]]
    nearly_closed = FINGER_CLOSED + 0.2 * (FINGER_OPEN - FINGER_CLOSED)
    sim_helpers.place_arm(env, "left", corner + [0.004, 0.004, 0.034], down_quat(0.0), nearly_closed)
    mujoco.mj_forward(env.model, env.data)
    env.task.after_physics(env)
    assert flex.held(env.data, "left").size == 0  # not closing
    dof = env.model.joint(f"{arm_prefix('left')}/left_finger").dofadr[0]
    env.data.qvel[dof] = -0.02  # m/s: the pads are closing
    env.task.after_physics(env)
    held = flex.held(env.data, "left")
    assert 1 <= held.size <= 4 and cloth.grid_corners(TOWEL.count)[0] in held
    assert flex.held(env.data, "right").size == 0
