"""Damped-least-squares inverse kinematics for one ViperX arm, on the env's own MuJoCo model.

The IK runs on a scratch `MjData` of the same model, so the joint angles it returns put the arm's grasp
site (sim_envs.scene.grasp_site) exactly where the planner asked in the simulated robot's kinematics.
"""

from __future__ import annotations

import mujoco
import numpy as np

from sim_envs.scene import ARM_JOINTS, arm_prefix, grasp_site


class ArmIK:
    """Position + orientation IK of one arm's grasp site over its 6 arm joints.

    `solve(q0, pos, quat)` iterates dq = J^T (J J^T + lambda^2 I)^-1 e from q0 (warm start: the previous
    control step's solution), with e = [position error; rot_weight * orientation error (axis-angle)],
    step clipping and joint-limit clipping.
    """

    def __init__(self, model: mujoco.MjModel, side: str, damping: float = 0.03, rot_weight: float = 0.3):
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
        """Joint angles (6,) reaching (pos, quat) from q0, and the final weighted error norm."""
        q = np.clip(np.asarray(q0, dtype=np.float64).copy(), self.lo, self.hi)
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
            if np.linalg.norm(err) < tol:
                break
            mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, self.site)
            jac = np.vstack([self._jp[:, self.dadr], self.rot_weight * self._jr[:, self.dadr]])
            lam2 = self.damping**2
            dq = jac.T @ np.linalg.solve(jac @ jac.T + lam2 * np.eye(6), err)
            step = np.abs(dq).max()
            if step > 0.2:
                dq *= 0.2 / step
            q = np.clip(q + dq, self.lo, self.hi)
        return q, float(np.linalg.norm(err))
