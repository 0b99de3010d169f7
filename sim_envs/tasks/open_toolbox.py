"""open_toolbox (sync): both arms pull the toolbox's two side latches at once; the sprung lid pops open.

Stages (latched by the env):
  grasp  each arm holds its latch bolt (left arm the -x bolt, right arm the +x one) between both fingers;
  open   after grasp: the lid has swung >= 35 deg open on its hinge.

Why one arm cannot succeed: each bolt alone holds the lid shut (sim_envs/assets/open_toolbox.xml). Pulling
one bolt frees one front corner of the lid, the other bolt still blocks the other corner's lug, and the
rigid lid on its single back hinge cannot rise at all (tested with one arm's commands held at the start
pose). Both latches must be open at the same time.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, both_arms_top_down, descend_and_close, yaw_of
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

LATCH_POS = np.array([0.144, -0.055, 0.138])  # right bolt centre in the toolbox frame (left: x mirrored)
GRASP_DZ = 0.012  # grasp site above the bolt centre (finger tips clear the lid)
PULL_M = 0.04  # how far the demonstrator pulls each bolt outward (2.5 cm clears the lug)
CENTRE_RANGE = ((-0.03, 0.03), (0.50, 0.56))
YAW_RANGE = (-0.15, 0.15)
OPEN_RAD = float(np.radians(35.0))


def lid_angle(env: SimEnv) -> float:
    """Lid hinge angle in rad (0 = shut)."""
    return float(env.data.qpos[env.model.joint("lid_hinge").qposadr[0]])


class OpenToolbox(Task):
    name = "open_toolbox"
    kind = "sync"
    stages = ("grasp", "open")
    episode_len = 250

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CENTRE_RANGE[0])
        cy = rng.uniform(*CENTRE_RANGE[1])
        yaw = rng.uniform(*YAW_RANGE)
        return {
            "toolbox_joint": np.array([cx, cy, 0.0, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]),
            "lid_hinge": np.zeros(1),
            "latch_left_slide": np.zeros(1),
            "latch_right_slide": np.zeros(1),
        }

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        grasp = env.grips("left", "latch_left") and env.grips("right", "latch_right")
        return {"grasp": bool(grasp), "open": bool(reached.get("grasp")) and lid_angle(env) > OPEN_RAD}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        q = np.asarray(state["toolbox_joint"], float)
        yaw = yaw_of(q)
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        up = np.array([0.0, 0.0, 1.0])
        plan = Plan()
        for side, sign, quat in both_arms_top_down(yaw):
            g = q[:3] + rot @ (LATCH_POS * [sign, 1.0, 1.0]) + up * GRASP_DZ
            out = rot @ np.array([sign * PULL_M, 0.0, 0.0])
            plan.arm(side).extend(
                [
                    *descend_and_close(g, quat, above=0.1),
                    Waypoint(2.1, g, quat, 0.0, jitter=0.0),
                    Waypoint(2.7, g + out, quat, 0.0, jitter=0.0),  # both bolts out together
                    Waypoint(3.5, g + out, quat, 0.0, jitter=0.0),
                    Waypoint(3.7, g + out, quat, 1.0, jitter=0.0),
                    Waypoint(4.2, g + out + up * 0.1, quat, 1.0),
                ]
            )
        return plan
