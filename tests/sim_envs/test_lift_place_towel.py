"""lift_place_towel: detectors on constructed states, one arm alone fails (slow), demonstrator (slow)."""

import mujoco
import numpy as np
import pytest

import sim_envs
from sim_envs.demo import Plan, plan_to_actions, run_demo
from sim_envs.tasks import cloth
from sim_envs.tasks.lift_place_towel import TOWEL, ZONE_CENTRE, LiftPlaceTowel

NOBODY = {"left": False, "right": False}
BOTH = {"left": True, "right": True}
N = TOWEL.count[0]


def flat(centre_xy=(0.0, 0.42)) -> np.ndarray:
    pos = cloth.rest_positions(TOWEL)
    pos[:, :2] += np.asarray(centre_xy) - pos[:, :2].mean(axis=0)
    return pos


def hanging(top_z: float) -> np.ndarray:
    """Held by its front edge (iy = 0) at top_z, hanging straight down."""
    pos = flat()
    iy = np.arange(TOWEL.nvert) % N
    pos[:, 1] = pos[0, 1]
    pos[:, 2] = top_z - iy * TOWEL.size[1] / (N - 1)
    return pos


@pytest.fixture(scope="module")
def task():
    return LiftPlaceTowel()


def test_lift_needs_the_whole_towel_in_the_air(task):
    assert task.detect(flat(), NOBODY, {}) == {"lift": False, "place": False}
    assert task.detect(hanging(0.29), BOTH, {})["lift"]
    assert not task.detect(hanging(0.24), BOTH, {})["lift"]  # its lower edge still drags on the table
    corner = hanging(0.5)
    corner[:, 2] -= 0.2 * (np.arange(TOWEL.nvert) // N) / (N - 1)  # one corner high: hung by a corner
    assert corner[:, 2].min() > 0.02
    assert not task.detect(corner, {"left": True, "right": False}, {})["lift"]


def test_place_needs_a_spread_released_towel_in_the_zone(task):
    laid = flat(ZONE_CENTRE)
    assert task.detect(laid, NOBODY, {"lift": True})["place"]
    assert not task.detect(laid, NOBODY, {})["place"]  # never lifted (dragged there)
    assert not task.detect(laid, {"left": True, "right": False}, {"lift": True})["place"]  # still held
    assert not task.detect(flat(), NOBODY, {"lift": True})["place"]  # outside the zone
    bunched = laid.copy()
    bunched[:, :2] = ZONE_CENTRE + 0.5 * (bunched[:, :2] - ZONE_CENTRE)  # in the zone but a quarter spread
    assert not task.detect(bunched, NOBODY, {"lift": True})["place"]
    folded = laid.copy()
    back = np.arange(TOWEL.nvert) % N >= N // 2
    folded[back, 2] += 0.03  # half of it standing in a fold
    assert not task.detect(folded, NOBODY, {"lift": True})["place"]


def test_stage_flags_read_the_simulated_towel():
    env = sim_envs.make_env("lift_place_towel", render=False)
    try:
        env.reset(0)
        assert env.task.stage_flags(env, {}) == {"lift": False, "place": False}
        env.task.flex(env).set_positions(env.model, env.data, flat(ZONE_CENTRE))
        mujoco.mj_forward(env.model, env.data)
        assert env.task.stage_flags(env, {"lift": True}) == {"lift": False, "place": True}
    finally:
        env.close()


@pytest.mark.slow
@pytest.mark.parametrize("alone", ["left", "right"])
def test_one_arm_alone_cannot_lift_and_place(alone):
    """The demonstrator's plan for one arm only (the other stays at its start pose): the towel, held by
    one corner, still drags on the table when lifted and lands bunched up."""
    env = sim_envs.make_env("lift_place_towel", render=False)
    try:
        env.reset(0)
        rng = np.random.default_rng([0, 1])
        full = env.task.demo_plan(env, env.initial_state, rng, 0.0)
        plan = Plan(left=full.left if alone == "left" else [], right=full.right if alone == "right" else [])
        flex = env.task.flex(env)
        info, held = {}, 0
        for a in plan_to_actions(env, plan):
            _, info = env.step(a)
            held = max(held, flex.held(env.data, alone).size)
        assert held > 0  # the one arm did take its corner
        assert not info["stages"]["lift"] and not info["success"]
        # and the towel does not lie spread in the zone either, whatever the stage order would allow
        assert not env.task.detect(flex.positions(env.data), {"left": False, "right": False}, {"lift": True})[
            "place"
        ]
    finally:
        env.close()


@pytest.mark.slow
def test_demonstrator_succeeds():
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    env = sim_envs.make_env("lift_place_towel", render=False)
    try:
        results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    finally:
        env.close()
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
