"""fold_towel: stage detectors on constructed towel states (order matters), seeding, demonstrator (slow)."""

import mujoco
import numpy as np
import pytest

import sim_envs
from sim_envs.demo import run_demo
from sim_envs.tasks import cloth
from sim_envs.tasks.fold_towel import CORNERS, PICK_HEIGHT, TOWEL, ZONE_CENTRE, FoldTowel

NOBODY = {"left": False, "right": False}
REACHED_ALL = {"fold": True, "pick": True, "place": True}


def _rotated(pos: np.ndarray, yaw: float, centre_xy) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    mid = pos.mean(axis=0)
    out = (pos - mid) @ rot.T + mid
    out[:, :2] += np.asarray(centre_xy) - out[:, :2].mean(axis=0)
    return out


def flat_towel(centre_xy=(-0.04, 0.5)) -> np.ndarray:
    return _rotated(cloth.rest_positions(TOWEL), np.pi / 4, centre_xy)


def folded_towel(centre_xy=(-0.04, 0.5)) -> np.ndarray:
    """Folded along a diagonal, the fold line along y, the triangle's centroid at centre_xy."""
    return _rotated(cloth.fold_diagonally(cloth.rest_positions(TOWEL), TOWEL.count), -np.pi / 4, centre_xy)


@pytest.fixture(scope="module")
def task():
    return FoldTowel()


def test_flat_towel_reaches_nothing(task):
    assert task.detect(flat_towel(), NOBODY, {}) == {"fold": False, "pick": False, "place": False}


def test_fold_counts_once_the_towel_is_released(task):
    assert task.detect(folded_towel(), NOBODY, {})["fold"]
    assert not task.detect(folded_towel(), {"left": True, "right": False}, {})["fold"]


def test_pick_requires_the_fold_first(task):
    lifted = folded_towel()
    lifted[CORNERS[0], 2] = PICK_HEIGHT + 0.02  # the stacked corner pair held up
    lifted[CORNERS[2], 2] = PICK_HEIGHT + 0.01
    held = {"left": False, "right": True}
    assert task.detect(lifted, held, {"fold": True})["pick"]
    assert not task.detect(lifted, held, {})["pick"]  # order: no pick before a fold
    assert not task.detect(folded_towel(), held, {"fold": True})["pick"]  # held but on the table


def test_place_needs_a_folded_released_towel_in_the_zone(task):
    inside = folded_towel(ZONE_CENTRE)
    assert task.detect(inside, NOBODY, {"fold": True, "pick": True})["place"]
    assert not task.detect(inside, NOBODY, {"fold": True})["place"]  # order: placed without a pick
    assert not task.detect(inside, {"left": False, "right": True}, REACHED_ALL)["place"]  # still held
    assert not task.detect(folded_towel(), NOBODY, REACHED_ALL)["place"]  # folded but outside the zone
    # dragging the towel into the zone unfolded scores nothing, whatever was reached before
    assert not task.detect(flat_towel(ZONE_CENTRE), NOBODY, REACHED_ALL)["place"]


def test_stage_flags_read_the_simulated_towel():
    env = sim_envs.make_env("fold_towel", render=False)
    try:
        env.reset(0)
        flex = env.task.flex(env)
        assert env.task.stage_flags(env, {}) == {"fold": False, "pick": False, "place": False}
        flex.set_positions(env.model, env.data, folded_towel(ZONE_CENTRE))
        mujoco.mj_forward(env.model, env.data)
        assert env.task.stage_flags(env, {"fold": True, "pick": True}) == {
            "fold": True,
            "pick": False,
            "place": True,
        }
    finally:
        env.close()


def test_same_seed_same_initial_state_and_poses_vary():
    env = sim_envs.make_env("fold_towel", render=False)
    try:
        env.reset(4)
        a = env.data.qpos.copy()
        env.reset(4)
        assert np.array_equal(a, env.data.qpos)
        centres = []
        for seed in range(4):
            env.reset(seed)
            centres.append(env.task.flex(env).positions(env.data).mean(axis=0))
        assert np.ptp(np.array(centres)[:, :2], axis=0).min() > 0.005
    finally:
        env.close()


@pytest.mark.slow
def test_demonstrator_succeeds():
    # DESIGN §5 asks >= 90% of 20 seeds; the CI budget runs 10 (20 seeds were measured, see docs/tasks.md)
    env = sim_envs.make_env("fold_towel", render=False)
    try:
        results = [run_demo(env, seed, noise=1.0) for seed in range(10)]
    finally:
        env.close()
    assert sum(r.success for r in results) >= 9, [r.stages for r in results]
