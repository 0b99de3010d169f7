"""What every registered task must do, parametrized over `sim_envs.TASKS` (task files keep what is theirs)."""

import numpy as np
import pytest

import sim_envs
from sim_envs.demo import run_demo


@pytest.fixture(scope="module", params=list(sim_envs.TASKS))
def env(request):
    e = sim_envs.make_env(request.param, render=False)
    yield e
    e.close()


def test_same_seed_same_initial_state(env):
    env.reset(4)
    a = env.data.qpos.copy()
    env.reset(4)
    assert np.array_equal(a, env.data.qpos)
    env.reset(5)
    assert not np.allclose(a, env.data.qpos)


def test_same_seed_same_demonstration(env):
    # the first 1.2 s at twice the recorder's default noise: enough for the plans to reach the objects
    a, b = run_demo(env, 3, noise=1.0, num_steps=60), run_demo(env, 3, noise=1.0, num_steps=60)
    assert np.array_equal(a.action, b.action) and np.array_equal(a.qpos, b.qpos)
    assert not np.array_equal(a.action, run_demo(env, 4, noise=1.0, num_steps=60).action)
