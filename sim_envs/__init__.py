"""MuJoCo bimanual ViperX 300s task suite: scene, tasks, scripted demonstrators.

Stands on its own: it imports nothing of `act_iace` and takes the ALOHA facts (control rate, cameras,
state layout, native frame size) from `aloha_spec`. record.py's recorder, which writes what the
demonstrators do as dataset episodes, is `act_iace.recording`, above both.

import sim_envs
env = sim_envs.make_env("transfer_cube", render_size=(240, 320))
obs = env.reset(seed=0)
obs, info = env.step(obs["qpos"])
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless by default; set MUJOCO_GL=osmesa to override
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])

from collections.abc import Sequence  # noqa: E402

from aloha_spec import CONTROL_HZ, NATIVE_IMAGE_SIZE  # noqa: E402
from sim_envs.env import SimEnv, TaskSpec  # noqa: E402
from sim_envs.task import Task  # noqa: E402
from sim_envs.tasks import TASKS, available_tasks, get_task_class  # noqa: E402


def make_env(
    task: str,
    render_size: tuple[int, int] | Sequence[int] = NATIVE_IMAGE_SIZE,
    cameras: Sequence[str] | None = None,
    policy_hz: int = CONTROL_HZ,
    render: bool = True,
    **kwargs,
) -> SimEnv:
    """Build the env for a registered task. kwargs: interpolate, shadows, msaa, reflections."""
    return SimEnv(
        get_task_class(task)(),
        render_size=tuple(render_size),
        cameras=cameras,
        policy_hz=policy_hz,
        render=render,
        **kwargs,
    )


def _register_gymnasium() -> None:
    from sim_envs.gym_registration import register_all

    register_all()


_register_gymnasium()

__all__ = ["TASKS", "SimEnv", "Task", "TaskSpec", "available_tasks", "get_task_class", "make_env"]
