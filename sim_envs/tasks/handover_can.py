"""handover_can (async): the right arm picks a standing can, hands it to the left arm, which places it
upright on a target disc.

Stages (latched by the env, each requires the previous one):
  grasp     the can is held between both right fingers and lifted >= 3 cm off the table;
  handover  the can is held between both left fingers, touches no right finger, and is still in the air;
  place     the can stands upright (tilt < 15 deg) on the table with its axis within 4 cm of the target
            centre, touching no finger.

Order matters: the left arm cannot reach the can where it starts (it stands on the right half of the
table), so the handover only happens if the right arm first brings the can to the middle.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat
from sim_envs.scene import TABLE_GEOM, finger_geoms
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

CAN_GEOM = "can"
CAN_HALF_HEIGHT = 0.06
CAN_XY_RANGE = ((0.06, 0.16), (0.42, 0.60))  # on the right half, within the right arm's reach
TARGET_XY_RANGE = ((-0.20, -0.10), (0.42, 0.60))  # on the left half
LIFT_M = 0.03  # can bottom above the table for "in the air"
PLACE_RADIUS_M = 0.04
UPRIGHT_COS = float(np.cos(np.radians(15.0)))
HANDOVER_POINT = np.array([0.03, 0.5, 0.17])  # can centre while the arms exchange it
TOP_GRASP_DZ = 0.035  # right grasp site above the can centre (fingers around the upper part)
SIDE_GRASP = np.array([-0.015, 0.0, -0.03])  # left grasp site relative to the can centre (lower part)


def _touches_fingers(env: SimEnv, side: str) -> bool:
    return any(env.touching(g, CAN_GEOM) for g in finger_geoms(side))


class HandoverCan(Task):
    name = "handover_can"
    kind = "async"
    stages = ("grasp", "handover", "place")
    episode_len = 450

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CAN_XY_RANGE[0])
        cy = rng.uniform(*CAN_XY_RANGE[1])
        yaw = rng.uniform(-np.pi, np.pi)  # only the label shows it
        tx = rng.uniform(*TARGET_XY_RANGE[0])
        ty = rng.uniform(*TARGET_XY_RANGE[1])
        quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        return {
            "can_joint": np.array([cx, cy, CAN_HALF_HEIGHT, *quat]),
            "can_target_x": np.array([tx]),
            "can_target_y": np.array([ty]),
        }

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        pos = env.body_pos("can")
        upright = float(np.asarray(env.body_xmat("can")).reshape(3, 3)[2, 2]) > UPRIGHT_COS
        in_air = pos[2] - CAN_HALF_HEIGHT > LIFT_M and not env.touching(CAN_GEOM, TABLE_GEOM)
        grasp = env.grips("right", CAN_GEOM) and in_air
        handover = bool(reached.get("grasp")) and env.grips("left", CAN_GEOM) and in_air
        handover = handover and not _touches_fingers(env, "right")
        off = np.linalg.norm(pos[:2] - env.body_pos("can_target")[:2])
        free = not (_touches_fingers(env, "left") or _touches_fingers(env, "right"))
        on_table = env.touching(CAN_GEOM, TABLE_GEOM) and pos[2] < CAN_HALF_HEIGHT + 0.005
        place = bool(reached.get("handover")) and upright and on_table and off < PLACE_RADIUS_M and free
        return {"grasp": bool(grasp), "handover": bool(handover), "place": bool(place)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        can = np.asarray(state["can_joint"][:3], float)
        target = np.array([state["can_target_x"][0], state["can_target_y"][0], CAN_HALF_HEIGHT])
        up = np.array([0.0, 0.0, 1.0])
        hand = HANDOVER_POINT
        top = down_quat(0.0)  # right arm, fingers down, closing along world y
        side = np.array([1.0, 0.0, 0.0, 0.0])  # left arm, fingers along +x, closing along world y
        grip_r = can + up * TOP_GRASP_DZ
        at_hand_r = hand + up * TOP_GRASP_DZ
        at_hand_l = hand + SIDE_GRASP
        place_l = target + SIDE_GRASP + up * 0.004  # release a few mm above the table
        right = [
            Waypoint(0.8, grip_r + up * 0.12, top, 1.0),
            Waypoint(1.1, grip_r + up * 0.04, top, 1.0, jitter=0.0),  # straight down from here
            Waypoint(1.4, grip_r, top, 1.0, jitter=0.0),
            Waypoint(1.7, grip_r, top, 0.0, jitter=0.0),
            Waypoint(1.9, grip_r, top, 0.0, jitter=0.0),
            Waypoint(2.2, grip_r + up * 0.08, top, 0.0),
            Waypoint(2.9, at_hand_r, top, 0.0, jitter=0.0),
            Waypoint(4.5, at_hand_r, top, 0.0, jitter=0.0),
            Waypoint(4.7, at_hand_r, top, 1.0, jitter=0.0),
            Waypoint(5.2, at_hand_r + up * 0.12, top, 1.0),
            Waypoint(6.0, np.array([0.19, 0.5, 0.3]), top, 1.0),
        ]
        left = [
            Waypoint(2.4, at_hand_l + np.array([-0.135, 0.0, 0.0]), side, 1.0),
            Waypoint(2.9, at_hand_l + np.array([-0.06, 0.0, 0.0]), side, 1.0, jitter=0.0),  # straight in
            Waypoint(3.4, at_hand_l, side, 1.0, jitter=0.0),
            Waypoint(3.9, at_hand_l, side, 0.0, jitter=0.0),
            Waypoint(4.8, at_hand_l, side, 0.0, jitter=0.0),
            Waypoint(5.2, at_hand_l + up * 0.03, side, 0.0),
            Waypoint(6.3, place_l + up * 0.03, side, 0.0, jitter=0.3),
            Waypoint(6.6, place_l, side, 0.0, jitter=0.0),
            Waypoint(6.8, place_l, side, 0.0, jitter=0.0),
            Waypoint(7.0, place_l, side, 1.0, jitter=0.0),
            Waypoint(7.6, place_l + np.array([-0.12, 0.0, 0.03]), side, 1.0),
        ]
        return Plan(left=left, right=right)
