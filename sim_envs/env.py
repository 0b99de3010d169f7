"""`SimEnv`: the one environment class of the suite (physics, 50 Hz joint control, cameras, stages).

    env = SimEnv(task, render_size=(480, 640), cameras=None, policy_hz=50, render=True)
    obs = env.reset(seed)          # {"qpos": (14,), "qvel": (14,), "images": {cam: (H, W, 3) uint8}}
    obs, info = env.step(action)   # info == {"stages": {stage: bool (latched)}, "success": bool}

Action/qpos layout (DESIGN §3): [left 6 arm joints, left gripper, right 6 arm joints, right gripper],
absolute joint targets in radians, grippers normalised to [0, 1] (1 = open). One control step is
`round(1 / (50 * timestep))` physics steps. With `policy_hz` < 50 one `step` spans `50 // policy_hz`
control steps, holding the action or (`interpolate=True`) ramping linearly from the previous one.
Rendering is tuned for speed: no shadows, no reflections, no multisampling unless asked for.
"""

from __future__ import annotations

import atexit
import functools
import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from aloha_spec import ARM_JOINTS, CAMERAS, CONTROL_HZ, NATIVE_IMAGE_SIZE, SIDES, STATE_DIM
from sim_envs.scene import (
    START_ARM_QPOS,
    START_GRIPPER,
    arm_prefix,
    build_spec,
    finger_geoms,
    finger_to_gripper,
    finger_vel_to_gripper,
    gripper_to_finger,
)
from sim_envs.task import Task


def _close_if_alive(ref: weakref.ref) -> None:
    renderer = ref()
    if renderer is not None:
        renderer.close()


@dataclass(frozen=True)
class TaskSpec:
    name: str
    kind: str  # "sync" | "async" | "anchor"
    stages: tuple[str, ...]
    episode_len: int  # control steps at 50 Hz
    cameras: tuple[str, ...]


class SimEnv:
    def __init__(
        self,
        task: Task,
        render_size: tuple[int, int] = NATIVE_IMAGE_SIZE,
        cameras: Sequence[str] | None = None,
        policy_hz: int = CONTROL_HZ,
        render: bool = True,
        interpolate: bool = False,
        shadows: bool = False,
        msaa: int = 0,
        reflections: bool = False,
    ):
        self.task = task
        cams = tuple(CAMERAS if cameras is None else cameras)
        unknown = [c for c in cams if c not in CAMERAS]
        if unknown:
            raise ValueError(f"cameras: unknown {unknown}; known: {', '.join(CAMERAS)}")
        if policy_hz <= 0 or CONTROL_HZ % policy_hz:
            raise ValueError(f"policy_hz: {policy_hz} does not divide the {CONTROL_HZ} Hz control rate")
        self.policy_hz = policy_hz
        self.interpolate = interpolate
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.spec = TaskSpec(task.name, task.kind, tuple(task.stages), task.episode_len, cams)

        mjspec = build_spec(task.mjcf())
        task.edit_spec(mjspec)
        self.model = mjspec.compile()
        self.data = mujoco.MjData(self.model)
        self.substeps = max(1, round(1.0 / (CONTROL_HZ * self.model.opt.timestep)))
        self._qadr = np.array(
            [self._jnt_qadr(f"{arm_prefix(s)}/{j}") for s in SIDES for j in (*ARM_JOINTS, "left_finger")]
        )
        self._dadr = np.array(
            [self._jnt_dadr(f"{arm_prefix(s)}/{j}") for s in SIDES for j in (*ARM_JOINTS, "left_finger")]
        )
        self._grip_idx = np.array([6, 13])
        self._ctrl_idx = np.array([self.model.actuator(f"{s}_{j}").id for s in SIDES for j in ARM_JOINTS])
        self._finger_ctrl = {
            s: (self.model.actuator(f"{s}_left_finger").id, self.model.actuator(f"{s}_right_finger").id)
            for s in SIDES
        }
        self._geom_ids: dict[str, int] = {}
        self.initial_state: dict[str, np.ndarray] = {}
        self.reached: dict[str, bool] = {}
        self.success = False
        self.t = 0
        self._last_action = self.start_action()

        self.renderer: mujoco.Renderer | None = None
        if render and cams:
            h, w = self.render_size
            self.model.vis.global_.offheight = max(h, self.model.vis.global_.offheight)
            self.model.vis.global_.offwidth = max(w, self.model.vis.global_.offwidth)
            self.model.vis.quality.offsamples = int(msaa)
            if shadows:
                self.model.vis.quality.shadowsize = 4096  # ACT's scene value
            self.renderer = mujoco.Renderer(self.model, height=h, width=w)
            # An EGL renderer still open at interpreter exit errors (or segfaults) once mujoco's own exit
            # hook has terminated the display; this hook, registered later, runs before that one.
            self._at_exit = functools.partial(_close_if_alive, weakref.ref(self.renderer))
            atexit.register(self._at_exit)
            flags = self.renderer.scene.flags
            flags[mujoco.mjtRndFlag.mjRND_SHADOW] = bool(shadows)
            flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = bool(reflections)
            self._scene_opt = mujoco.MjvOption()

    # ---- helpers for tasks -------------------------------------------------------------------------
    def _jnt_qadr(self, name: str) -> int:
        return int(self.model.joint(name).qposadr[0])

    def _jnt_dadr(self, name: str) -> int:
        return int(self.model.joint(name).dofadr[0])

    def geom_id(self, name: str) -> int:
        gid = self._geom_ids.get(name)
        if gid is None:
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if gid < 0:
                raise KeyError(f"geom {name!r} not in the {self.spec.name} model")
            self._geom_ids[name] = gid
        return gid

    def _ids(self, geoms: str | int | Iterable[str | int]) -> set[int]:
        if isinstance(geoms, (str, int)):
            geoms = [geoms]
        return {g if isinstance(g, int) else self.geom_id(g) for g in geoms}

    def touching(self, a: str | int | Iterable[str | int], b: str | int | Iterable[str | int]) -> bool:
        """True when any geom in `a` is in contact with any geom in `b` at this instant."""
        ia, ib = self._ids(a), self._ids(b)
        n = self.data.ncon
        if n == 0:
            return False
        g1 = self.data.contact.geom1[:n]
        g2 = self.data.contact.geom2[:n]
        for x, y in zip(g1.tolist(), g2.tolist()):
            if (x in ia and y in ib) or (x in ib and y in ia):
                return True
        return False

    def grips(self, side: str, geoms: str | int | Iterable[str | int]) -> bool:
        """True when both finger pads of `side`'s gripper touch `geoms` (a two-sided hold)."""
        a, b = finger_geoms(side)
        return self.touching(a, geoms) and self.touching(b, geoms)

    def body_pos(self, name: str) -> np.ndarray:
        return self.data.body(name).xpos.copy()

    def body_xmat(self, name: str) -> np.ndarray:
        return self.data.body(name).xmat.reshape(3, 3).copy()

    def site_pos(self, name: str) -> np.ndarray:
        return self.data.site(name).xpos.copy()

    def gripper(self, side: str) -> float:
        """Measured normalised opening of one gripper."""
        return float(finger_to_gripper(self.data.qpos[self._qadr[6 if side == "left" else 13]]))

    # ---- state -------------------------------------------------------------------------------------
    @staticmethod
    def start_action() -> np.ndarray:
        arm = [*START_ARM_QPOS, START_GRIPPER]
        return np.array(arm + arm, dtype=np.float64)

    def qpos14(self) -> np.ndarray:
        q = self.data.qpos[self._qadr].astype(np.float64)
        q[self._grip_idx] = finger_to_gripper(q[self._grip_idx])
        return q

    def qvel14(self) -> np.ndarray:
        v = self.data.qvel[self._dadr].astype(np.float64)
        v[self._grip_idx] = finger_vel_to_gripper(v[self._grip_idx])
        return v

    def apply_action(self, action: np.ndarray) -> None:
        """Write a 14-d action (joint targets, normalised grippers) into the actuators' `data.ctrl`."""
        self.data.ctrl[self._ctrl_idx] = np.concatenate([action[0:6], action[7:13]])
        for i, side in enumerate(SIDES):
            f = float(gripper_to_finger(np.clip(action[6 + 7 * i], 0.0, 1.0)))
            lf, rf = self._finger_ctrl[side]
            self.data.ctrl[lf] = f
            self.data.ctrl[rf] = -f

    def render(self, camera: str) -> np.ndarray:
        if self.renderer is None:
            raise RuntimeError("render: this env was made with render=False (or no cameras)")
        self.renderer.update_scene(self.data, camera=camera, scene_option=self._scene_opt)
        return self.renderer.render()

    def observation(self) -> dict:
        images = {}
        if self.renderer is not None:
            images = {cam: self.render(cam) for cam in self.spec.cameras}
        return {"qpos": self.qpos14(), "qvel": self.qvel14(), "images": images}

    # ---- episode -----------------------------------------------------------------------------------
    def reset(self, seed: int) -> dict:
        """Start an episode whose initial state depends on `seed` alone."""
        mujoco.mj_resetData(self.model, self.data)
        start = self.start_action()
        for side in SIDES:
            p = arm_prefix(side)
            for j, v in zip(ARM_JOINTS, START_ARM_QPOS):
                self.data.qpos[self._jnt_qadr(f"{p}/{j}")] = v
            f = float(gripper_to_finger(START_GRIPPER))
            self.data.qpos[self._jnt_qadr(f"{p}/left_finger")] = f
            self.data.qpos[self._jnt_qadr(f"{p}/right_finger")] = -f
        state = self.task.sample_state(np.random.default_rng(seed))
        for joint, value in state.items():
            j = self.model.joint(joint)
            n = len(np.atleast_1d(value))
            self.data.qpos[int(j.qposadr[0]) : int(j.qposadr[0]) + n] = value
        self.initial_state = {k: np.array(v, dtype=np.float64) for k, v in state.items()}
        self.apply_action(start)
        self._last_action = start
        mujoco.mj_forward(self.model, self.data)
        self.reached = {s: False for s in self.spec.stages}
        self.success = False
        self.t = 0
        self.task.after_reset(self)
        return self.observation()

    def control_step(self, action: np.ndarray) -> None:
        """One 50 Hz control step (physics + stage latching), no observation or rendering."""
        self.apply_action(action)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.task.after_physics(self)
        flags = self.task.stage_flags(self, self.reached)
        for s in self.spec.stages:
            if flags.get(s, False):
                self.reached[s] = True
        self.success = self.success or self.task.success(self.reached, self)

    def step(self, action: np.ndarray) -> tuple[dict, dict]:
        action = np.asarray(action, dtype=np.float64).reshape(-1)
        if action.shape != (STATE_DIM,) or not np.all(np.isfinite(action)):
            raise ValueError(f"step: action must be {STATE_DIM} finite values, got shape {action.shape}")
        n = CONTROL_HZ // self.policy_hz
        prev = self._last_action
        for k in range(n):
            a = prev + (action - prev) * (k + 1) / n if self.interpolate else action
            self.control_step(a)
        self._last_action = action
        self.t += n
        info = {"stages": dict(self.reached), "success": bool(self.success)}
        return self.observation(), info

    def close(self) -> None:
        if self.renderer is not None:
            atexit.unregister(self._at_exit)
            self.renderer.close()
            self.renderer = None

    def __enter__(self) -> SimEnv:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
