"""`python -m act_iace.bench sim [--task T] [--episode-len N] [--episodes N] [--workers N]`: sim throughput.

Prints one JSON object:
  physics_steps_per_s          mj_step calls per second on the task's model during its scripted demo
  env_steps_per_s              SimEnv.step (50 Hz control step + 4 cameras rendered), at 480x640 and 240x320
  frames_per_s_per_camera      one camera rendered alone at 480x640, fast settings (shadows/MSAA off)
  recording                    episodes/min of `record_episodes` with `workers` processes, fast settings,
                               4 cameras at 480x640, JPEG compressed, versus a serial loop with MuJoCo's
                               default-like settings (shadows on with a 4096 shadow map, 4x MSAA,
                               reflections on, uncompressed frames, like ACT's recorder), same cameras,
                               task and episode length, in the same run; `speedup` is their ratio.
Recording uses a short episode (`--episode-len`, default 50 control steps instead of the task's 400) so
the default run takes a few minutes on 2 CPU cores; episodes/min scale ~linearly with length. Numbers
depend on the machine (Mesa llvmpipe on CPU, NVIDIA EGL on GPU) and on other load: never assert on them.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time


def _physics_steps_per_s(task: str, steps: int) -> float:
    import mujoco
    import numpy as np

    import sim_envs
    from sim_envs.demo import plan_to_actions

    env = sim_envs.make_env(task, render=False)
    env.reset(0)
    actions = plan_to_actions(env, env.task.demo_plan(env, env.initial_state, np.random.default_rng(0), 0.0))
    t0 = time.perf_counter()
    n = 0
    while n < steps:
        env.apply_action(actions[(n // env.substeps) % len(actions)])
        mujoco.mj_step(env.model, env.data)
        n += 1
    return steps / (time.perf_counter() - t0)


def _env_steps_per_s(task: str, size: tuple[int, int], steps: int) -> float:
    import sim_envs

    with sim_envs.make_env(task, render_size=size) as env:
        obs = env.reset(0)
        env.step(obs["qpos"])  # warm-up (first frame allocates GL buffers)
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(obs["qpos"])
        return steps / (time.perf_counter() - t0)


def _frames_per_s(task: str, size: tuple[int, int], frames: int) -> dict[str, float]:
    import sim_envs

    out = {}
    with sim_envs.make_env(task, render_size=size) as env:
        env.reset(0)
        for cam in env.spec.cameras:
            env.render(cam)
            t0 = time.perf_counter()
            for _ in range(frames):
                env.render(cam)
            out[cam] = round(frames / (time.perf_counter() - t0), 2)
    return out


def _record_rate(task: str, episodes: int, episode_len: int, workers: int, default_settings: bool) -> dict:
    from act_iace.recording import RecordConfig, record_episodes

    render = {"shadows": True, "msaa": 4, "reflections": True} if default_settings else {}
    with tempfile.TemporaryDirectory() as tmp:
        cfg = RecordConfig(task=task, num_episodes=episodes, out_dir=tmp, render_size=(480, 640),
                           compress=not default_settings, workers=workers, episode_len=episode_len,
                           max_retries=0, render_kwargs=render)  # fmt: skip
        t0 = time.perf_counter()
        record_episodes(cfg, progress=False)
        sec = time.perf_counter() - t0
    return {"episodes": episodes, "workers": workers, "seconds": round(sec, 2),
            "episodes_per_min": round(60 * episodes / sec, 3)}  # fmt: skip


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m act_iace.bench sim")
    parser.add_argument("--task", default="transfer_cube")
    parser.add_argument("--episode-len", type=int, default=50, help="control steps per recorded episode")
    parser.add_argument("--episodes", type=int, default=4, help="episodes recorded by the parallel recorder")
    parser.add_argument("--baseline-episodes", type=int, default=2, help="episodes of the serial baseline")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--physics-steps", type=int, default=5000)
    parser.add_argument("--env-steps", type=int, default=20)
    parser.add_argument("--frames", type=int, default=20)
    args = parser.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import sim_envs  # noqa: F401  (sets MUJOCO_GL before mujoco renders)

    fast = _record_rate(args.task, args.episodes, args.episode_len, args.workers, default_settings=False)
    base = _record_rate(args.task, args.baseline_episodes, args.episode_len, 1, default_settings=True)
    result = {
        "benchmark": "sim",
        "task": args.task,
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
        "physics_steps_per_s": round(_physics_steps_per_s(args.task, args.physics_steps), 1),
        "env_steps_per_s": {
            "4cam_480x640": round(_env_steps_per_s(args.task, (480, 640), args.env_steps), 2),
            "4cam_240x320": round(_env_steps_per_s(args.task, (240, 320), args.env_steps), 2),
        },
        "frames_per_s_per_camera_480x640": _frames_per_s(args.task, (480, 640), args.frames),
        "recording": {
            "episode_len": args.episode_len,
            "cameras": 4,
            "render_size": [480, 640],
            "fast_parallel": fast,
            "serial_default_settings": base,
            "speedup": round(fast["episodes_per_min"] / base["episodes_per_min"], 2),
        },
        "cpu_count": os.cpu_count(),
        "load_avg_1min": round(os.getloadavg()[0], 2),
    }
    print(json.dumps(result))
