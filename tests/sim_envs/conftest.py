"""Fixtures for the sim_envs tests: constructed states (arm placed by IK, fingers at a given opening)."""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from aloha_spec import ARM_JOINTS
from sim_envs.ik import ArmIK
from sim_envs.scene import arm_prefix


def _place_arm(env, side: str, pos, quat, finger: float) -> None:
    """Set one arm's joints so its grasp site is at (pos, quat), left finger slide at `finger` metres."""
    ik = ArmIK(env.model, side)
    ik.data.qpos[:] = env.data.qpos
    p = arm_prefix(side)
    q0 = np.array([env.data.qpos[env.model.joint(f"{p}/{j}").qposadr[0]] for j in ARM_JOINTS])
    q, err = ik.solve(q0, np.asarray(pos, float), np.asarray(quat, float), iters=200)
    assert err < 1e-3, f"IK did not converge ({err})"
    for j, v in zip(ARM_JOINTS, q):
        env.data.qpos[env.model.joint(f"{p}/{j}").qposadr[0]] = v
    env.data.qpos[env.model.joint(f"{p}/left_finger").qposadr[0]] = finger
    env.data.qpos[env.model.joint(f"{p}/right_finger").qposadr[0]] = -finger


def _set_free(env, joint: str, pos, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    adr = env.model.joint(joint).qposadr[0]
    env.data.qpos[adr : adr + 7] = [*pos, *quat]


def _flags_now(env) -> dict[str, bool]:
    """Stage flags of the current (constructed) state once contacts are computed."""
    mujoco.mj_forward(env.model, env.data)
    return env.task.stage_flags(env, {s: True for s in env.spec.stages})


@pytest.fixture
def sim_helpers() -> SimpleNamespace:
    return SimpleNamespace(place_arm=_place_arm, set_free=_set_free, flags_now=_flags_now)
