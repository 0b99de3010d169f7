"""hit_hammer (async): the left arm brings a nail block to the middle of the table, the right arm picks a
hammer by its handle and drives the nail in with the head.

Stages (latched by the env):
  grasp  the hammer handle is held between both right fingers and the hammer is >= 3 cm off the table;
  hit    after grasp: the nail has been driven >= 1.5 cm into the block.

Order matters: the nail block starts out of the hammer's reach on the left half of the table; the strike
only lands on the nail if the left arm has positioned the block first (tested: with the left arm held at
its start pose the hammer comes down on the bare table).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat, yaw_of
from sim_envs.task import Task

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

HAMMER_REST_Z = 0.025  # handle centre height when the hammer lies on the table
HAMMER_GRASP_X = 0.05  # grasp point along the handle, from the hammer body origin
HEAD_X = -0.112  # head centre along the handle, from the hammer body origin
HEAD_HALF_Z = 0.025
BLOCK_HALF_Z = 0.025
NAIL_X = 0.03  # nail position along the block, from the block centre
BLOCK_GRASP_X = -0.03  # left grasp point along the block, away from the nail
NAIL_TOP_DZ = 0.037  # nail head top above the block top
HAMMER_RANGE = ((0.14, 0.20), (0.44, 0.58), (-0.3, 0.3))  # x, y, yaw
BLOCK_RANGE = ((-0.22, -0.15), (0.44, 0.58), (-0.3, 0.3))
STRIKE_XY = np.array([-0.02, 0.5])  # where the left arm puts the nail
LIFT_M = 0.03
DRIVEN_M = 0.015


def _along(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw), np.sin(yaw), 0.0])


class HitHammer(Task):
    name = "hit_hammer"
    kind = "async"
    stages = ("grasp", "hit")
    episode_len = 350

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        out = {}
        for joint, rng_xyw, z in (
            ("hammer_joint", HAMMER_RANGE, HAMMER_REST_Z),
            ("nail_block_joint", BLOCK_RANGE, BLOCK_HALF_Z),
        ):
            x, y, yaw = (rng.uniform(*r) for r in rng_xyw)
            out[joint] = np.array([x, y, z, np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        out["nail_depth"] = np.zeros(1)
        return out

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        held = env.grips("right", "hammer_handle")
        lifted = env.body_pos("hammer")[2] > HAMMER_REST_Z + LIFT_M
        depth = -float(env.data.qpos[env.model.joint("nail_depth").qposadr[0]])
        hit = bool(reached.get("grasp")) and depth >= DRIVEN_M
        return {"grasp": bool(held and lifted), "hit": hit}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        up = np.array([0.0, 0.0, 1.0])
        # left: pick the block beside its nail, put it down with the nail on the strike point, let go
        b = np.asarray(state["nail_block_joint"], float)
        b_yaw = yaw_of(b)
        pick_l = b[:3] + BLOCK_GRASP_X * _along(b_yaw) + up * 0.01
        put_l = (
            np.array([*STRIKE_XY, BLOCK_HALF_Z + 0.01]) + (BLOCK_GRASP_X - NAIL_X) * _along(0.0) + up * 0.003
        )
        ql_pick, ql_put = down_quat(b_yaw), down_quat(0.0)
        left = [
            Waypoint(0.9, pick_l + up * 0.1, ql_pick, 1.0),
            Waypoint(1.3, pick_l + up * 0.04, ql_pick, 1.0, jitter=0.0),
            Waypoint(1.6, pick_l, ql_pick, 1.0, jitter=0.0),
            Waypoint(1.9, pick_l, ql_pick, 0.0, jitter=0.0),
            Waypoint(2.1, pick_l, ql_pick, 0.0, jitter=0.0),
            Waypoint(2.5, pick_l + up * 0.08, ql_pick, 0.0),
            Waypoint(3.2, put_l + up * 0.05, ql_put, 0.0, jitter=0.3),
            Waypoint(3.5, put_l, ql_put, 0.0, jitter=0.0),
            Waypoint(3.7, put_l, ql_put, 1.0, jitter=0.0),
            Waypoint(4.1, put_l + np.array([-0.08, 0.0, 0.12]), ql_put, 1.0),
        ]
        # right: pick the hammer by the handle, carry it over the strike point, strike, lift
        h = np.asarray(state["hammer_joint"], float)
        h_yaw = yaw_of(h)
        grip_r = h[:3] + HAMMER_GRASP_X * _along(h_yaw) + up * 0.01
        qr_pick, qr_strike = down_quat(h_yaw + np.pi), down_quat(np.pi)
        # grasp site over the nail such that the head bottom is at the nail top, handle along world x
        nail_top = BLOCK_HALF_Z * 2 + NAIL_TOP_DZ
        over = np.array(
            [STRIKE_XY[0] + (HAMMER_GRASP_X - HEAD_X), STRIKE_XY[1], nail_top + HEAD_HALF_Z + 0.01]
        )
        right = [
            Waypoint(0.9, grip_r + up * 0.1, qr_pick, 1.0),
            Waypoint(1.3, grip_r + up * 0.04, qr_pick, 1.0, jitter=0.0),
            Waypoint(1.6, grip_r, qr_pick, 1.0, jitter=0.0),
            Waypoint(1.9, grip_r, qr_pick, 0.0, jitter=0.0),
            Waypoint(2.1, grip_r, qr_pick, 0.0, jitter=0.0),
            Waypoint(2.6, grip_r + up * 0.12, qr_pick, 0.0),
            Waypoint(3.6, over + up * 0.12, qr_strike, 0.0, jitter=0.5),
            Waypoint(4.3, over + up * 0.10, qr_strike, 0.0, jitter=0.0),
            Waypoint(4.5, over - up * 0.025, qr_strike, 0.0, jitter=0.0),  # the strike
            Waypoint(4.8, over - up * 0.025, qr_strike, 0.0, jitter=0.0),
            Waypoint(5.3, over + up * 0.1, qr_strike, 0.0),
        ]
        return Plan(left=left, right=right)
