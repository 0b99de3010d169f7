"""handover_bag (async): the left arm picks a soft bag off the table and hands it to the right arm.

The bag is a 12 x 8 x 3.6 cm soft pouch: a `dim="3"` flexcomp grid of 4 x 3 x 2 vertices (a tetrahedral
mesh) held together by soft edge constraints, so it sags and squashes where it is held
(sim_envs/tasks/cloth.py). It lies on the left half of the table, its yaw randomised. The left arm takes
it by its left end (pads closing along the bag, pinching the end's top and bottom vertices), lifts it to
the middle of the table; the right arm takes the bag's free right end, the left arm lets go, and the
right arm carries the bag to the right.

Stages (latched by the env):
  grasp     the left gripper holds the bag and every vertex is > 2 cm above the table;
  handover  after grasp: the right gripper holds the bag, the left does not, and every vertex is > 2 cm
            above the table.

Order matters: the handover only counts after the left arm's grasp, so a right arm that picks the bag
off the table itself scores nothing (tested on constructed states).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat, quat_from_axes
from sim_envs.tasks.cloth import ClothTask, FlexParams, off_table, pose_state, rest_positions

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

BAG = FlexParams(
    name="bag",
    count=(4, 3, 2),
    size=(0.12, 0.08, 0.036),
    pos=(0.0, 0.5, 0.0225),
    mass=0.12,
    young=0.0,  # elasticity and edge constraints cannot be combined; soft edge constraints make it squishy
    edge_solref=(0.01, 1.0),
    selfcollide="none",  # a tetrahedral solid: its surface cannot fold onto itself
    rgba=(0.55, 0.3, 0.7, 1.0),
)
CENTRE_RANGE = ((-0.17, -0.11), (0.45, 0.55))
YAW_RANGE = (-0.3, 0.3)
AIR = 0.02
INSET = 0.015  # grasp point this far in from the bag's end, so the pads take the end's two vertex columns
HANDOVER = np.array([-0.10, 0.50, 0.20])  # left grasp site while the arms exchange the bag
SAG = 0.01  # how far the bag's free end droops below level while the left arm holds it (m)
FINAL = np.array([0.12, 0.50, 0.20])  # right grasp site at the end


def bag_pose(state: Mapping[str, np.ndarray]) -> tuple[np.ndarray, float]:
    """Bag centre (3,) and yaw from a `sample_state` result (from the vertex displacements)."""
    pos = rest_positions(BAG) + np.array(
        [[state[f"bag_{i}_{a}"][0] for a in "xyz"] for i in range(BAG.nvert)]
    )
    nx, ny, nz = BAG.count
    d = pos[(nx - 1) * ny * nz] - pos[0]  # vertex (nx-1, 0, 0) minus vertex (0, 0, 0): the bag's x axis
    return pos.mean(axis=0), float(np.arctan2(d[1], d[0]))


class HandoverBag(ClothTask):
    name = "handover_bag"
    kind = "async"
    stages = ("grasp", "handover")
    episode_len = 300
    flex_params = BAG
    flex_dim = 3

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CENTRE_RANGE[0])
        cy = rng.uniform(*CENTRE_RANGE[1])
        yaw = rng.uniform(*YAW_RANGE)
        return pose_state(BAG, np.array([cx, cy]), yaw)

    def detect(
        self, pos: np.ndarray, held: Mapping[str, bool], reached: Mapping[str, bool]
    ) -> dict[str, bool]:
        air = bool(off_table(pos, AIR).all())
        grasp = held.get("left", False) and air
        handover = (
            bool(reached.get("grasp")) and held.get("right", False) and not held.get("left", False) and air
        )
        return {"grasp": bool(grasp), "handover": bool(handover)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        centre, yaw = bag_pose(state)
        axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        half = 0.5 * BAG.size[0]
        top = centre[2] + 0.5 * BAG.size[2]
        up = np.array([0.0, 0.0, 1.0])
        ql = down_quat(yaw + np.pi / 2)  # left: from above, pads closing along the bag
        qr = quat_from_axes(
            -axis, up
        )  # right: level, fingers pointing back along the bag, closing vertically
        grab = centre - (half - INSET) * axis
        grab[2] = top
        # At the handover the bag keeps its yaw; its right end's mid-height is (length - 2 inset) along it
        # from the left grasp and half a bag height (plus the sag) below it. The right arm comes in level,
        # from beyond the end, so the two grippers stay a bag length apart.
        reach = HANDOVER + (BAG.size[0] - 2 * INSET) * axis - up * (0.5 * BAG.size[2] + SAG)
        pre = reach + 0.08 * axis
        plan = Plan()
        plan.left.extend(
            [
                Waypoint(0.6, grab + up * 0.08, ql, 1.0),
                Waypoint(1.1, grab, ql, 1.0, jitter=0.0),
                Waypoint(1.4, grab, ql, 0.0, jitter=0.0),
                Waypoint(1.6, grab, ql, 0.0, jitter=0.0),
                Waypoint(2.6, HANDOVER, ql, 0.0, jitter=0.0),
                Waypoint(3.7, HANDOVER, ql, 0.0, jitter=0.0),
                Waypoint(4.0, HANDOVER, ql, 1.0, jitter=0.0),
                Waypoint(4.6, HANDOVER + np.array([-0.08, 0.0, 0.05]), ql, 1.0),
            ]
        )
        plan.right.extend(
            [
                Waypoint(2.2, pre + up * 0.05, qr, 1.0),
                Waypoint(2.7, pre, qr, 1.0, jitter=0.0),
                Waypoint(3.1, reach, qr, 1.0, jitter=0.0),
                Waypoint(3.4, reach, qr, 0.0, jitter=0.0),
                Waypoint(3.6, reach, qr, 0.0, jitter=0.0),
                Waypoint(4.2, reach, qr, 0.0, jitter=0.0),
                Waypoint(5.2, FINAL, qr, 0.0, jitter=0.5),
            ]
        )
        return plan
