"""open_lid (sync): both arms grasp the two handles of a pot lid and lift the lid off together.

Stages (latched by the env):
  grasp  each arm holds its handle (left arm the -x handle, right arm the +x one) between both fingers;
  lift   after grasp: the lid is >= 4 cm above where it rested, clear of the pot, and level (tilt < 15 deg).

Why one arm cannot succeed: the handles swing on hinges about the lid's tangent (see
sim_envs/assets/open_lid.xml), so a gripper transmits no twisting torque to the lid. Raised by one handle,
the lid pivots about its far edge, which stays caught inside the pot's rim, and tilts instead of coming
up level (tested with one arm's commands held at the start pose).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat
from sim_envs.scene import finger_geoms
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

LID_REST_Z = 0.085  # lid centre resting on the pot
HANDLE_OFFSET = 0.055  # handle hinges' distance from the lid centre
HANDLE_CENTRE_DZ = 0.03  # handle geom centre above the lid centre
GRASP_DZ = HANDLE_CENTRE_DZ + 0.015  # grasp site above the lid centre (fingertips clear the rim)
POT_GEOMS = ("pot", *(f"pot_rim_{k}" for k in range(16)))
CENTRE_RANGE = ((-0.04, 0.04), (0.46, 0.58))
YAW_RANGE = (-0.2, 0.2)
LIFT_M = 0.04
LEVEL_COS = float(np.cos(np.radians(15.0)))


def _held(env: SimEnv, side: str) -> bool:
    a, b = finger_geoms(side)
    handle = f"lid_handle_{side}"
    return env.touching(a, handle) and env.touching(b, handle)


class OpenLid(Task):
    name = "open_lid"
    kind = "sync"
    stages = ("grasp", "lift")
    episode_len = 300

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CENTRE_RANGE[0])
        cy = rng.uniform(*CENTRE_RANGE[1])
        yaw = rng.uniform(*YAW_RANGE)
        q = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        return {
            "pot_joint": np.array([cx, cy, 0.0, *q]),
            "lid_joint": np.array([cx, cy, LID_REST_Z, *q]),
            "lid_handle_left_hinge": np.zeros(1),
            "lid_handle_right_hinge": np.zeros(1),
        }

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        grasp = _held(env, "left") and _held(env, "right")
        pos = env.body_pos("lid")
        level = env.body_xmat("lid")[2, 2] > LEVEL_COS
        clear = pos[2] > LID_REST_Z + LIFT_M and not env.touching("lid", POT_GEOMS)
        return {"grasp": bool(grasp), "lift": bool(reached.get("grasp")) and bool(clear and level)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        centre = np.asarray(state["lid_joint"][:3], float)
        w, z = state["lid_joint"][3], state["lid_joint"][6]
        yaw = 2.0 * np.arctan2(z, w)
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        plan = Plan()
        for side, sign, quat in (("left", -1.0, down_quat(yaw)), ("right", 1.0, down_quat(yaw + np.pi))):
            g = centre + sign * HANDLE_OFFSET * axis + up * GRASP_DZ
            plan.arm(side).extend(
                [
                    Waypoint(0.9, g + up * 0.12, quat, 1.0),
                    Waypoint(1.3, g + up * 0.04, quat, 1.0, jitter=0.0),  # straight down from here
                    Waypoint(1.6, g, quat, 1.0, jitter=0.0),
                    Waypoint(1.9, g, quat, 0.0, jitter=0.0),
                    Waypoint(2.2, g, quat, 0.0, jitter=0.0),
                    Waypoint(3.4, g + up * 0.12, quat, 0.0, jitter=0.3),
                    Waypoint(5.0, g + up * 0.12, quat, 0.0, jitter=0.0),
                ]
            )
        return plan
