"""Roll a trained policy out in its task's sim env and write ``eval/eval_results.json``.

Everything comes from the checkpoint (`checkpoints.load_target`): the task, cameras and rate, and how
frames are made. The env renders at the training frames' source size and each frame goes through the
policy's `ObservationSpec.make_frame` (JPEG round trip, area resize), so the policy sees frames made
like its training frames. One episode per env seed (``seed_start`` up, skipping any seed the training
demos were recorded with), at the training rate, in worker processes that each load the policy and
build their own env. Finished episodes are appended to ``eval/episodes.jsonl`` as they arrive, so an
interrupted evaluation resumes where it stopped.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import queue
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from act_iace.atomic import atomic_write_json, remove_stale_temporaries
from act_iace.data.aloha import EVAL_SEED_START
from act_iace.data.observation import ObservationSpec
from act_iace.evaluation.checkpoints import WEIGHTS, EvalTarget, checkpoint_dir, load_target
from act_iace.evaluation.latency import summarize_ms
from act_iace.evaluation.video import tile_frames, write_mp4
from act_iace.kill_points import kill_point
from act_iace.policy import Execution, check_execution
from act_iace.user_errors import UserError


@dataclass
class EvalSettings:
    """How to evaluate; the fields of ``conf/eval/*.yaml`` (`schema/eval`: these defaults are ``default``).

    `mode`, `k` and `chunk_steps` are an `Execution`'s fields (`execution`), flat as eval.py's keys and
    as every eval_results.json's "settings" record them. A profile that ensembles inherits the default's
    `chunk_steps`: ensembling ignores it (it is still checked)."""

    episodes: int = 25
    mode: str = "chunk"
    k: float = 0.01
    chunk_steps: int | None = 25
    workers: int = 2
    threads: int = 1
    videos: int = 2
    checkpoint: str = "best"  # best | last | top (of run_dir), or a checkpoint directory
    weights: str = "raw"  # raw | ema: the checkpoint's own weights, or their EMA (<checkpoint>/ema/)
    seed_start: int = EVAL_SEED_START
    device: str = "cpu"
    max_steps: int | None = None  # cap on policy steps per episode (tests, demos); None = the task's length
    fresh: bool = False  # discard episodes.jsonl of an earlier evaluation instead of resuming it

    def __post_init__(self) -> None:
        for key in ("episodes", "workers", "threads"):
            v = getattr(self, key)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"eval.{key}: must be a positive integer, got {v!r}")
        try:
            self.execution  # noqa: B018 (validates mode, k and chunk_steps)
            if self.mode != "chunk":
                Execution("chunk", self.k, self.chunk_steps)  # the ignored chunk_steps is a valid one too
        except UserError as e:
            raise UserError(f"eval.{e}") from None
        if self.weights not in WEIGHTS:
            raise ValueError(f"eval.weights: unknown {self.weights!r}; known: {', '.join(WEIGHTS)}")
        v = self.max_steps
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ValueError(f"eval.max_steps: must be null or a positive integer, got {v!r}")
        if self.videos < 0 or self.seed_start < 0:
            raise ValueError("eval.videos and eval.seed_start: must be >= 0")

    @property
    def execution(self) -> Execution:
        """The execution these settings run (an ensemble without the `chunk_steps` it ignores)."""
        return Execution(self.mode, self.k, self.chunk_steps if self.mode == "chunk" else None)

    def fingerprint(self) -> dict[str, Any]:
        """What makes two episode records comparable (resume only mixes equal fingerprints)."""
        keys = ("checkpoint", "mode", "k", "chunk_steps", "max_steps", "seed_start")
        # weights only when averaged: the records of evaluations older than that key stay resumable
        keys += ("weights",) if self.weights != "raw" else ()
        return {k: getattr(self, k) for k in keys}


def eval_seeds(settings: EvalSettings, train_seeds: set[int]) -> list[int]:
    """``settings.episodes`` env seeds from ``seed_start`` up, skipping the demos' seeds."""
    seeds, s = [], settings.seed_start
    while len(seeds) < settings.episodes:
        if s not in train_seeds:
            seeds.append(s)
        s += 1
    return seeds


def policy_frames(obs: dict[str, Any], spec: ObservationSpec) -> np.ndarray:
    """An env observation's images -> ``(N, H, W, 3) uint8`` in `spec`'s camera order, made by `spec`."""
    missing = [c for c in spec.cameras if c not in obs["images"]]
    if missing:
        raise KeyError(f"env observation: images: cameras {missing} missing; got {sorted(obs['images'])}")
    return np.stack([spec.make_frame(obs["images"][c]) for c in spec.cameras])


def make_env(spec: ObservationSpec) -> Any:
    """The sim env of `spec`'s task, rendering at the training frames' source size, at the policy rate."""
    import sim_envs

    return sim_envs.make_env(
        spec.task, render_size=spec.render_size, cameras=spec.cameras, policy_hz=spec.policy_hz
    )


def _obs_batch(images: np.ndarray, qpos: np.ndarray) -> dict[str, Any]:
    import torch

    return {
        "qpos": torch.as_tensor(np.asarray(qpos, dtype=np.float32))[None],
        "images": torch.from_numpy(np.ascontiguousarray(images.transpose(0, 3, 1, 2)))[None],
    }


def run_episode(
    policy: Any, env: Any, seed: int, spec: ObservationSpec, settings: EvalSettings, video: Path | None
) -> dict[str, Any]:
    """One rollout; returns the per-episode record (stages, success, steps, per-step latency)."""
    import torch

    t_start = time.perf_counter()
    policy.reset()
    obs = env.reset(seed)
    n_steps = env.spec.episode_len // spec.stride
    if settings.max_steps is not None:
        n_steps = min(n_steps, settings.max_steps)
    frames: list[np.ndarray] = []
    latency: list[float] = []
    info: dict[str, Any] = {"stages": {s: False for s in env.spec.stages}, "success": False}
    steps = 0
    for _ in range(n_steps):
        images = policy_frames(obs, spec)
        if video is not None:
            frames.append(tile_frames(list(images)))
        t0 = time.perf_counter()
        with torch.inference_mode():
            action = policy.select_action(_obs_batch(images, obs["qpos"]))
        action = np.asarray(torch.as_tensor(action).reshape(-1).cpu(), dtype=np.float64)
        latency.append((time.perf_counter() - t0) * 1e3)
        obs, info = env.step(action)
        steps += 1
        if info["success"]:  # stages are latched: nothing can change after success
            break
    if video is not None:
        frames.append(tile_frames(list(policy_frames(obs, spec))))
        write_mp4(video, frames, fps=spec.policy_hz)
    return {
        "seed": seed,
        "stages": {k: bool(v) for k, v in info["stages"].items()},
        "success": bool(info["success"]),
        "steps": steps,
        "latency_ms": [round(x, 3) for x in latency],
        "wall_s": round(time.perf_counter() - t_start, 3),
        "video": None if video is None else str(video.relative_to(video.parent.parent)),
        "settings": settings.fingerprint(),
    }


def load_policy(checkpoint_dir: Path, settings: EvalSettings) -> Any:
    """The checkpoint's policy with this evaluation's execution mode, in eval mode on its device (a
    `chunk_steps` longer than its chunk: UserError)."""
    from act_iace.policy import Policy

    return Policy.load(checkpoint_dir, map_location=settings.device, execution=settings.execution).eval()


def _open_episode_runner(target: EvalTarget, settings: EvalSettings) -> tuple[Any, Any]:
    import torch

    torch.set_num_threads(settings.threads)
    return load_policy(target.checkpoint_dir, settings), make_env(target.observation)


def _close(env: Any) -> None:
    close = getattr(env, "close", None)
    if close is not None:
        close()


def _worker(target: EvalTarget, settings: EvalSettings, jobs: Any, results: Any) -> None:
    from sim_envs.workers import die_with_parent

    die_with_parent()  # a killed eval.py leaves no worker blocked on its queue
    try:
        policy, env = _open_episode_runner(target, settings)
        try:
            while True:
                job = jobs.get()
                if job is None:
                    break
                seed, video = job
                results.put(("ok", run_episode(policy, env, seed, target.observation, settings, video)))
        finally:
            _close(env)
    except BaseException as e:  # report to the parent instead of dying silently
        results.put(("error", f"{type(e).__name__}: {e}\n{traceback.format_exc()}"))


def _read_episodes(path: Path, settings: EvalSettings) -> dict[int, dict[str, Any]]:
    done: dict[int, dict[str, Any]] = {}
    if not path.is_file():
        return done
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:  # a line cut by a kill: that episode is simply redone
            continue
        if rec.get("settings") != settings.fingerprint():
            raise ValueError(
                f"{path}: line {i}: settings {rec.get('settings')} differ from {settings.fingerprint()}; "
                "pass fresh=true to discard the old episodes"
            )
        done[int(rec["seed"])] = rec
    return done


def _append(path: Path, rec: dict[str, Any]) -> None:
    kill_point("eval_episode")
    with open(path, "a") as f:
        f.write(json.dumps(rec) + "\n")
        f.flush()
        os.fsync(f.fileno())


def evaluate(run_dir: str | Path | None, settings: EvalSettings, log: Any = print) -> dict[str, Any]:
    """Evaluate `settings.checkpoint` (a name in `run_dir`, or a directory); returns (and writes) the
    ``eval_results.json`` document, into ``<run_dir>/eval/`` or, without a run, ``<checkpoint>/eval/``."""
    # fail now, not in a worker, and before anything is written
    target = load_target(checkpoint_dir(run_dir, settings.checkpoint, settings.weights))
    check_execution(target.checkpoint_dir, settings.execution)
    spec = target.observation
    out = (target.checkpoint_dir if run_dir is None else Path(run_dir)) / "eval"
    out.mkdir(exist_ok=True)
    remove_stale_temporaries(out)  # left by a killed evaluation
    remove_stale_temporaries(out / "videos")
    episodes_file = out / "episodes.jsonl"
    if settings.fresh and episodes_file.exists():
        episodes_file.unlink()
    seeds = eval_seeds(settings, target.demo_seeds or set())
    done = _read_episodes(episodes_file, settings)
    todo = [(i, s) for i, s in enumerate(seeds) if s not in done]
    log(f"eval {target.checkpoint_dir}: {len(seeds)} episodes ({len(seeds) - len(todo)} already done), "
        f"{settings.workers} worker(s), {spec.policy_hz} Hz, {settings.mode}")  # fmt: skip
    jobs = [
        (s, out / "videos" / f"episode_{i:03d}_seed{s}.mp4" if i < settings.videos else None) for i, s in todo
    ]
    t0 = time.perf_counter()

    def record(rec: dict[str, Any]) -> None:
        _append(episodes_file, rec)
        done[rec["seed"]] = rec
        log(f"  seed {rec['seed']}: success={rec['success']} stages={rec['stages']} steps={rec['steps']}")

    if jobs and settings.workers == 1:
        policy, env = _open_episode_runner(target, settings)
        try:
            for seed, video in jobs:
                record(run_episode(policy, env, seed, spec, settings, video))
        finally:
            _close(env)
    elif jobs:
        load_policy(target.checkpoint_dir, settings)  # a bad checkpoint fails here, in one line
        _run_parallel(target, settings, jobs, record)
    wall = time.perf_counter() - t0
    results = summarize(target, settings, seeds, done)
    results["wall_s"] = round(wall, 2)
    results["episodes_per_min"] = round(60 * len(jobs) / wall, 3) if jobs and wall > 0 else None
    atomic_write_json(out / "eval_results.json", results, indent=1)
    return results


def success_rate(checkpoint: str | Path, settings: EvalSettings) -> tuple[int, int]:
    """(successes, episodes) of the policy checkpoint directory `checkpoint` over `settings.episodes`
    seeds from `settings.seed_start`, skipping the demos' seeds.

    Always in `settings.workers` spawned processes, so the caller's RNG streams, torch threads and GL
    state are untouched (a training run calls this between steps). Writes nothing: no episode records,
    no videos; the caller keeps the score.
    """
    target = load_target(checkpoint)
    check_execution(target.checkpoint_dir, settings.execution)  # here in one line, not in a worker
    seeds = eval_seeds(settings, target.demo_seeds or set())
    recs: dict[int, dict[str, Any]] = {}
    jobs = [(s, None) for s in seeds]
    _run_parallel(target, settings, jobs, lambda r: recs.update({r["seed"]: r}))
    return sum(bool(r["success"]) for r in recs.values()), len(recs)


def _run_parallel(target: EvalTarget, settings: EvalSettings, jobs: list, on_result: Any) -> None:
    """Run `jobs` ((seed, video path | None)) in spawned workers; `on_result(record)` as each finishes."""
    ctx = mp.get_context("spawn")  # fork after torch/EGL initialisation is unsafe
    job_q, res_q = ctx.Queue(), ctx.Queue()
    for j in jobs:
        job_q.put(j)
    n = min(settings.workers, len(jobs))
    for _ in range(n):
        job_q.put(None)
    args = (target, settings, job_q, res_q)
    procs = [ctx.Process(target=_worker, args=args, daemon=True) for _ in range(n)]
    for p in procs:
        p.start()
    try:
        remaining = len(jobs)
        while remaining:
            try:
                kind, payload = res_q.get(timeout=5.0)
            except queue.Empty:
                if not any(p.is_alive() for p in procs):
                    raise RuntimeError("eval: all worker processes exited before finishing") from None
                continue
            if kind == "error":
                raise RuntimeError(f"eval worker failed: {payload}")
            on_result(payload)
            remaining -= 1
    finally:
        for p in procs:
            p.join(timeout=10)
            if p.is_alive():
                p.terminate()


def summarize(target: EvalTarget, settings: EvalSettings, seeds: list[int], done: dict[int, dict[str, Any]],
              ) -> dict[str, Any]:  # fmt: skip
    """The ``eval_results.json`` document over ``seeds`` (all of which must be in ``done``)."""
    from sim_envs import get_task_class  # the task's kind and stages are the sim task's

    task = get_task_class(target.observation.task)
    recs = [done[s] for s in seeds]
    stages = list(recs[0]["stages"]) if recs else list(task.stages)
    latencies = [x for r in recs for x in r["latency_ms"]]
    return {
        "model": target.model,
        "task": task.name,
        "kind": task.kind,
        "seed": target.train_seed,
        "checkpoint": settings.checkpoint,
        "weights": settings.weights,  # raw | ema (the grid keeps ema results apart: eval_results_<tag>_ema)
        "episodes": len(recs),
        "stages": stages,
        "stage_successes": {st: sum(bool(r["stages"][st]) for r in recs) for st in stages},
        "successes": sum(bool(r["success"]) for r in recs),
        "eval_seeds": seeds,
        # aligned with eval_seeds: what paired comparisons between policies on the same seeds read
        "per_episode_success": [int(bool(r["success"])) for r in recs],
        "per_episode_stages": [sum(bool(r["stages"][st]) for st in stages) for r in recs],
        "train_seeds_checked": target.demo_seeds is not None,
        "execution": settings.execution.to_dict(),
        "policy_hz": target.observation.policy_hz,
        "observation": target.observation.to_dict(),
        "latency_ms": summarize_ms(latencies),
        "videos": [r["video"] for r in recs if r.get("video")],
        "settings": asdict(settings),
    }
