"""ACT's transfer-cube anchor: the right arm picks the red cube and hands it to the left arm.

Randomisation (ACT's): cube centre x ~ U[0, 0.2], y ~ U[0.4, 0.6] on the table, upright, axis-aligned.
Stages (the columns of ACT's results table; ACT's rewards 1, 2 and 4): touch (right fingers touch the
cube), lift (right fingers touch it, cube off the table), transfer (both left fingers touch it, no right
finger does, cube off the table: held by the left gripper alone). ACT's reward 3 (left touches) is not a
stage.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sim_envs.demo import Plan, Waypoint, quat_from_axes
from sim_envs.scene import finger_geoms
from sim_envs.task import Task

CUBE_HALF = 0.02
LEFT, RIGHT = finger_geoms("left"), finger_geoms("right")


class TransferCube(Task):
    name = "transfer_cube"
    kind = "anchor"
    stages = ("touch", "lift", "transfer")
    episode_len = 400

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        x, y = rng.uniform([0.0, 0.4], [0.2, 0.6])
        return {"box_joint": np.array([x, y, CUBE_HALF, 1.0, 0.0, 0.0, 0.0])}

    def stage_flags(self, env, reached: Mapping[str, bool]) -> dict[str, bool]:
        right = env.touching(RIGHT, "red_box")
        table = env.touching("table", "red_box")
        # "held" = both fingers of that gripper in contact: a falling cube grazing one finger is no transfer
        left_held = all(env.touching(g, "red_box") for g in LEFT)
        return {
            "touch": right,
            "lift": right and not table,
            "transfer": left_held and not right and not table,
        }

    def demo_plan(self, env, state, rng: np.random.Generator, noise: float) -> Plan:
        box = state["box_joint"][:3]
        meet = np.array([0.0, 0.5, 0.22])
        tilt = np.deg2rad(40.0)
        r_down = quat_from_axes([0.0, 0.0, -1.0], [0.0, -1.0, 0.0])  # fingers down, closing along world y
        # at the meeting point the right fingers lean toward -x, so the gripper body is up and to +x
        r_lean_dir = np.array([-np.sin(tilt), 0.0, -np.cos(tilt)])
        r_lean = quat_from_axes(r_lean_dir, [0.0, -1.0, 0.0])
        # left arm: fingers horizontal along +x, closing axis vertical: pinches the cube's top and bottom
        l_side = quat_from_axes([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        l_home = np.array([-0.22, 0.5, 0.25])
        right = [
            Waypoint(1.0, box + [0.0, 0.0, 0.10], r_down, 1.0),
            Waypoint(1.8, box + [0.0, 0.0, 0.0], r_down, 1.0, jitter=0.0),
            Waypoint(2.2, box + [0.0, 0.0, 0.0], r_down, 0.0, jitter=0.0),
            Waypoint(2.6, box + [0.0, 0.0, 0.06], r_down, 0.0, jitter=0.0),
            Waypoint(4.0, meet, r_lean, 0.0, jitter=0.0),
            Waypoint(5.6, meet, r_lean, 0.0, jitter=0.0),
            Waypoint(6.0, meet, r_lean, 1.0, jitter=0.0),
            Waypoint(6.8, meet - 0.1 * r_lean_dir + [0.0, 0.0, 0.03], r_lean, 1.0),
        ]
        left = [
            Waypoint(2.5, l_home, l_side, 1.0),
            Waypoint(4.2, meet + [-0.12, 0.0, 0.0], l_side, 1.0),
            Waypoint(5.0, meet + [-0.01, 0.0, 0.0], l_side, 1.0, jitter=0.0),
            Waypoint(5.4, meet + [-0.01, 0.0, 0.0], l_side, 0.0, jitter=0.0),
            Waypoint(6.4, meet + [-0.01, 0.0, 0.0], l_side, 0.0, jitter=0.0),
            Waypoint(7.4, meet + [-0.12, 0.0, 0.04], l_side, 0.0, jitter=0.0),
        ]
        return Plan(left=left, right=right)
