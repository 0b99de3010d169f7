"""lift_place_towel (sync): both arms take the two front corners of a towel, lift it off the table and lay it
flat in the zone marked behind it.

The towel (24 x 24 cm flex sheet, sim_envs/tasks/cloth.py) lies flat in front of the zone, its yaw and
position randomised. Each arm takes the front corner on its side; the arms lift the front edge until the
whole towel hangs, carry it over the far end of the zone and lay it down by lowering the edge while
drawing it forwards, so the sheet unrolls flat onto the table.

Stages (latched by the env):
  lift   >= 95% of the towel's vertices are more than 2 cm above the table, and it hangs spread from
         one edge: its two highest corners are level (within 3 cm) and >= 75% of the edge length apart;
  place  after lift: >= 85% of the vertices are in the zone (34 x 33 cm), the towel lies spread out
         (>= 85% of its vertices within 2 cm of the table, convex-hull area >= 80% of the flat sheet's)
         and no gripper holds it.

Why one arm cannot succeed: held by one corner the sheet hangs along its diagonal, so it is never held
spread by an edge (the lift stage), and laid down from one corner it falls in folds that do not cover
80% of its area (both tested with one arm's half of the demonstrator's plan removed).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from sim_envs.demo import Plan, Waypoint, down_quat
from sim_envs.tasks.cloth import (
    ClothTask,
    FlexParams,
    grid_corners,
    hull_area,
    in_zone,
    off_table,
    pose_state,
    rest_positions,
)

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

# vertex damping = air drag: the hanging towel stops swinging before it is laid down
TOWEL = FlexParams(name="towel", rgba=(0.25, 0.45, 0.85, 1.0), vertex_damping=0.005)
CORNERS = grid_corners(TOWEL.count)  # (-x-y, -x+y, +x+y, +x-y)
EDGE = TOWEL.size[0]
FLAT_AREA = TOWEL.size[0] * TOWEL.size[1]
CENTRE_RANGE = ((-0.03, 0.03), (0.40, 0.44))
YAW_RANGE = (-0.2, 0.2)
ZONE_CENTRE = np.array([0.0, 0.58])
ZONE_HALF = np.array([0.17, 0.165])
LIFT_FRACTION = 0.95
LEVEL_M = 0.03
PLACE_FRACTION = 0.85
FLAT_HEIGHT = 0.02
FLAT_FRACTION = 0.85  # a laid towel may keep a wrinkle, not a fold
COVERAGE = 0.8
GRASP_Z = 0.034
LIFT_Z = 0.31  # grasp-site height with the towel hanging (held vertices ~4 cm higher than the edge length)


def corners_from_state(state: Mapping[str, np.ndarray]) -> np.ndarray:
    """(4, 3) initial corner positions from a `sample_state` result."""
    rest = rest_positions(TOWEL)[CORNERS]
    return rest + np.array([[state[f"towel_{i}_{a}"][0] for a in "xyz"] for i in CORNERS])


class LiftPlaceTowel(ClothTask):
    name = "lift_place_towel"
    kind = "sync"
    stages = ("lift", "place")
    episode_len = 380
    flex_params = TOWEL

    def extra_mjcf(self) -> str:
        (x, y), (hx, hy) = ZONE_CENTRE, ZONE_HALF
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
        # lifted: off the table and hanging spread from one edge (its two highest corners level and apart)
        c = pos[CORNERS]
        top2 = c[np.argsort(c[:, 2])[-2:]]
        spread = (
            abs(top2[0, 2] - top2[1, 2]) < LEVEL_M and np.linalg.norm(top2[0, :2] - top2[1, :2]) > 0.75 * EDGE
        )
        lift = float(np.mean(off_table(pos, FLAT_HEIGHT))) >= LIFT_FRACTION and spread
        inside = float(np.mean(in_zone(pos, ZONE_CENTRE, ZONE_HALF))) >= PLACE_FRACTION
        resting = float(np.mean(~off_table(pos, FLAT_HEIGHT))) >= FLAT_FRACTION
        flat = resting and hull_area(pos[:, :2]) >= COVERAGE * FLAT_AREA
        place = bool(reached.get("lift")) and inside and flat and not any(held.values())
        return {"lift": bool(lift), "place": bool(place)}

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        c = corners_from_state(state)
        up = np.array([0.0, 0.0, 1.0])
        g = np.array([0.0, 0.0, GRASP_Z])
        # the two front corners (smallest y), the left arm takes the one with the smaller x
        front = sorted(np.argsort(c[:, 1])[:2], key=lambda i: c[i, 0])
        half = 0.5 * EDGE - 0.004  # hold the edge just short of taut: slack buckles the sheet when laid
        far_y = ZONE_CENTRE[1] + 0.5 * EDGE - 0.005  # where the far edge lands: the towel centred in the zone
        # While both arms hold the sheet their waypoints are precise (jitter 0): independent per-arm jitter
        # would stretch or slacken the held edge. The demos still vary by the shared time warp.
        plan = Plan()
        for side, k, sign, quat in (
            ("left", front[0], -1.0, down_quat(0.0)),
            ("right", front[1], 1.0, down_quat(np.pi)),
        ):
            p = c[k] + g
            inward = np.append(np.sign(np.mean(c[:, :2], axis=0) - c[k, :2]) * 0.004, 0.0)
            p = p + inward  # fingers just inside the corner, so the corner vertex is between the pads
            x = ZONE_CENTRE[0] + sign * half
            carry = np.array([x, far_y, LIFT_Z])
            # lay down along the line on which the hanging part's length equals the edge's height, so the
            # sheet unrolls onto the table from its far edge without slack; a last pull takes out the rest
            touch = np.array([x, far_y, EDGE + GRASP_Z + 0.03])
            low = np.array([x, far_y - EDGE - 0.01, GRASP_Z + 0.03])
            lay = np.array([x, far_y - EDGE - 0.02, GRASP_Z + 0.005])
            plan.arm(side).extend(
                [
                    Waypoint(0.7, p + up * 0.08, quat, 1.0),
                    Waypoint(1.2, p, quat, 1.0, jitter=0.0),
                    Waypoint(1.5, p, quat, 0.0, jitter=0.0),
                    Waypoint(1.7, p, quat, 0.0, jitter=0.0),
                    Waypoint(2.6, np.array([p[0], p[1], LIFT_Z]), quat, 0.0, jitter=0.0),
                    Waypoint(3.8, carry, quat, 0.0, jitter=0.0),
                    Waypoint(4.3, carry, quat, 0.0, jitter=0.0),  # let the hanging sheet stop swinging
                    Waypoint(4.6, touch, quat, 0.0, jitter=0.0),
                    Waypoint(5.9, low, quat, 0.0, jitter=0.0),
                    Waypoint(6.4, lay, quat, 0.0, jitter=0.0),
                    Waypoint(6.7, lay, quat, 1.0, jitter=0.0),
                    Waypoint(7.1, lay + up * 0.1, quat, 1.0),
                ]
            )
        return plan
