"""Hand-built task states for the rigid-task tests (arms placed by IK from the start pose)."""

from __future__ import annotations

import mujoco
import numpy as np

from aloha_spec import ARM_JOINTS
from sim_envs.ik import ArmIK
from sim_envs.scene import START_ARM_QPOS, arm_prefix


def set_joint(env, name: str, value) -> None:
    adr = int(env.model.joint(name).qposadr[0])
    env.data.qpos[adr : adr + len(value)] = value


def place_arm(env, side: str, pos, quat, finger: float) -> None:
    """Put one arm's grasp site at (pos, quat) by IK and its fingers at slide position `finger`."""
    q, err = ArmIK(env.model, side).solve(np.array(START_ARM_QPOS), pos, quat, iters=200)
    assert err < 1e-3
    for name, v in zip(ARM_JOINTS, q):
        set_joint(env, f"{arm_prefix(side)}/{name}", [v])
    set_joint(env, f"{arm_prefix(side)}/left_finger", [finger])
    set_joint(env, f"{arm_prefix(side)}/right_finger", [-finger])


def flags(env, reached) -> dict[str, bool]:
    """Stage flags of the constructed state once contacts are computed."""
    mujoco.mj_forward(env.model, env.data)
    return env.task.stage_flags(env, reached)
