import numpy as np
import pytest

import sim_envs
from sim_envs.demo import plan_to_actions


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("transfer_cube", render_size=(24, 32))
    yield e
    e.close()


def test_observation_layout(env):
    obs = env.reset(0)
    assert obs["qpos"].shape == (14,) and obs["qvel"].shape == (14,)
    assert set(obs["images"]) == {"cam_high", "cam_low", "cam_left_wrist", "cam_right_wrist"}
    for img in obs["images"].values():
        assert img.shape == (24, 32, 3) and img.dtype == np.uint8 and img.std() > 0
    assert env.spec.stages == ("touch", "lift", "transfer") and env.spec.kind == "anchor"
    np.testing.assert_allclose(obs["qpos"], env.start_action(), atol=1e-6)


def test_same_seed_same_episode_different_seed_differs():
    env = sim_envs.make_env("transfer_cube", render=False)

    def rollout(seed):
        env.reset(seed)
        acts = plan_to_actions(env, env.task.demo_plan(env, env.initial_state, np.random.default_rng(0), 0.0))
        qs = [env.step(a)[0]["qpos"] for a in acts[:60]]
        return np.array(qs), env.body_pos("box")

    q1, b1 = rollout(3)
    q2, b2 = rollout(3)
    q3, b3 = rollout(4)
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(b1, b2)
    assert not np.allclose(b1, b3)


def test_step_holds_targets_and_rejects_bad_actions(env):
    obs = env.reset(0)
    target = obs["qpos"].copy()
    target[0] += 0.2  # left waist
    for _ in range(25):
        obs, info = env.step(target)
    assert abs(obs["qpos"][0] - target[0]) < 0.01
    assert set(info) == {"stages", "success"} and info["success"] is False
    with pytest.raises(ValueError, match="14 finite values"):
        env.step(np.zeros(13))
    with pytest.raises(ValueError, match="14 finite values"):
        env.step(np.full(14, np.nan))


def test_policy_hz_holds_or_interpolates():
    with pytest.raises(ValueError, match="policy_hz: 30"):
        sim_envs.make_env("transfer_cube", policy_hz=30, render=False)
    hold = sim_envs.make_env("transfer_cube", policy_hz=25, render=False)
    ramp = sim_envs.make_env("transfer_cube", policy_hz=25, render=False, interpolate=True)
    target = hold.start_action()
    target[7] += 0.3  # right waist
    for e in (hold, ramp):
        e.reset(0)
        e.step(target)
        assert e.t == 2  # one policy step = two 50 Hz control steps
    # interpolation commands half the step first, so the ramped arm lags the held one
    assert ramp.qpos14()[7] < hold.qpos14()[7] - 1e-3


def test_render_false_has_no_images():
    e = sim_envs.make_env("transfer_cube", render=False)
    assert e.reset(0)["images"] == {}
    with pytest.raises(RuntimeError, match="render=False"):
        e.render("cam_high")


def test_unknown_camera_is_refused():
    with pytest.raises(ValueError, match="cameras: unknown"):
        sim_envs.make_env("transfer_cube", cameras=["top"], render=False)
