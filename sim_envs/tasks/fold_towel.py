"""fold_towel (async): the left arm folds a towel in half; then the right arm drags the folded towel into a
marked zone.

The towel (a 24 x 24 cm flex sheet, sim_envs/tasks/cloth.py) lies flat, turned 45 deg +- 15 deg so one corner
points at each arm. The left arm takes the corner nearest to it and lays it on the opposite corner: a
fold in half along the diagonal (a one-gripper fold; a fold along the edge's midline needs the whole edge
carried and does not stay square when only its middle is held). The right arm then takes the two stacked
corners and drags the folded triangle into the zone marked on the right of the table.

Stages (latched by the env, each requires the previous one):
  fold   the towel is folded along a diagonal (one corner within 20% of the edge length of its opposite
         corner and above it, the other two corners still spread) and no gripper holds it;
  pick   after fold: a gripper holds the towel with one of its corners > 3 cm above the table;
  place  after pick: >= 90% of the vertices are inside the zone, the towel is still folded and nothing
         holds it.

Order matters: pick and place only count on a folded towel, so dragging the flat towel into the zone
first scores nothing (tested on constructed states).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat
from sim_envs.tasks.cloth import (
    ClothTask,
    FlexParams,
    diagonal_fold,
    grid_corners,
    in_zone,
    pose_state,
    rest_positions,
)

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

TOWEL = FlexParams(name="towel", rgba=(0.85, 0.35, 0.25, 1.0))
CORNERS = grid_corners(TOWEL.count)
CENTRE_RANGE = ((-0.06, -0.02), (0.46, 0.54))
YAW_RANGE = (np.pi / 4 - 0.26, np.pi / 4 + 0.26)
ZONE_CENTRE = np.array([0.13, 0.5])
ZONE_HALF = np.array([0.12, 0.21])
PLACE_FRACTION = 0.9
PICK_HEIGHT = 0.03
GRASP_Z = 0.034  # grasp-site height over a vertex on the table (fingertips just above the table)
DRAG = 0.10  # how far the folded towel is dragged along its apex direction (m)


def towel_corners(state: Mapping[str, np.ndarray]) -> np.ndarray:
    """(4, 3) initial corner positions from a `sample_state` result."""
    rest = rest_positions(TOWEL)[CORNERS]
    disp = np.array([[state[f"towel_{i}_{a}"][0] for a in "xyz"] for i in CORNERS])
    return rest + disp


class FoldTowel(ClothTask):
    name = "fold_towel"
    kind = "async"
    stages = ("fold", "pick", "place")
    episode_len = 450
    flex_params = TOWEL

    def extra_mjcf(self) -> str:
        x, y = ZONE_CENTRE
        hx, hy = ZONE_HALF
        return f"""<mujoco><worldbody>
  <geom name="zone" type="box" pos="{x} {y} 0.0002" size="{hx} {hy} 0.0002" rgba="0.3 0.75 0.35 1"
        contype="0" conaffinity="0"/>
</worldbody></mujoco>"""

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        cx = rng.uniform(*CENTRE_RANGE[0])
        cy = rng.uniform(*CENTRE_RANGE[1])
        yaw = rng.uniform(*YAW_RANGE)
        return pose_state(TOWEL, np.array([cx, cy]), yaw)

    def detect(
        self, pos: np.ndarray, held: Mapping[str, bool], reached: Mapping[str, bool]
    ) -> dict[str, bool]:
        folded, _ = diagonal_fold(pos, CORNERS, TOWEL.size[0])
        holding = any(held.values())
        fold = folded and not holding
        lifted = bool(np.max(pos[CORNERS, 2]) > PICK_HEIGHT)  # a pick takes the folded towel by a corner
        pick = bool(reached.get("fold")) and holding and lifted
        inside = float(np.mean(in_zone(pos, ZONE_CENTRE, ZONE_HALF)))
        place = bool(reached.get("pick")) and folded and not holding and inside >= PLACE_FRACTION
        return {"fold": bool(fold), "pick": bool(pick), "place": bool(place)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        c = towel_corners(state)
        a = c[int(np.argmin(c[:, 0]))]  # corner the left arm lifts
        b = c[int(np.argmax(c[:, 0]))]  # opposite corner (the fold lands here, the right arm drags it)
        up = np.array([0.0, 0.0, 1.0])
        g = np.array([0.0, 0.0, GRASP_Z])
        ql, qr = down_quat(0.0), down_quat(np.pi)
        mid = 0.5 * (a + b)
        apex_dir = np.append((b - mid)[:2] / np.linalg.norm((b - mid)[:2]), 0.0)
        drop = b + 0.006 * apex_dir + g + up * 0.004
        over = b + 0.25 * (a - b)  # 3/4 of the way over: high enough that the sheet falls flat behind it
        plan = Plan()
        plan.left.extend(
            [
                Waypoint(0.7, a + g + up * 0.08, ql, 1.0),
                Waypoint(1.2, a + g, ql, 1.0, jitter=0.0),
                Waypoint(1.5, a + g, ql, 0.0, jitter=0.0),
                Waypoint(1.7, a + g + up * 0.01, ql, 0.0, jitter=0.0),
                Waypoint(2.5, mid + g + up * 0.16, ql, 0.0, jitter=0.5),
                Waypoint(3.1, over + g + up * 0.09, ql, 0.0, jitter=0.3),
                Waypoint(3.6, drop, ql, 0.0, jitter=0.0),
                Waypoint(3.9, drop, ql, 1.0, jitter=0.0),
                Waypoint(4.3, drop + up * 0.08, ql, 1.0),
                Waypoint(4.9, mid - 0.12 * apex_dir + g + up * 0.15, ql, 1.0),
            ]
        )
        hold = b + g + up * 0.004
        target = hold + DRAG * apex_dir
        plan.right.extend(
            [
                Waypoint(4.1, hold + up * 0.10, qr, 1.0),
                Waypoint(4.6, hold, qr, 1.0, jitter=0.0),
                Waypoint(4.9, hold, qr, 0.0, jitter=0.0),
                Waypoint(5.1, hold, qr, 0.0, jitter=0.0),
                Waypoint(5.4, hold + up * 0.04, qr, 0.0, jitter=0.0),
                Waypoint(6.6, target + up * 0.04, qr, 0.0, jitter=0.3),
                Waypoint(7.0, target + up * 0.005, qr, 0.0, jitter=0.0),
                Waypoint(7.3, target + up * 0.005, qr, 1.0, jitter=0.0),
                Waypoint(7.8, target + up * 0.10, qr, 1.0),
            ]
        )
        return plan
