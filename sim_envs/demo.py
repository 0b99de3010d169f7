"""Scripted demonstrators: end-effector waypoint plans -> 50 Hz joint trajectories -> executed episodes.

A task's `demo_plan` returns a `Plan`: per arm, a list of `Waypoint(t, pos, quat, gripper)`. Between
waypoints the grasp-site position is interpolated linearly, the orientation by slerp and the gripper
linearly; the arm starts from its reset pose (an implicit waypoint at t = 0 unless the plan has one)
and holds the last waypoint after it.
`plan_to_actions` converts that to a `(T, 14)` joint-target trajectory by damped-least-squares IK on the
env's own model (sim_envs/ik.py), warm-started step to step; `run_demo` then executes it with
`env.step`, so the recorded actions are exactly the absolute joint targets a policy would send.

Why IK on the real arms rather than ACT's mocap-driven arms plus a replay: one pass instead of two, and
the recorded joints are the joints that ran (ACT's replay re-simulates with position servos, and the
replayed episode can diverge from the mocap one that was checked).

`demo_noise` (the `noise` argument): waypoint times are warped by one shared random warp (each interval
between consecutive distinct plan times scaled by exp(N(0, 0.15 * noise))), so both arms stay in sync,
and each waypoint position moves by N(0, (0.01 m * noise * waypoint.jitter)^2) per axis. noise = 0 gives
the deterministic plan.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from aloha_spec import CONTROL_HZ, SIDES
from sim_envs.ik import DEMO_SMOOTH, ArmIK

if TYPE_CHECKING:
    from sim_envs.env import SimEnv

POS_JITTER_M = 0.01
TIME_JITTER = 0.15


@dataclass(frozen=True)
class Waypoint:
    t: float  # seconds from the episode start
    pos: np.ndarray  # (3,) world position of the grasp site
    quat: np.ndarray  # (4,) wxyz world orientation of the gripper frame (x = along the fingers)
    gripper: float  # normalised, 1 = open, 0 = closed
    jitter: float = 1.0  # scale of the position noise; 0 for a waypoint that must be precise


@dataclass
class Plan:
    left: list[Waypoint] = field(default_factory=list)
    right: list[Waypoint] = field(default_factory=list)

    def arm(self, side: str) -> list[Waypoint]:
        return self.left if side == "left" else self.right


def quat_from_axes(x_axis, y_axis) -> np.ndarray:
    """wxyz quaternion of a frame with the given x (along the fingers) and y (finger closing) axes."""
    x = np.asarray(x_axis, float) / np.linalg.norm(x_axis)
    y = np.asarray(y_axis, float) - np.dot(y_axis, x) * x
    y /= np.linalg.norm(y)
    mat = np.stack([x, y, np.cross(x, y)], axis=1)
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, mat.reshape(-1))
    return q


def down_quat(yaw: float = 0.0, pitch: float = 0.0) -> np.ndarray:
    """Gripper pointing down (fingers along -z), closing axis at angle `yaw` from world +y (left arm's
    natural top-down grasp; the right arm's is yaw = pi). `pitch` (rad) tilts the fingers about the closing
    axis (right-hand rule)."""
    closing = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    along = np.array([0.0, 0.0, -1.0])
    if pitch:
        # rotate the finger direction about the closing axis
        along = np.cos(pitch) * along + np.sin(pitch) * np.cross(closing, along)
    return quat_from_axes(along, closing)


def yaw_of(free_qpos) -> float:
    """Yaw (rad, about world z) of a free joint's 7-d qpos [x, y, z, w, qx, qy, qz] turned about z only."""
    q = np.asarray(free_qpos, float)
    return float(2.0 * np.arctan2(q[6], q[3]))


def both_arms_top_down(yaw: float) -> tuple[tuple[str, float, np.ndarray], ...]:
    """(side, sign, gripper quaternion) of the two arms facing each other across an object at `yaw`:
    left at -1 along the object's axis, right at +1, both pointing down."""
    return (("left", -1.0, down_quat(yaw)), ("right", 1.0, down_quat(yaw + np.pi)))


def descend_and_close(g: np.ndarray, quat: np.ndarray, above: float) -> list[Waypoint]:
    """A top-down grasp at point `g` until t = 1.9 s: approach `above` metres over it, go straight down
    (no jitter from 4 cm up), arrive, close the gripper. Callers append the hold and what follows."""
    up = np.array([0.0, 0.0, 1.0])
    return [
        Waypoint(0.9, g + up * above, quat, 1.0),
        Waypoint(1.3, g + up * 0.04, quat, 1.0, jitter=0.0),  # straight down from here
        Waypoint(1.6, g, quat, 1.0, jitter=0.0),
        Waypoint(1.9, g, quat, 0.0, jitter=0.0),
    ]


def two_hand_grasp_plan(
    centre: np.ndarray, yaw: float, offset: float, grasp_dz: float, lift: float, lift_jitter: float
) -> Plan:
    """Both arms grasp top-down at `centre -/+ offset` along the object's yaw axis and lift together by
    `lift` metres: approach, straight descent, close, hold, lift, hold (the sync tasks' shared move)."""
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    up = np.array([0.0, 0.0, 1.0])
    plan = Plan()
    for side, sign, quat in both_arms_top_down(yaw):
        g = centre + sign * offset * axis + up * grasp_dz
        plan.arm(side).extend(
            [
                *descend_and_close(g, quat, above=0.12),
                Waypoint(2.2, g, quat, 0.0, jitter=0.0),
                Waypoint(3.4, g + up * lift, quat, 0.0, jitter=lift_jitter),
                Waypoint(5.0, g + up * lift, quat, 0.0, jitter=0.0),
            ]
        )
    return plan


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    if np.dot(q0, q1) < 0:
        q1 = -q1
    d = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
    if d > 0.9995:
        q = q0 + s * (q1 - q0)
    else:
        th = np.arccos(d)
        q = (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)
    return q / np.linalg.norm(q)


def jitter_plan(plan: Plan, rng: np.random.Generator, noise: float) -> Plan:
    """Shared time warp + per-waypoint position noise (see the module docstring)."""
    if noise <= 0:
        return plan
    times = sorted({wp.t for side in SIDES for wp in plan.arm(side)})
    knots = np.array(times, dtype=float)
    if len(knots) > 1:
        scale = np.exp(rng.normal(0.0, TIME_JITTER * noise, size=len(knots) - 1))
        warped = np.concatenate([[knots[0]], knots[0] + np.cumsum(np.diff(knots) * scale)])
    else:
        warped = knots
    out = Plan()
    for side in SIDES:
        for wp in plan.arm(side):
            t = float(np.interp(wp.t, knots, warped))
            pos = np.asarray(wp.pos, float) + rng.normal(0.0, POS_JITTER_M * noise * wp.jitter, size=3)
            out.arm(side).append(replace(wp, t=t, pos=pos))
    return out


def _arm_targets(wps: list[Waypoint], times: np.ndarray):
    """Interpolated (pos, quat, gripper) per control step, or None before the first waypoint."""
    wps = sorted(wps, key=lambda w: w.t)
    out = []
    for t in times:
        if not wps or t < wps[0].t:
            out.append(None)
            continue
        k = int(np.searchsorted([w.t for w in wps], t, side="right")) - 1
        a = wps[k]
        if k + 1 >= len(wps):
            out.append((np.asarray(a.pos, float), np.asarray(a.quat, float), a.gripper))
            continue
        b = wps[k + 1]
        s = 0.0 if b.t <= a.t else (t - a.t) / (b.t - a.t)
        pos = (1 - s) * np.asarray(a.pos, float) + s * np.asarray(b.pos, float)
        out.append((pos, _slerp(np.asarray(a.quat, float), np.asarray(b.quat, float), s),
                    (1 - s) * a.gripper + s * b.gripper))  # fmt: skip
    return out


def plan_to_actions(env: SimEnv, plan: Plan, num_steps: int | None = None) -> np.ndarray:
    """(T, 14) absolute joint targets (grippers normalised) that follow `plan` from env's current state.

    Action t is the target for the end of control step t, i.e. the plan sampled at (t + 1) / 50 s.
    """
    T = num_steps or env.spec.episode_len
    times = (np.arange(T) + 1) / CONTROL_HZ
    start = env.qpos14()
    actions = np.repeat(start[None], T, axis=0)
    for i, side in enumerate(SIDES):
        ik = ArmIK(env.model, side, smooth=DEMO_SMOOTH)
        ik.data.qpos[:] = env.data.qpos  # objects where they are (irrelevant to the arm's kinematics)
        q = start[7 * i : 7 * i + 6].copy()
        wps = list(plan.arm(side))
        if wps and min(w.t for w in wps) > 0:
            # move smoothly from where the arm is at reset to the first waypoint
            pos, quat = ik.forward(q)
            wps.insert(0, Waypoint(0.0, pos, quat, float(start[7 * i + 6]), jitter=0.0))
        for t, target in enumerate(_arm_targets(wps, times)):
            if target is not None:
                q, _ = ik.solve(q, target[0], target[1])
                actions[t, 7 * i : 7 * i + 6] = q
                actions[t, 7 * i + 6] = target[2]
            elif t > 0:
                actions[t, 7 * i : 7 * i + 7] = actions[t - 1, 7 * i : 7 * i + 7]
    return actions


@dataclass
class DemoEpisode:
    """One executed demonstration: observation t is what was seen before action t was sent."""

    seed: int
    qpos: np.ndarray  # (T, 14)
    qvel: np.ndarray  # (T, 14)
    action: np.ndarray  # (T, 14)
    images: dict[str, np.ndarray]  # cam -> (T, H, W, 3) uint8 (empty when the env does not render)
    stages: dict[str, bool]
    success: bool


def run_demo(env: SimEnv, seed: int, noise: float = 0.0, num_steps: int | None = None) -> DemoEpisode:
    """Reset `env` to `seed`, plan the task's scripted demonstration and execute it at 50 Hz.

    `num_steps` shortens (or lengthens) the episode; default `env.spec.episode_len`."""
    if env.policy_hz != CONTROL_HZ:
        raise ValueError(f"run_demo: env policy_hz={env.policy_hz}; demonstrations run at {CONTROL_HZ} Hz")
    obs = env.reset(seed)
    rng = np.random.default_rng([seed, 1])  # demonstrator stream, independent of the scene sampler's
    plan = jitter_plan(env.task.demo_plan(env, env.initial_state, rng, noise), rng, noise)
    # float32 before execution: the file stores float32 actions, so replaying them is exactly this episode
    actions = plan_to_actions(env, plan, num_steps).astype(np.float32)
    qpos, qvel, frames = [], [], {cam: [] for cam in obs["images"]}
    info = {"stages": {}, "success": False}
    for a in actions:
        qpos.append(obs["qpos"])
        qvel.append(obs["qvel"])
        for cam, img in obs["images"].items():
            frames[cam].append(img)
        obs, info = env.step(a)
    images = {cam: np.stack(v) for cam, v in frames.items()}
    return DemoEpisode(
        seed=seed,
        qpos=np.asarray(qpos, np.float32),
        qvel=np.asarray(qvel, np.float32),
        action=actions,
        images=images,
        stages=dict(info["stages"]),
        success=bool(info["success"]),
    )
