"""lift_board (sync): both arms grasp the end tabs of a long board lying across two blocks and lift it level.

Stages (latched by the env):
  grasp  each arm holds the board (its end tab) between both its fingers;
  lift   after grasp: both ends of the board are >= 5 cm above where they rested and the board is level
         (tilt < 10 deg).

Why one arm cannot succeed: the board is 50 cm long and weighs 1.2 kg, and its 10 cm wide middle does not
fit in the 7 cm gripper opening, so a gripper can only hold it by the 6 cm end tabs. Gripped at one end,
the weight acts 21 cm from the grasp (~2.5 N m), more than the friction torque two finger pads can resist,
so the board pivots in the grasp about the far block: the far end stays down and the board tips (tested).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, two_hand_grasp_plan, yaw_of
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

BOARD_GEOMS = ("board", "board_tab_left", "board_tab_right")
BOARD_HALF = np.array([0.25, 0.05, 0.01])  # overall; the end tabs are 6 cm wide
BLOCK_HALF_HEIGHT = 0.02
BOARD_REST_Z = 2 * BLOCK_HALF_HEIGHT + BOARD_HALF[2]  # board centre height on the blocks
BLOCK_OFFSET = 0.12  # blocks' distance from the board centre along the board
GRASP_OFFSET = 0.21  # grasp points' distance from the board centre along the board
CENTRE_RANGE = ((-0.03, 0.03), (0.44, 0.58))
YAW_RANGE = (-0.15, 0.15)  # rad, about world z
LIFT_M = 0.05
LEVEL_COS = float(np.cos(np.radians(10.0)))


def board_ends(centre: np.ndarray, xmat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World positions (3,) of the board's left (-x) and right (+x) end centres."""
    axis = np.asarray(xmat, float).reshape(3, 3)[:, 0] * BOARD_HALF[0]
    return centre - axis, centre + axis


def _yaw_quat(yaw: float) -> list[float]:
    return [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]


class LiftBoard(Task):
    name = "lift_board"
    kind = "sync"
    stages = ("grasp", "lift")
    episode_len = 300

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CENTRE_RANGE[0])
        cy = rng.uniform(*CENTRE_RANGE[1])
        yaw = rng.uniform(*YAW_RANGE)
        slack = rng.uniform(-0.01, 0.01, size=2)  # blocks are placed by hand, not exactly
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        centre = np.array([cx, cy, BOARD_REST_Z])
        q = _yaw_quat(yaw)
        state = {"board_joint": np.array([*centre, *q])}
        for k, (name, sign) in enumerate((("block_left", -1.0), ("block_right", 1.0))):
            p = centre + sign * (BLOCK_OFFSET + slack[k]) * axis
            p[2] = BLOCK_HALF_HEIGHT
            state[f"{name}_joint"] = np.array([*p, *q])
        return state

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        grasp = env.grips("left", BOARD_GEOMS) and env.grips("right", BOARD_GEOMS)
        xmat = np.asarray(env.body_xmat("board")).reshape(3, 3)
        ends = board_ends(env.body_pos("board"), xmat)
        high = min(e[2] for e in ends) > BOARD_REST_Z + LIFT_M
        level = xmat[2, 2] > LEVEL_COS
        return {"grasp": bool(grasp), "lift": bool(reached.get("grasp")) and bool(high and level)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        centre = np.asarray(state["board_joint"][:3], float)
        yaw = yaw_of(state["board_joint"])
        return two_hand_grasp_plan(centre, yaw, GRASP_OFFSET, grasp_dz=0.002, lift=0.15, lift_jitter=0.5)
