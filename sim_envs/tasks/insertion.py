"""ACT's insertion anchor: the left arm picks the socket, the right arm the peg; the peg goes in the socket.

Randomisation (ACT's): peg centre x ~ U[0.1, 0.2], y ~ U[0.4, 0.6]; socket centre x ~ U[-0.2, -0.1],
y ~ U[0.4, 0.6]; both axis-aligned along x, resting on the table.
Stages (the columns of ACT's results table; ACT's rewards 2-4): grasp (left fingers touch the socket,
right fingers the peg, neither object on the table), contact (peg touches the socket or its pin, neither on
the table), insert (the peg touches the pin inside the socket).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sim_envs.demo import Plan, Waypoint, quat_from_axes
from sim_envs.scene import finger_geoms
from sim_envs.task import Task

LEFT, RIGHT = finger_geoms("left"), finger_geoms("right")
SOCKET = ("socket-1", "socket-2", "socket-3", "socket-4")
PEG_HALF_LEN = 0.06
SOCKET_Z = 0.022  # socket centre height at rest
PEG_Z = 0.01
PIN_END = 0.04  # pin end, from the socket centre along x


class Insertion(Task):
    name = "insertion"
    kind = "anchor"
    stages = ("grasp", "contact", "insert")
    episode_len = 400

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        px, py = rng.uniform([0.1, 0.4], [0.2, 0.6])
        sx, sy = rng.uniform([-0.2, 0.4], [-0.1, 0.6])
        return {
            "peg_joint": np.array([px, py, PEG_Z, 1.0, 0.0, 0.0, 0.0]),
            "socket_joint": np.array([sx, sy, SOCKET_Z, 1.0, 0.0, 0.0, 0.0]),
        }

    def stage_flags(self, env, reached: Mapping[str, bool]) -> dict[str, bool]:
        left = env.touching(LEFT, SOCKET)
        right = env.touching(RIGHT, "red_peg")
        off_table = not env.touching("table", ("red_peg", *SOCKET))
        return {
            "grasp": left and right and off_table,
            # a clean insertion may reach the pin without grazing a wall, so the pin counts as contact too
            "contact": env.touching("red_peg", (*SOCKET, "pin")) and off_table,
            "insert": env.touching("red_peg", "pin"),
        }

    def demo_plan(self, env, state, rng: np.random.Generator, noise: float) -> Plan:
        peg = state["peg_joint"][:3]
        sock = state["socket_joint"][:3]
        l_down = quat_from_axes([0.0, 0.0, -1.0], [0.0, 1.0, 0.0])
        r_down = quat_from_axes([0.0, 0.0, -1.0], [0.0, -1.0, 0.0])
        l_off = np.array([0.0, 0.0, 0.012])  # grasp site above the socket centre, finger tips clear the table
        r_off = np.array([0.0, 0.0, 0.022])
        meet_z = 0.2
        sock_meet = np.array([-0.1, 0.5, meet_z])  # socket centre at the meeting point
        peg_line = sock_meet + [PIN_END + PEG_HALF_LEN, 0.0, 0.0]  # peg centre when its end meets the pin
        left = [
            Waypoint(1.0, sock + l_off + [0, 0, 0.1], l_down, 1.0),
            Waypoint(1.8, sock + l_off, l_down, 1.0, jitter=0.0),
            Waypoint(2.3, sock + l_off, l_down, 0.0, jitter=0.0),
            Waypoint(2.7, sock + l_off + [0, 0, 0.06], l_down, 0.0, jitter=0.0),
            Waypoint(4.2, sock_meet + l_off, l_down, 0.0, jitter=0.0),
            Waypoint(8.0, sock_meet + l_off, l_down, 0.0, jitter=0.0),
        ]
        right = [
            Waypoint(1.0, peg + r_off + [0, 0, 0.1], r_down, 1.0),
            Waypoint(1.8, peg + r_off, r_down, 1.0, jitter=0.0),
            Waypoint(2.3, peg + r_off, r_down, 0.0, jitter=0.0),
            Waypoint(2.7, peg + r_off + [0, 0, 0.06], r_down, 0.0, jitter=0.0),
            Waypoint(4.2, peg_line + r_off + [0.08, 0, 0], r_down, 0.0, jitter=0.0),
            Waypoint(5.0, peg_line + r_off + [0.05, 0, 0], r_down, 0.0, jitter=0.0),
            Waypoint(6.5, peg_line + r_off + [-0.01, 0, 0], r_down, 0.0, jitter=0.0),
            Waypoint(8.0, peg_line + r_off + [-0.01, 0, 0], r_down, 0.0, jitter=0.0),
        ]
        return Plan(left=left, right=right)
