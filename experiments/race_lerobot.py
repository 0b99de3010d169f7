"""Race: this project's `act` against LeRobot's ACT (`lerobot.policies.act`), same demos, CPU, env.

Run in .venv-lerobot (`make lerobot-env`), which holds lerobot and this project, so both train under one
torch on one CPU:

    .venv-lerobot/bin/python experiments/race_lerobot.py            # the race (~1 h of both cores, and more)
    .venv-lerobot/bin/python experiments/race_lerobot.py --smoke    # the same steps at toy size (minutes)

Steps: record the transfer_cube demos if missing (record.py, resumable); export them with
``export-lerobot`` at 25 fps (stride 2, the rule of act_iace/data/downsample.py) and 72x96 frames; train
ours with ``train=cpu`` and lerobot's ACT with the same settings where its config has them (hidden 256,
feedforward 1024, 4 encoder / 1 decoder layers, chunk 50, batch 8, 3400 steps, lr 1e-4 for both parts,
kl weight 10, no pretrained weights; lerobot keeps its ResNet18 with frozen BatchNorm to layer4 and a
constant lr, where `cpu` trains a GroupNorm ResNet18 cut after layer3 on a cosine schedule); then roll
both out in our sim (act_iace/evaluation/rollout.py's `run_episode`) from seed 100000, chunked (a new
chunk every 25 steps) and with temporal ensembling (k = 0.01), both through act_iace.policy's executor.
Writes ``<out>/race.json``: success [95 % Wilson], s/step of training, inference ms/step, peak RSS.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CAMS = ["cam_high", "cam_left_wrist", "cam_right_wrist"]
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


class LeRobotPolicyAdapter:
    """A trained lerobot policy behind the interface `run_episode` drives: ``reset()`` and
    ``select_action({"qpos": (1, D), "images": (1, N, 3, H, W) uint8}) -> (D,)``, in raw joint units.

    lerobot's own pre/post-processors (saved beside its weights) normalise and unnormalise; execution
    (chunked or temporally ensembled) is act_iace.policy's `ChunkExecutor`, the same code that runs our
    policies.
    """

    def __init__(self, pretrained: Path, cameras: list[str], execution: Any):
        from lerobot.policies.act.modeling_act import ACTPolicy
        from lerobot.policies.factory import make_pre_post_processors

        from act_iace.policy import ChunkExecutor

        self.policy = ACTPolicy.from_pretrained(str(pretrained)).eval()
        self.pre, self.post = make_pre_post_processors(self.policy.config, pretrained_path=str(pretrained))
        self.cameras, self.chunk_size = cameras, int(self.policy.config.chunk_size)
        dim = int(self.policy.config.output_features["action"].shape[0])
        # an act_iace.policy.Execution; a chunk_steps too long for the chunk is refused here
        self.executor = ChunkExecutor(execution, self.chunk_size, dim)
        self.reset()

    def reset(self) -> None:
        self.policy.reset()
        self.executor.reset()

    def predict_chunk(self, obs: dict[str, Any]) -> Any:
        """(K, D) raw actions for one observation."""
        import torch

        images = torch.as_tensor(obs["images"]).float() / 255.0  # (1, N, 3, H, W)
        batch = {"observation.state": torch.as_tensor(obs["qpos"]).float(), "task": [""]}
        batch |= {f"observation.images.{c}": images[:, i] for i, c in enumerate(self.cameras)}
        with torch.inference_mode():
            chunk = self.policy.predict_action_chunk(self.pre(batch))  # (1, K, D) normalised
            return self.post(chunk)[0]

    def select_action(self, obs: dict[str, Any]) -> np.ndarray:
        return self.executor.next_action(lambda: self.predict_chunk(obs)).float().cpu().numpy()


def measured(cmd: list[str], log: Path) -> dict[str, Any]:
    """Run ``cmd`` (stdout+stderr to ``log``); its wall time and peak RSS (the child's own, wait4)."""
    print("$", " ".join(map(str, cmd)), flush=True)
    load_before = [round(x, 2) for x in os.getloadavg()]  # 1, 5, 15 min, as uptime prints them
    start = time.perf_counter()
    with open(log, "w") as out:
        proc = subprocess.Popen([str(c) for c in cmd], cwd=REPO, stdout=out, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        sys.exit(f"race_lerobot: step failed ({proc.returncode}); its log: {log}\n{log.read_text()[-3000:]}")
    return {
        "wall_s": round(time.perf_counter() - start, 2),
        "peak_rss_mb": round(usage.ru_maxrss / 1024, 1),
        "load_before": load_before,
        "load_after": [round(x, 2) for x in os.getloadavg()],
    }


def cpu_name() -> str:
    """The CPU's model name, family and model (as lscpu shows them), for the record of where it ran."""
    info = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").is_file() else ""
    keys = {k.strip(): v.strip() for k, _, v in (ln.partition(":") for ln in info.splitlines()[:30])}
    if "model name" not in keys:
        return platform.processor() or platform.machine()
    return f"{keys['model name']} (family {keys.get('cpu family')}, model {keys.get('model')})"


def phase(out: Path, name: str, fresh: bool, run: Any) -> dict[str, Any]:
    """`run()`'s record, kept in ``<out>/phases/<name>.json``: a rerun skips a finished step and reports what
    it measured then (a race killed mid-way resumes at the step it was on)."""
    from act_iace.atomic import atomic_write_json

    path = out / "phases" / f"{name}.json"
    if path.is_file() and not fresh:
        print(f"  {name}: done before ({path})", flush=True)
        return json.loads(path.read_text())
    record = run()
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(path, record)
    return record


def step_costs(pretrained: Path, cams: list[str], size: list[int], ours_args: list[str]) -> dict[str, Any]:
    """Parameters and FLOPs of one training step (forward + backward, batch as trained) and of one query (a
    new chunk at batch 1) of both: ours by `act_iace.bench.capacity`, lerobot's ACT by the same counter on
    a batch of its trained shapes."""
    import torch
    from lerobot.policies.act.modeling_act import ACTPolicy
    from torch.utils.flop_counter import FlopCounterMode

    from act_iace.bench.capacity import measure

    h, w = size
    profile = next(a.split("=", 1)[1] for a in ours_args if a.startswith("train="))
    overrides = [f"task.cameras=[{','.join(cams)}]", f"task.image_size=[{h},{w}]"]
    ours = measure("act", profile, [*overrides, *(a for a in ours_args if not a.startswith("train="))])
    policy = ACTPolicy.from_pretrained(str(pretrained)).train()
    cfg, b = policy.config, ours["batch"]
    dim = int(cfg.output_features["action"].shape[0])
    torch.manual_seed(0)
    batch = {"observation.state": torch.randn(b, dim), "action": torch.randn(b, cfg.chunk_size, dim)}
    batch["action_is_pad"] = torch.zeros(b, cfg.chunk_size, dtype=torch.bool)
    batch |= {f"observation.images.{c}": torch.rand(b, 3, h, w) for c in cams}
    with FlopCounterMode(display=False) as counter:
        loss, _ = policy.forward(batch)
        loss.backward()
    one = {k: v[:1] for k, v in batch.items() if k.startswith("observation.")}  # a query: batch 1, no CVAE
    with torch.inference_mode(), FlopCounterMode(display=False) as query:
        policy.eval().predict_action_chunk(one)
    return {
        "ours": {
            "params": ours["params"]["total"],
            "train_flops_per_step": ours["train_flops_per_step"],
            "query_flops": ours["inference_flops"],
        },
        "lerobot": {
            "params": sum(p.numel() for p in policy.parameters()),
            "params_trained": sum(p.numel() for p in policy.parameters() if p.requires_grad),
            "train_flops_per_step": int(counter.get_total_flops()),
            "query_flops": int(query.get_total_flops()),
        },
        "batch": b,
    }


def adapter_check(dataset: Path, pretrained: Path, frames: int = 30) -> dict[str, Any]:
    """LeRobot's trained policy through `LeRobotPolicyAdapter` on its own training frames: the mean L1 of the
    first predicted action against the recorded one (raw joint units), beside holding the current state.
    Well below the hold baseline: the adapter feeds the policy what it trained on (cameras, scaling)."""
    import torch
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from act_iace.policy import Execution

    ds = LeRobotDataset("local/transfer_cube", root=str(dataset))
    adapter = LeRobotPolicyAdapter(pretrained, CAMS, Execution("chunk", chunk_steps=None))  # predict only
    err, hold = [], []
    picks = list(range(0, len(ds), max(1, len(ds) // frames)))
    for i in picks:
        item = ds[i]
        images = torch.stack([item[f"observation.images.{c}"] for c in CAMS])  # (N, 3, H, W) in [0, 1]
        state, action = item["observation.state"].numpy(), item["action"].numpy()
        obs = {"qpos": state[None], "images": (images * 255).round().to(torch.uint8)[None].numpy()}
        err.append(float(np.abs(adapter.predict_chunk(obs)[0].numpy() - action).mean()))
        hold.append(float(np.abs(state - action).mean()))
    return {
        "frames": len(picks),
        "first_action_l1": round(np.mean(err), 4),
        "hold_state_l1": round(np.mean(hold), 4),
    }


def evaluate(
    policy: Any, spec: Any, seeds: list[int], execution: Any, max_steps: int | None
) -> dict[str, Any]:
    from act_iace.analysis.stats import wilson_interval
    from act_iace.evaluation.rollout import EvalSettings, make_env, run_episode

    settings = EvalSettings(
        episodes=len(seeds),
        mode=execution.mode,
        k=execution.k,
        chunk_steps=execution.chunk_steps,
        max_steps=max_steps,
        videos=0,
        workers=1,
    )
    env = make_env(spec)
    try:
        episodes = [run_episode(policy, env, s, spec, settings, None) for s in seeds]
    finally:
        getattr(env, "close", lambda: None)()
    wins = sum(e["success"] for e in episodes)
    lo, hi = wilson_interval(wins, len(episodes))
    latency = [x for e in episodes for x in e["latency_ms"]]
    return {
        "success": wins,
        "episodes": len(episodes),
        "success_pct": round(100 * wins / len(episodes), 1),
        "wilson95_pct": [round(100 * lo, 1), round(100 * hi, 1)],
        "seeds": [seeds[0], seeds[-1]],
        "inference_ms_per_step_median": round(float(np.median(latency)), 2),
        "inference_ms_per_step_mean": round(float(np.mean(latency)), 2),  # chunked: a query every 25 steps
        "stages": {k: sum(e["stages"][k] for e in episodes) for k in episodes[0]["stages"]},
        "per_episode_success": [bool(e["success"]) for e in episodes],  # in seed order, for pairing
    }


def plan(args: argparse.Namespace) -> dict[str, Any]:
    """Sizes of the race (the cpu recipe) or of the smoke test (toy sizes, seconds per step)."""
    if args.smoke:
        return {
            "demos": 2,
            "record_size": [48, 64],
            "size": [24, 32],
            "steps": 3,
            "episodes": 1,
            "max_steps": 4,
            "executions": ["chunk", "ensemble"],  # whole chunks: 25 steps is longer than a chunk of 8
            "ours": ["train=smoke", "train.max_steps=3", "train.val_fraction=0.5"],
            "theirs": [
                "--policy.dim_model=32",
                "--policy.dim_feedforward=64",
                "--policy.n_heads=2",
                "--policy.n_encoder_layers=1",
                "--policy.n_vae_encoder_layers=1",
                "--policy.chunk_size=8",
                "--policy.n_action_steps=8",
                "--batch_size=2",
            ],
        }
    return {
        "demos": args.demos,
        "record_size": [240, 320],  # the grids' render size: the frames are resized to 72x96 anyway
        "size": [72, 96],
        "steps": args.steps,
        "episodes": args.episodes,
        "max_steps": None,
        "executions": ["chunk:25", "ensemble"],
        "ours": ["train=cpu", f"train.max_steps={args.steps}"],
        "theirs": [
            "--policy.dim_model=256",
            "--policy.dim_feedforward=1024",
            "--policy.n_heads=8",
            "--policy.n_encoder_layers=4",
            "--policy.n_vae_encoder_layers=4",
            "--policy.chunk_size=50",
            "--policy.n_action_steps=50",
            "--batch_size=8",
        ],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--smoke", action="store_true", help="toy sizes: 2 demos, 3 steps, 1 short episode per mode"
    )
    p.add_argument("--out", type=Path, default=None, help="default outputs/race_lerobot[_smoke]")
    p.add_argument("--data", type=Path, default=None, help="transfer_cube demos (default data/transfer_cube)")
    p.add_argument("--demos", type=int, default=50)
    p.add_argument("--steps", type=int, default=3400)
    p.add_argument(
        "--episodes", type=int, default=100, help="evaluation episodes per implementation and mode"
    )
    p.add_argument(
        "--fresh", action="store_true", help="redo every step (default: resume, skipping finished ones)"
    )
    p.add_argument(
        "--only", default=None, help="comma-separated rollout steps to run (eval_ours_chunk25, ...)"
    )
    p.add_argument("--threads", type=int, default=2, help="torch threads for the rollouts (default 2)")
    p.add_argument(
        "--assemble", action="store_true", help="write race.json from the finished steps only (run none)"
    )
    args = p.parse_args(argv)
    cfg = plan(args)
    out = (args.out or REPO / "outputs" / ("race_lerobot_smoke" if args.smoke else "race_lerobot")).resolve()
    data = (args.data or (out / "demos" if args.smoke else REPO / "data" / "transfer_cube")).resolve()
    out.mkdir(parents=True, exist_ok=True)
    py, (h, w), steps = sys.executable, cfg["size"], cfg["steps"]
    cams = f"[{','.join(CAMS)}]"
    rh, rw = cfg["record_size"]
    fresh = args.fresh
    phase(
        out,
        "record",
        fresh,
        lambda: measured(
            [
                py,
                "record.py",
                "task=transfer_cube",
                f"num_episodes={cfg['demos']}",
                f"out_dir={data}",
                f"render_size=[{rh},{rw}]",
            ],
            out / "record.log",
        ),
    )
    dataset = out / "lerobot_dataset"
    export = [py, "-m", "act_iace.data", "export-lerobot", data, dataset, "--cameras", *CAMS]
    export += ["--image-size", h, w, "--stride", 2, "--force"]
    phase(out, "export", fresh, lambda: measured(export, out / "export.log"))
    ours_dir, theirs_dir = out / "ours", out / "lerobot"

    def train_ours() -> dict[str, Any]:
        if ours_dir.exists():  # a training killed mid-way is redone whole, so its wall time is one run's
            import shutil

            shutil.rmtree(ours_dir)
        record = measured(
            [
                py,
                "train.py",
                "model=act",
                "task=transfer_cube",
                f"task.dataset_dir={data}",
                "seed=0",
                f"task.cameras={cams}",
                f"task.image_size=[{h},{w}]",
                *cfg["ours"],
                "train.device=cpu",
                f"hydra.run.dir={ours_dir}",
            ],
            out / "train_ours.log",
        )
        run = json.loads((ours_dir / "run.json").read_text())
        return record | {
            "steps": run["step"],
            "train_wall_s": run["train_wall_s"],
            "s_per_step": round(run["train_wall_s"] / run["step"], 4),
            "s_per_step_wall": round(record["wall_s"] / max(1, run["step"]), 4),
            "precision": run.get("precision"),
        }

    def train_theirs() -> dict[str, Any]:
        if theirs_dir.exists():  # lerobot refuses an existing output_dir without --resume
            import shutil

            shutil.rmtree(theirs_dir)
        record = measured(
            [
                py,
                "-m",
                "lerobot.scripts.lerobot_train",
                "--dataset.repo_id=local/transfer_cube",
                f"--dataset.root={dataset}",
                "--policy.type=act",
                "--policy.device=cpu",
                "--policy.push_to_hub=false",
                "--policy.pretrained_backbone_weights=null",
                "--policy.n_decoder_layers=1",
                "--policy.latent_dim=32",
                "--policy.kl_weight=10",
                "--policy.optimizer_lr=1e-4",
                "--policy.optimizer_lr_backbone=1e-4",
                *cfg["theirs"],
                f"--steps={steps}",
                f"--save_freq={steps}",
                f"--log_freq={max(1, steps // 20)}",
                "--num_workers=0",
                "--seed=0",
                "--wandb.enable=false",
                f"--output_dir={theirs_dir}",
            ],
            out / "train_lerobot.log",
        )
        log = (out / "train_lerobot.log").read_text()
        updt = [float(x) for x in re.findall(r"updt_s:([0-9.]+)", log)]
        data_s = [float(x) for x in re.findall(r"data_s:([0-9.]+)", log)]
        return record | {
            "steps": steps,
            "s_per_step_update_logged": round(float(np.mean(updt)), 4) if updt else None,
            "s_per_step_data_logged": round(float(np.mean(data_s)), 4) if data_s else None,
            "s_per_step_wall": round(record["wall_s"] / steps, 4),
        }

    ours = phase(out, "train_ours", fresh, train_ours)
    theirs = phase(out, "train_lerobot", fresh, train_theirs)
    import torch

    from act_iace.data.aloha import EVAL_SEED_START
    from act_iace.policy import Execution, Policy

    torch.set_num_threads(args.threads)
    only = None if args.only is None else set(args.only.split(","))
    seeds = list(range(EVAL_SEED_START, EVAL_SEED_START + cfg["episodes"]))
    pretrained = theirs_dir / "checkpoints" / "last" / "pretrained_model"
    results: dict[str, Any] = {"ours": {"train": ours, "eval": {}}, "lerobot": {"train": theirs, "eval": {}}}
    if only is None:
        results["lerobot"]["adapter_check"] = phase(
            out, "adapter_check", fresh, lambda: adapter_check(dataset, pretrained)
        )
    costs = phase(out, "step_costs", fresh, lambda: step_costs(pretrained, CAMS, cfg["size"], cfg["ours"]))
    for side in ("ours", "lerobot"):
        results[side]["train"] |= costs[side]
        s_step = results[side]["train"]["s_per_step_wall"]
        results[side]["train"]["gflop_per_s"] = round(costs[side]["train_flops_per_step"] / 1e9 / s_step, 1)
    results["speed_ratio_wall"] = round(theirs["s_per_step_wall"] / ours["s_per_step_wall"], 3)
    for ex in map(Execution.parse, cfg["executions"]):
        label = ex.tag
        mine = Policy.load(ours_dir / "checkpoints" / "last", map_location="cpu", execution=ex).eval()
        spec = mine.observation  # both see frames made as the training frames were (render, JPEG, resize)
        runs = {
            "ours": lambda p=mine, sp=spec, e=ex: evaluate(p, sp, seeds, e, cfg["max_steps"]),
            "lerobot": lambda sp=spec, e=ex: evaluate(
                LeRobotPolicyAdapter(pretrained, CAMS, e), sp, seeds, e, cfg["max_steps"]
            ),
        }
        for side, run in runs.items():
            name = f"eval_{side}_{label}"
            if args.assemble and not (out / "phases" / f"{name}.json").is_file():
                continue  # not finished: race.json leaves it out
            if only is None or name in only:  # --only: a share of the rollouts, another process the rest
                results[side]["eval"][label] = phase(out, name, fresh, run)
        if only is not None:
            continue
        done = {
            k: results[k]["eval"][label]["success_pct"]
            for k in ("ours", "lerobot")
            if label in results[k]["eval"]
        }
        print(label, done, flush=True)
    if only is not None:
        return 0
    import lerobot

    results["setup"] = {
        "smoke": args.smoke,
        "task": "transfer_cube",
        "demos": cfg["demos"],
        "cameras": CAMS,
        "image_size": [h, w],
        "dataset_fps": 25,
        "train_steps": steps,
        "eval_seed_start": EVAL_SEED_START,
        "torch": torch.__version__,
        "lerobot": lerobot.__version__,
        "cpu": cpu_name(),
        "cores": os.cpu_count(),
        "train_ours_args": cfg["ours"],
        "train_lerobot_args": cfg["theirs"],
    }
    from act_iace.atomic import atomic_write_json

    atomic_write_json(out / "race.json", results)
    print(f"race_lerobot: wrote {out / 'race.json'}")
    return 0


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "race_lerobot.py"))
