"""Damped-least-squares inverse kinematics for one ViperX arm, on the env's own MuJoCo model.

The IK runs on a scratch `MjData` of the same model, so the joint angles it returns put the arm's grasp
site (sim_envs.scene.grasp_site) exactly where the planner asked in the simulated robot's kinematics.
"""

from __future__ import annotations

import mujoco
import numpy as np

from aloha_spec import ARM_JOINTS
from sim_envs.scene import arm_prefix, grasp_site

DEMO_SMOOTH = 0.1  # joint-step cost used along demonstrator trajectories


class ArmIK:
    """Position + orientation IK of one arm's grasp site over its 6 arm joints.

    `solve(q0, pos, quat)` minimises |e(q)|^2 + smooth^2 |q - q0|^2 by damped Gauss-Newton steps
    (J^T J + (smooth^2 + damping^2) I) dq = J^T e - smooth^2 (q - q0), from q0 (warm start: the previous
    control step's solution), with e = [position error; rot_weight * orientation error (axis-angle)],
    step clipping and joint-limit clipping. The `smooth` term matters only near the wrist singularity
    (forearm_roll and wrist_rotate aligned), where an exact orientation would need a large opposite
    spin of the two joints within one control step: there it trades a little orientation error for a
    smooth joint trajectory; elsewhere its effect on the pose is well under a millimetre. Default 0
    (an exact one-shot solve, e.g. to construct a state); the demonstrator uses DEMO_SMOOTH.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        side: str,
        damping: float = 0.03,
        rot_weight: float = 0.3,
        smooth: float = 0.0,
    ):
        self.model = model
        self.data = mujoco.MjData(model)
        self.site = model.site(grasp_site(side)).id
        joints = [model.joint(f"{arm_prefix(side)}/{j}") for j in ARM_JOINTS]
        self.qadr = np.array([int(j.qposadr[0]) for j in joints])
        self.dadr = np.array([int(j.dofadr[0]) for j in joints])
        self.lo = np.array([j.range[0] for j in joints])
        self.hi = np.array([j.range[1] for j in joints])
        self.damping = damping
        self.rot_weight = rot_weight
        self.smooth = smooth
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grasp-site world position (3,) and quaternion wxyz (4,) for arm joints q (6,)."""
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, self.data.site_xmat[self.site])
        return self.data.site_xpos[self.site].copy(), quat

    def solve(
        self, q0: np.ndarray, pos: np.ndarray, quat: np.ndarray, iters: int = 30, tol: float = 1e-4
    ) -> tuple[np.ndarray, float]:
        """Joint angles (6,) reaching (pos, quat) from q0, and the final weighted pose-error norm."""
        q_prev = np.clip(np.asarray(q0, dtype=np.float64), self.lo, self.hi)
        q = q_prev.copy()
        target_quat = np.asarray(quat, dtype=np.float64)
        err = np.zeros(6)
        cur = np.zeros(4)
        for _ in range(iters):
            self.data.qpos[self.qadr] = q
            mujoco.mj_kinematics(self.model, self.data)
            mujoco.mj_comPos(self.model, self.data)
            err[:3] = pos - self.data.site_xpos[self.site]
            mujoco.mju_mat2Quat(cur, self.data.site_xmat[self.site])
            mujoco.mju_subQuat(err[3:], target_quat, cur)  # axis-angle taking cur to target, world frame
            err[3:] = self.data.site_xmat[self.site].reshape(3, 3) @ err[3:] * self.rot_weight
            mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site)
            jac = np.vstack([self._jp[:, self.dadr], self.rot_weight * self._jr[:, self.dadr]])
            grad = jac.T @ err - self.smooth**2 * (q - q_prev)
            if np.linalg.norm(err) < tol or np.linalg.norm(grad) < 1e-8:
                break
            hess = jac.T @ jac + (self.smooth**2 + self.damping**2) * np.eye(6)
            dq = np.linalg.solve(hess, grad)
            step = np.abs(dq).max()
            if step > 0.2:
                dq *= 0.2 / step
            q = np.clip(q + dq, self.lo, self.hi)
        return q, float(np.linalg.norm(err))
