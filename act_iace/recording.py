"""Record scripted demonstrations as 50 Hz ALOHA HDF5 episodes, in parallel, atomically, resumably.

    summary = record_episodes(RecordConfig(task="transfer_cube", num_episodes=50, out_dir="data/tc"))

The bridge from the simulator to the dataset, so it sits above both: it runs `sim_envs`' scripted
demonstrators and writes what they did with `act_iace.data`; `sim_envs` itself imports nothing of
`act_iace`. `render_size` is the (H, W) the frames are rendered and stored at; the size a policy trains at
is the task's `image_size` (the training cache resizes to it).

* Episode i is `episode_<i>.hdf5`, written by `act_iace.data.episode.write_episode` (atomic: `.tmp` then
  `os.replace`), with attrs fps, task, seed, success, stages, demo_noise, attempts.
* Failed demonstrations: episode i first uses seed `seed_start + i`; if its demo fails the success check it
  retries with seeds `seed_start + i + k * num_episodes` (k = 1 .. max_retries), then, if all fail, keeps
  the last attempt with `success=False`. Seeds stay below 100000 (the evaluation seeds).
* Resumable: an existing `episode_<i>.hdf5` that opens and has the expected keys and length is kept; a
  stale `.tmp` is removed; only the missing episodes are recorded.
* One recorder per directory: an exclusive `flock` on `<out_dir>/.lock` (`act_iace.dir_lock`), taken before
  anything is touched; a second recorder there is refused with one line (exit 2 from `record.py`).
* Workers: `workers` processes (multiprocessing "spawn"), each building its own env and renderer; the
  parent shows a tqdm bar and returns (and writes `record_summary.json`) with the success rate.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from queue import Empty

import h5py
import numpy as np

from act_iace.data.aloha import EVAL_SEED_START
from act_iace.data.episode import write_episode
from act_iace.dir_lock import DirLock
from aloha_spec import CAMERAS, CONTROL_HZ, NATIVE_IMAGE_SIZE, STATE_DIM


@dataclass
class RecordConfig:
    task: str
    num_episodes: int = 50
    out_dir: str = "data/sim"
    render_size: tuple[int, int] = NATIVE_IMAGE_SIZE  # (H, W) the frames are rendered and recorded at
    cameras: list[str] | None = None
    compress: bool = True
    jpeg_quality: int = 90
    workers: int = 2
    seed_start: int = 0
    demo_noise: float = 0.5
    max_retries: int = 3
    episode_len: int | None = None  # default: the task's
    render_kwargs: dict = field(default_factory=dict)  # shadows / msaa / reflections for SimEnv

    def __post_init__(self) -> None:
        if self.num_episodes < 0:
            raise ValueError(f"num_episodes: must be >= 0, got {self.num_episodes}")
        if self.workers < 1:
            raise ValueError(f"workers: must be >= 1, got {self.workers}")
        if self.demo_noise < 0:
            raise ValueError(f"demo_noise: must be >= 0, got {self.demo_noise}")
        self.render_size = (int(self.render_size[0]), int(self.render_size[1]))
        last = self.seed_start + self.num_episodes * (self.max_retries + 1)
        if last > EVAL_SEED_START:
            raise ValueError(f"seed_start/num_episodes: seeds would reach {last}, into the evaluation seeds")


def register_record_schema() -> None:
    """Store `record_schema` in Hydra's ConfigStore: RecordConfig's fields with their defaults, which
    conf/record.yaml extends, so that it holds only what differs and `record.py --cfg job` shows every key.
    A plain mapping, not a typed schema: RecordConfig checks the values (and a typed field would resolve
    record.yaml's `${task...}` interpolations before the task is merged). `task` there is the task group's
    node (record.py passes its name on); `render_kwargs` is for Python callers (act_iace.bench.sim).
    Idempotent."""
    from hydra.core.config_store import ConfigStore

    node = {}
    for f in fields(RecordConfig):
        if f.name not in ("task", "render_kwargs"):
            value = f.default_factory() if f.default is MISSING else f.default
            node[f.name] = list(value) if isinstance(value, tuple) else value
    ConfigStore.instance().store(name="record_schema", node=node)


def episode_path(out_dir: str | Path, i: int) -> Path:
    return Path(out_dir) / f"episode_{i}.hdf5"


def is_valid_episode(path: Path, length: int, cameras: list[str]) -> bool:
    """Cheap structural check of a finished file (writes are atomic, so a present file is complete)."""
    try:
        with h5py.File(path, "r") as f:
            if f["/observations/qpos"].shape != (length, STATE_DIM) or f["/action"].shape != (
                length,
                STATE_DIM,
            ):
                return False
            if "success" not in f.attrs:
                return False
            return all(f[f"/observations/images/{c}"].shape[0] == length for c in cameras)
    except (OSError, KeyError):
        return False


def _record_one(env, cfg: RecordConfig, i: int) -> dict:
    from sim_envs.demo import run_demo

    ep = None
    for k in range(cfg.max_retries + 1):
        seed = cfg.seed_start + i + k * cfg.num_episodes
        ep = run_demo(env, seed, cfg.demo_noise, num_steps=cfg.episode_len)
        if ep.success:
            break
    attrs = {
        "fps": CONTROL_HZ,
        "task": cfg.task,
        "seed": int(ep.seed),
        "success": bool(ep.success),
        "stages": {k: bool(v) for k, v in ep.stages.items()},
        "demo_noise": float(cfg.demo_noise),
        "attempts": k + 1,
    }
    write_episode(
        episode_path(cfg.out_dir, i),
        qpos=ep.qpos,
        qvel=ep.qvel,
        action=ep.action,
        images=ep.images,
        sim=True,
        compress=cfg.compress,
        jpeg_quality=cfg.jpeg_quality,
        attrs=attrs,
    )
    return {"index": i, "seed": int(ep.seed), "success": bool(ep.success), "attempts": k + 1,
            "stages": attrs["stages"]}  # fmt: skip


def _make_env(cfg: RecordConfig):
    import sim_envs

    return sim_envs.make_env(
        cfg.task, render_size=cfg.render_size, cameras=cfg.cameras, render=True, **cfg.render_kwargs
    )


def _worker(cfg: RecordConfig, indices: list[int], queue) -> None:
    from sim_envs.workers import die_with_parent

    die_with_parent()  # a killed recorder leaves no worker behind; its rerun records the rest
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        with _make_env(cfg) as env:
            for i in indices:
                queue.put(("done", _record_one(env, cfg, i)))
    except BaseException as e:  # report to the parent instead of dying silently
        queue.put(("error", f"{type(e).__name__}: {e}"))
    queue.put(("exit", None))


class DemoDirLock(DirLock):
    """The recorder's own lock on its output directory (`<out_dir>/.lock`): a second `record.py` on the same
    directory is refused before it touches anything, since it would delete the first one's unfinished
    `.tmp` episodes as stale and write the same episode indices."""

    what = "demo directory"
    advice = "one recorder at a time (wait for it to end, or stop it; the rerun records what is missing)"


def record_episodes(cfg: RecordConfig, progress: bool = True) -> dict:
    """Record the missing episodes of `cfg.out_dir`; returns (and saves) a summary dict."""
    out = Path(cfg.out_dir)
    with DemoDirLock(out):  # creates out/
        return _record_missing(cfg, out, progress)


def _record_missing(cfg: RecordConfig, out: Path, progress: bool) -> dict:
    from tqdm import tqdm

    from sim_envs.tasks import get_task_class

    length = cfg.episode_len or get_task_class(cfg.task).episode_len
    cameras = list(cfg.cameras or CAMERAS)
    for stale in out.glob("episode_*.hdf5.tmp"):
        stale.unlink()
    todo = [i for i in range(cfg.num_episodes) if not is_valid_episode(episode_path(out, i), length, cameras)]
    kept = cfg.num_episodes - len(todo)
    results: list[dict] = []
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"record {cfg.task}", disable=not progress, unit="ep")
    if todo and cfg.workers == 1:
        with _make_env(cfg) as env:
            for i in todo:
                results.append(_record_one(env, cfg, i))
                bar.update(1)
    elif todo:
        ctx = mp.get_context("spawn")
        queue = ctx.Queue()
        n = min(cfg.workers, len(todo))
        procs = [ctx.Process(target=_worker, args=(cfg, todo[w::n], queue), daemon=True) for w in range(n)]
        for p in procs:
            p.start()
        alive, errors = n, []
        while alive:
            try:
                kind, payload = queue.get(timeout=1.0)
            except Empty:  # a worker killed outright (OOM, kill -9) never reports: look for it
                dead = [p for p in procs if p.exitcode not in (None, 0)]
                if dead:
                    raise RuntimeError(
                        f"record {cfg.task}: worker pid {dead[0].pid} died (exit code {dead[0].exitcode}); "
                        "rerun the same command to record the missing episodes"
                    ) from None
                continue
            if kind == "done":
                results.append(payload)
                bar.update(1)
            elif kind == "error":
                errors.append(payload)
            else:
                alive -= 1
        for p in procs:
            p.join()
        if errors:
            raise RuntimeError(f"record {cfg.task}: worker failed: {errors[0]}")
    bar.close()
    elapsed = time.perf_counter() - t0
    successes = sum(r["success"] for r in results)
    first_try = sum(r["success"] and r["attempts"] == 1 for r in results)
    attempts = sum(r["attempts"] for r in results)
    summary = {
        "task": cfg.task,
        "out_dir": str(out),
        "recorded": len(results),
        "kept_existing": kept,
        "saved_successful": successes,
        "saved_failed": len(results) - successes,
        "demo_attempts": attempts,
        "demo_success_rate": (successes / attempts) if attempts else None,
        "first_try_success_rate": (first_try / len(results)) if results else None,
        "seconds": round(elapsed, 2),
        "episodes_per_min": round(60 * len(results) / elapsed, 3) if results else None,
        "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(cfg).items()},
        "episodes": sorted(results, key=lambda r: r["index"]),
    }
    tmp = out / "record_summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, default=lambda o: np.asarray(o).tolist()))
    os.replace(tmp, out / "record_summary.json")
    return summary
