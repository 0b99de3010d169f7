import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim_envs
from sim_envs.gym_registration import gym_id


def test_every_task_is_registered():
    for task in sim_envs.TASKS:
        assert gym_id(task) in gymnasium.registry
    assert gym_id("transfer_cube") == "act_iace/TransferCube-v0"


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_gymnasium_checker_passes_on_transfer_cube():
    env = gymnasium.make("act_iace/TransferCube-v0", render_size=(12, 16))
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert reward == 0.0 and not terminated and not truncated
    assert set(info["stages"]) == {"touch", "lift", "transfer"}
    env.close()


def test_truncates_at_episode_length():
    env = gymnasium.make("act_iace/Insertion-v0", render=False, policy_hz=25)
    obs, _ = env.reset(seed=1)
    steps, truncated = 0, False
    hold = np.asarray(obs["qpos"], np.float32)
    while not truncated:
        _, _, _, truncated, _ = env.step(hold)
        steps += 1
    assert steps == 400 // 2
    env.close()
