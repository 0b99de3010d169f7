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

from sim_envs.demo import Plan, two_hand_grasp_plan, yaw_of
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
        grasp = env.grips("left", "lid_handle_left") and env.grips("right", "lid_handle_right")
        pos = env.body_pos("lid")
        level = env.body_xmat("lid")[2, 2] > LEVEL_COS
        clear = pos[2] > LID_REST_Z + LIFT_M and not env.touching("lid", POT_GEOMS)
        return {"grasp": bool(grasp), "lift": bool(reached.get("grasp")) and bool(clear and level)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        centre = np.asarray(state["lid_joint"][:3], float)
        yaw = yaw_of(state["lid_joint"])
        return two_hand_grasp_plan(centre, yaw, HANDLE_OFFSET, grasp_dz=GRASP_DZ, lift=0.12, lift_jitter=0.3)
