"""Task base class: what one task of the suite is, and exactly what a new task overrides.

A task is a small class; `SimEnv` (sim_envs/env.py) owns physics, control, cameras and observations.
A task subclass sets five class attributes and overrides three methods (plus, optionally, four hooks):

    class LiftBoard(Task):
        name = "lift_board"                  # registry key, asset file name, config name
        kind = "sync"                        # "sync" | "async" | "anchor"
        stages = ("grasp", "lift")           # ordered; the last is success unless `success` says otherwise
        episode_len = 400                    # control steps at 50 Hz
        asset = "lift_board.xml"             # sim_envs/assets/ MJCF (default f"{name}.xml"); or mjcf()

        def sample_state(self, rng):         # initial state from rng = np.random.default_rng(seed) ONLY
            return {"board_joint": np.array([x, y, z, qw, qx, qy, qz])}   # joint name -> its qpos values

        def stage_flags(self, env, reached):  # instantaneous conditions; env latches them
            return {"grasp": env.touching(LEFT_FINGERS, "board") and ..., "lift": ...}

        def demo_plan(self, env, state, rng, noise):   # scripted demonstrator, see sim_envs/demo.py
            return Plan(left=[Waypoint(t=0.0, pos=..., quat=..., gripper=1.0), ...], right=[...])

* `sample_state(rng)` returns `{joint_name: qpos}`; `SimEnv.reset` writes each into `data.qpos` (a free
  joint takes `[x, y, z, qw, qx, qy, qz]`, a hinge/slide one value) on top of the arms' start pose.
  Draw every random number from `rng`, in a fixed order; keep no state on `self`.
* `stage_flags(env, reached)` returns `{stage: bool}` for THIS control step, read from `env.data` with the
  helpers `env.touching(a, b)` (contact between geom name(s) a and b), `env.geom_id(name)`,
  `env.body_pos(name)`, `env.body_xmat(name)`, `env.gripper(side)`. `reached` is the latched record so far,
  so an ordered stage can require an earlier one (`reached["grasp"] and ...`). The env latches: once a
  stage is True it stays True for the episode. Missing keys count as False.
* `success(reached, env)`: overall success, by default `reached[stages[-1]]`.
* `demo_plan(env, state, rng, noise)`: a `sim_envs.demo.Plan`, i.e. per arm a list of end-effector
  `Waypoint(t, pos, quat, gripper)` in seconds / world metres / wxyz quaternion of the gripper frame /
  normalised gripper (1 open). `state` is what `sample_state` returned, `env` is reset to it (read object
  poses there if you like). `noise` is the `demo_noise` level (0 = deterministic): the machinery in
  `sim_envs.demo` already jitters waypoint times (one shared warp, so the arms stay in sync) and
  positions (scaled by each waypoint's `jitter`, 0 for a precise one); use `rng` for any task-specific
  variation. The plan is turned into a 50 Hz joint trajectory by damped-least-squares IK on the same
  model (sim_envs/ik.py) and executed through `env.step`, so recorded actions are what a policy sends.
  `sim_envs.demo` has orientation helpers (`down_quat(yaw)`, `quat_from_axes`).
* Optional hooks: `mjcf()` returns the task's MJCF text (default: reads `assets/<asset>`), merged into
  the scene by sim_envs/scene.py; `edit_spec(spec)` edits the composed `mujoco.MjSpec` before compiling;
  `after_reset(env)` runs at the end of `reset` (after the state is written and `mj_forward`, before the
  first observation); `after_physics(env)` runs after each 50 Hz control step's physics, before
  `stage_flags` (e.g. a grasp aid that toggles `env.data.eq_active`). Keep hook state in `env.data`.

Tasks hold no mutable state; one instance may serve many episodes.
"""

from __future__ import annotations

import importlib.resources
from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

if TYPE_CHECKING:
    from sim_envs.demo import Plan
    from sim_envs.env import SimEnv


class Task:
    name: ClassVar[str] = ""
    kind: ClassVar[str] = "anchor"
    stages: ClassVar[tuple[str, ...]] = ()
    episode_len: ClassVar[int] = 400
    asset: ClassVar[str | None] = None

    def mjcf(self) -> str | None:
        """The task's own MJCF document (a `<mujoco>` root), merged into the scene."""
        fname = self.asset or f"{self.name}.xml"
        path = importlib.resources.files("sim_envs") / "assets" / fname
        if not path.is_file():
            raise FileNotFoundError(f"sim_envs/assets/{fname}: task {self.name!r} asset file not found")
        return path.read_text()

    def edit_spec(self, spec: mujoco.MjSpec) -> None:
        """Optional: edit the composed scene spec before it is compiled."""

    def after_reset(self, env: SimEnv) -> None:
        """Optional: runs at the end of `SimEnv.reset`, before the first observation."""

    def after_physics(self, env: SimEnv) -> None:
        """Optional: runs after each control step's physics, before `stage_flags`."""

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        raise NotImplementedError(f"{type(self).__name__}.sample_state")

    def stage_flags(self, env: SimEnv, reached: Mapping[str, bool]) -> dict[str, bool]:
        raise NotImplementedError(f"{type(self).__name__}.stage_flags")

    def success(self, reached: Mapping[str, bool], env: SimEnv) -> bool:
        return bool(reached.get(self.stages[-1], False))

    def demo_plan(
        self, env: SimEnv, state: dict[str, np.ndarray], rng: np.random.Generator, noise: float
    ) -> Plan:
        raise NotImplementedError(f"{type(self).__name__}.demo_plan")
