"""Render one image per camera per task: `python -m sim_envs.gallery [--out DIR] [task ...]`.

Default folder docs/images/; each image is `<task>_<camera>.png` (240x320 by default). The scene is
shown part-way through the task's own scripted demonstration (seed 0, demo_noise 0) at the step `--at`
(a fraction of the episode, default 0.55), so the objects and the arms are in view.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def render_task(task: str, out: Path, render_size: tuple[int, int], at: float) -> list[Path]:
    import imageio.v3 as iio

    import sim_envs
    from sim_envs.demo import jitter_plan, plan_to_actions

    paths = []
    with sim_envs.make_env(task, render_size=render_size, render=True) as env:
        env.reset(0)
        rng = np.random.default_rng([0, 1])
        plan = jitter_plan(env.task.demo_plan(env, env.initial_state, rng, 0.0), rng, 0.0)
        actions = plan_to_actions(env, plan)
        stop = int(np.clip(at, 0.0, 1.0) * (len(actions) - 1))
        for a in actions[:stop]:
            env.control_step(a)  # physics only: no rendering until the frame we keep
        for cam in env.spec.cameras:
            path = out / f"{task}_{cam}.png"
            iio.imwrite(path, env.render(cam), compress_level=9)
            paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> None:
    import sim_envs

    parser = argparse.ArgumentParser(prog="python -m sim_envs.gallery", description=__doc__.splitlines()[0])
    parser.add_argument("tasks", nargs="*", help="tasks to render (default: every task that exists)")
    parser.add_argument("--out", default="docs/images", help="output folder")
    parser.add_argument("--size", nargs=2, type=int, default=[240, 320], metavar=("H", "W"))
    parser.add_argument("--at", type=float, default=0.55, help="fraction of the demo episode to show")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = args.tasks or list(sim_envs.TASKS)
    for task in tasks:
        for p in render_task(task, out, (args.size[0], args.size[1]), args.at):
            print(p)


if __name__ == "__main__":
    main()
