"""Gymnasium wrappers: every task as `gymnasium.make("act_iace/<TaskName>-v0")` (after `import sim_envs`).

    import gymnasium, sim_envs
    env = gymnasium.make("act_iace/TransferCube-v0", render_size=(240, 320))
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

Observation: Dict(qpos Box(14), qvel Box(14), images Dict(cam: Box(0, 255, (H, W, 3), uint8))); with
render=False there is no images key.
Action: Box(14) of absolute joint targets within the joint ranges, grippers in [0, 1].
Reward: the number of stages reached so far (latched), so ACT's transfer_cube/insertion give 0..4.
terminated: overall success; truncated: the task's episode length reached (in 50 Hz control steps).
info: {"stages": {...}, "success": bool}. `reset()` without a seed draws one from the Gymnasium RNG.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from aloha_spec import ARM_JOINTS, CONTROL_HZ, SIDES, STATE_DIM
from sim_envs.scene import arm_prefix
from sim_envs.tasks import TASKS


def gym_id(task: str) -> str:
    return "act_iace/" + "".join(p.capitalize() for p in task.split("_")) + "-v0"


class GymEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_HZ}

    def __init__(self, task: str, render_size=(240, 320), cameras=None, policy_hz: int = CONTROL_HZ,
                 render_mode: str | None = None, **kwargs: Any):  # fmt: skip
        from sim_envs import make_env

        self.sim = make_env(task, render_size=render_size, cameras=cameras, policy_hz=policy_hz, **kwargs)
        self.render_mode = render_mode
        m = self.sim.model
        lo, hi = [], []
        for side in SIDES:
            for j in ARM_JOINTS:
                r = m.joint(f"{arm_prefix(side)}/{j}").range
                lo.append(r[0])
                hi.append(r[1])
            lo.append(0.0)
            hi.append(1.0)
        self.action_space = spaces.Box(np.array(lo, np.float32), np.array(hi, np.float32), dtype=np.float32)
        h, w = self.sim.render_size
        obs_spaces = {
            "qpos": spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float64),
            "qvel": spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float64),
        }
        if self.sim.renderer is not None:  # render=False: no "images" key at all
            cams = {c: spaces.Box(0, 255, (h, w, 3), np.uint8) for c in self.sim.spec.cameras}
            obs_spaces["images"] = spaces.Dict(cams)
        self.observation_space = spaces.Dict(obs_spaces)
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**31 - 1))
        self._steps = 0
        obs = self._obs(self.sim.reset(seed))
        return obs, {"stages": dict(self.sim.reached), "success": False}

    def _obs(self, obs: dict) -> dict:
        if self.sim.renderer is None:
            obs.pop("images", None)
        return obs

    def step(self, action):
        obs, info = self.sim.step(np.asarray(action, dtype=np.float64))
        obs = self._obs(obs)
        self._steps = self.sim.t
        reward = float(sum(info["stages"].values()))
        truncated = self._steps >= self.sim.spec.episode_len
        return obs, reward, bool(info["success"]), bool(truncated), info

    def render(self):
        if self.render_mode == "rgb_array":
            return self.sim.render(self.sim.spec.cameras[0])
        return None

    def close(self):
        self.sim.close()


def register_all() -> None:
    """Register every task of the registry (idempotent)."""
    for task in TASKS:
        tid = gym_id(task)
        if tid not in gym.registry:
            gym.register(id=tid, entry_point="sim_envs.gym_registration:GymEnv", kwargs={"task": task})
