import mujoco
import numpy as np
import pytest
from constructed_state import flags, place_arm, set_joint

import sim_envs
from sim_envs.demo import Plan, down_quat, plan_to_actions, run_demo
from sim_envs.tasks.open_toolbox import GRASP_DZ, lid_angle

FINGER_ON_BOLT = 0.0320  # finger slide position that presses the pads 0.5 mm into the 2 cm bolt


@pytest.fixture(scope="module")
def env():
    e = sim_envs.make_env("open_toolbox", render=False)
    yield e
    e.close()


def test_objects_rest_where_sampled(env):
    """The sampled initial state is at rest: holding the start pose for 1 s moves no object."""
    for seed in (0, 1):
        env.reset(seed)
        before = {b: env.body_pos(b) for b in ["toolbox", "toolbox_lid"]}
        for _ in range(50):
            env.step(env.start_action())
        for b, p in before.items():
            assert np.linalg.norm(env.body_pos(b) - p) < 0.003, (seed, b)


def test_stage_flags_on_constructed_states(env):
    none = {"grasp": False, "open": False}
    after = {"grasp": True, "open": False}
    env.reset(0)
    set_joint(env, "toolbox_joint", [0.0, 0.53, 0.0, 1, 0, 0, 0])
    assert flags(env, none) == none
    for side in ("left", "right"):
        mujoco.mj_forward(env.model, env.data)
        bolt = env.body_pos(f"latch_{side}") + [0, 0, GRASP_DZ]
        place_arm(env, side, bolt, down_quat(0.0 if side == "left" else np.pi), FINGER_ON_BOLT)
    assert flags(env, none) == {"grasp": True, "open": False}
    set_joint(env, "lid_hinge", [0.8])
    assert flags(env, after)["open"] and not flags(env, none)["open"]
    set_joint(env, "lid_hinge", [0.3])
    assert not flags(env, after)["open"]


@pytest.mark.parametrize("frozen", ["left", "right"])
def test_one_arm_cannot_open_the_lid(env, frozen):
    env.reset(0)
    plan = env.task.demo_plan(env, env.initial_state, np.random.default_rng([0, 1]), 0.0)
    plan = Plan(left=[] if frozen == "left" else plan.left, right=[] if frozen == "right" else plan.right)
    ever_open, angle, pulled = False, [], []
    working = "right" if frozen == "left" else "left"
    for a in plan_to_actions(env, plan):
        _, info = env.step(a)
        # the open condition itself, as if the grasp stage had been reached: never met
        ever_open |= env.task.stage_flags(env, {"grasp": True, "open": False})["open"]
        angle.append(lid_angle(env))
        pulled.append(env.data.qpos[env.model.joint(f"latch_{working}_slide").qposadr[0]])
    assert not ever_open and not info["success"]
    assert max(pulled) > 0.03  # the working arm did pull its bolt clear ...
    assert max(angle) < 0.05  # ... and the other bolt kept the lid shut


@pytest.mark.slow
def test_demonstrator_succeeds(env):
    # >= 90% of 20 seeds (DESIGN §5), at twice the recorder's default demo_noise
    results = [run_demo(env, seed, noise=1.0) for seed in range(20)]
    assert sum(r.success for r in results) >= 18, [r.stages for r in results]
