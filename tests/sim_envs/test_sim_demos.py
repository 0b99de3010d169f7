"""Scripted demonstrators of the ACT anchors: >= 9 of 10 seeds succeed; demo_noise varies the demos."""

import numpy as np
import pytest

import sim_envs
from sim_envs.demo import Plan, Waypoint, jitter_plan, plan_to_actions, run_demo


@pytest.mark.parametrize("task", ["transfer_cube", "insertion"])
def test_demonstrator_succeeds_on_nine_of_ten_seeds(task):
    env = sim_envs.make_env(task, render=False)
    results = [run_demo(env, seed, 0.5) for seed in range(10)]  # 0.5: the recorder's default noise
    wins = sum(r.success for r in results)
    assert wins >= 9, [r.stages for r in results]
    assert all(all(r.stages.values()) for r in results if r.success)  # success implies every stage
    # smooth joint targets (no IK flips near the wrist singularity): < 0.1 rad per 20 ms on every arm joint
    arm = [0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11, 12]
    assert max(np.abs(np.diff(r.action[:, arm], axis=0)).max() for r in results) < 0.1


@pytest.mark.slow
@pytest.mark.parametrize("task", ["transfer_cube", "insertion"])
@pytest.mark.parametrize("noise", [0.0, 1.0])
def test_demonstrator_succeeds_on_twenty_seeds_at_other_noise_levels(task, noise):
    env = sim_envs.make_env(task, render=False)
    wins = sum(run_demo(env, seed, noise).success for seed in range(100, 120))
    assert wins >= 18


def test_demo_noise_changes_the_demo_and_zero_is_deterministic():
    env = sim_envs.make_env("transfer_cube", render=False)
    a0 = run_demo(env, 5, 0.0, num_steps=120).action
    b0 = run_demo(env, 5, 0.0, num_steps=120).action
    a1 = run_demo(env, 5, 1.0, num_steps=120).action
    b1 = run_demo(env, 5, 1.0, num_steps=120).action
    np.testing.assert_array_equal(a0, b0)
    np.testing.assert_array_equal(a1, b1)  # noise is seeded by the episode seed
    assert np.abs(a0 - a1).max() > 0.01


def test_jitter_keeps_arms_in_sync_and_times_ordered():
    q = np.array([1.0, 0, 0, 0])
    plan = Plan(
        left=[Waypoint(1.0, np.zeros(3), q, 1.0), Waypoint(2.0, np.zeros(3), q, 0.0, jitter=0.0)],
        right=[Waypoint(2.0, np.ones(3), q, 1.0), Waypoint(3.0, np.ones(3), q, 0.0)],
    )
    out = jitter_plan(plan, np.random.default_rng(0), 1.0)
    assert out.left[1].t == out.right[0].t != 2.0  # a shared time warp
    assert out.left[0].t < out.left[1].t < out.right[1].t
    np.testing.assert_array_equal(out.left[1].pos, np.zeros(3))  # jitter=0: precise waypoint
    assert not np.allclose(out.right[1].pos, np.ones(3))


def test_ik_trajectory_reaches_the_waypoints():
    env = sim_envs.make_env("transfer_cube", render=False)
    env.reset(0)
    from sim_envs.demo import down_quat
    from sim_envs.ik import ArmIK

    target = np.array([0.1, 0.45, 0.15])
    plan = Plan(right=[Waypoint(1.0, target, down_quat(np.pi), 1.0)])
    actions = plan_to_actions(env, plan, num_steps=60)
    pos, _ = ArmIK(env.model, "right").forward(actions[-1, 7:13])
    np.testing.assert_allclose(pos, target, atol=1e-3)
    np.testing.assert_allclose(actions[:, :7], np.repeat(env.start_action()[None, :7], 60, 0))  # left idle
    for a in actions:
        env.step(a)
    np.testing.assert_allclose(env.site_pos("right_grasp"), target, atol=5e-3)  # the servos track it
