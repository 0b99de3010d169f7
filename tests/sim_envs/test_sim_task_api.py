"""The Task contract of sim_envs/task.py, exercised by a minimal task written here (not in the registry)."""

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat, run_demo
from sim_envs.env import SimEnv
from sim_envs.scene import finger_geoms
from sim_envs.task import Task

BALL_XML = """<mujoco><worldbody>
  <body name="ball" pos="0.1 0.5 0.02"><freejoint name="ball_joint"/>
    <geom name="ball" type="sphere" size="0.02" mass="0.03" rgba="0 0.6 0 1"/></body>
</worldbody></mujoco>"""


class Poke(Task):
    name = "poke"
    kind = "async"
    stages = ("reach", "touch")
    episode_len = 120

    def __init__(self):
        self.calls = {"after_reset": 0, "after_physics": 0}  # test-only bookkeeping

    def mjcf(self):
        return BALL_XML

    def sample_state(self, rng):
        x, y = rng.uniform([0.05, 0.45], [0.15, 0.55])
        return {"ball_joint": np.array([x, y, 0.02, 1, 0, 0, 0])}

    def stage_flags(self, env, reached):
        near = np.linalg.norm(env.site_pos("right_grasp") - env.body_pos("ball")) < 0.08
        return {"reach": near, "touch": reached["reach"] and env.touching(finger_geoms("right"), "ball")}

    def demo_plan(self, env, state, rng, noise):
        ball = state["ball_joint"][:3]
        q = down_quat(np.pi)
        return Plan(
            right=[Waypoint(1.0, ball + [0, 0, 0.1], q, 1.0), Waypoint(1.8, ball + [0, 0, 0.01], q, 0.0)]
        )

    def after_reset(self, env):
        self.calls["after_reset"] += 1

    def after_physics(self, env):
        self.calls["after_physics"] += 1


def test_a_minimal_task_runs_through_the_base():
    task = Poke()
    env = SimEnv(task, render=False)
    ep = run_demo(env, seed=7, noise=0.0)
    assert env.spec.name == "poke" and env.spec.stages == ("reach", "touch")
    np.testing.assert_allclose(
        env.initial_state["ball_joint"][:2], Poke().sample_state(np.random.default_rng(7))["ball_joint"][:2]
    )
    assert ep.stages == {"reach": True, "touch": True} and ep.success
    assert ep.action.shape == (120, 14)
    assert task.calls == {"after_reset": 1, "after_physics": 120}
