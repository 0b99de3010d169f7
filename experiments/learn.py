"""Success against training time: train one policy, evaluate its snapshots, print one JSON object.

    python experiments/learn.py --model act --task transfer_cube --steps 4000 --keep-every 1000 \
        --out outputs/learn/act_transfer_cube_s0 [--episodes 20] [--final-episodes 100] \
        [--mode chunk --chunk-steps 25] [--final-modes chunk:25,ensemble@50] [-- train.py overrides ...]

1. `train.py` with `train.max_steps=<steps> train.keep_every_steps=<keep-every>` into `--out` (resumed
   when an earlier, interrupted call left it unfinished). Every kept `checkpoints/step_<N>/` records the
   training wall time it took (`train_time.json`); caching the dataset is not part of it.
2. Every snapshot is rolled out on `--episodes` evaluation seeds (from 100000, disjoint from the demos),
   the last one on `--final-episodes` with `eval.py` in each of `--final-modes` (results kept as
   `eval/eval_results_<mode>.json`; `eval/eval_results.json` is the first mode's). Rows are stored in
   `<out>/learn.json` as they finish, so a rerun continues where it stopped.
3. Prints `{"model", "task", "rows": [{wall_s, steps, success, ci_low, ci_high, episodes}], "final": ...}`
   and saves `<out>/learn.png` (success against training minutes, with the 95% Wilson intervals).
   `--results DIR` also copies the small outputs (configs, curves, results; never weights) to DIR, for
   committing (`python -m act_iace.analysis.table results/cpu` reads them).

Evaluation runs after training, never beside it, so it does not slow the timed training.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

from cells import export_results  # experiments/cells.py (this folder): one definition

from act_iace.analysis.stats import wilson_interval
from act_iace.atomic import atomic_write_json
from act_iace.evaluation.rollout import EvalSettings, success_rate
from act_iace.policy import Execution
from act_iace.training.trainer import SNAPSHOT_FILE
from act_iace.user_errors import UserError, run_main

REPO_ROOT = Path(__file__).resolve().parents[1]


def parse_modes(text: str) -> list[tuple[Execution, int | None]]:
    """ "chunk:25,ensemble@50" -> [(Execution("chunk", chunk_steps=25), None), (Execution("ensemble"), 50)].

    Each mode is `Execution.parse`'s spelling; `@N` evaluates it on N episodes instead of
    `--final-episodes` (the first N of the same seeds).
    """
    modes = []
    for item in filter(None, (s.strip() for s in text.split(","))):
        spec, at, episodes = item.partition("@")
        if at and not (episodes.isdigit() and int(episodes) > 0):
            raise UserError(f"--final-modes: {item!r}: episodes after '@' must be a positive integer")
        try:
            modes.append((Execution.parse(spec), int(episodes) if at else None))
        except UserError as e:
            raise UserError(f"--final-modes: {e} (mode[:chunk_steps][@episodes])") from None
    return modes


def train(args: argparse.Namespace, overrides: list[str]) -> float:
    """Run (or resume) training; returns its process wall time in seconds (0 when already complete)."""
    run_json = args.out / "run.json"
    status = json.loads(run_json.read_text()).get("status") if run_json.is_file() else None
    if status == "complete":
        return 0.0
    cmd = [sys.executable, str(REPO_ROOT / "train.py")]
    if status is not None and (args.out / "checkpoints" / "last").is_dir():
        cmd.append(f"resume={args.out}")
    else:
        cmd += [f"model={args.model}", f"task={args.task}", f"seed={args.seed}", f"hydra.run.dir={args.out}"]
        cmd += [f"train.max_steps={args.steps}", f"train.keep_every_steps={args.keep_every}", *overrides]
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=REPO_ROOT)
    return time.perf_counter() - t0


def snapshots(out: Path) -> list[tuple[int, float, Path]]:
    found = []
    for timing in sorted((out / "checkpoints").glob(f"step_*/{SNAPSHOT_FILE}")):
        info = json.loads(timing.read_text())
        found.append((int(info["step"]), float(info["train_wall_s"]), timing.parent))
    return found


def final_eval(args: argparse.Namespace, execution: Execution, episodes: int | None) -> dict:
    """`eval.py` on checkpoints/last in one execution mode; results kept per mode."""
    kept = args.out / "eval" / f"eval_results_{execution.tag}.json"
    if kept.is_file():
        return json.loads(kept.read_text())
    cmd = [sys.executable, str(REPO_ROOT / "eval.py"), f"run_dir={args.out}", "checkpoint=last"]
    cmd += [f"episodes={episodes or args.final_episodes}", f"mode={execution.mode}"]
    cmd += [f"workers={args.workers}", "videos=2", "fresh=true"]
    if execution.mode == "chunk":  # null: whole chunks, not the profile's chunk_steps
        cmd.append(f"chunk_steps={execution.chunk_steps or 'null'}")
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    subprocess.run(cmd, check=True, cwd=REPO_ROOT, stdout=subprocess.DEVNULL)
    shutil.copyfile(args.out / "eval" / "eval_results.json", kept)
    return json.loads(kept.read_text())


def plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2))
    minutes = [r["wall_s"] / 60 for r in rows]
    ax.errorbar(
        minutes,
        [100 * r["success"] for r in rows],
        yerr=[
            [100 * (r["success"] - r["ci_low"]) for r in rows],
            [100 * (r["ci_high"] - r["success"]) for r in rows],
        ],
        marker="o",
        capsize=3,
    )
    ax.set_xlabel("training wall time (min)")
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 100)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    overrides = argv[argv.index("--") + 1 :] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    ap = argparse.ArgumentParser(prog="experiments/learn.py", description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="act")
    ap.add_argument("--task", default="transfer_cube")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, required=True, help="training budget in optimizer steps")
    ap.add_argument("--keep-every", type=int, required=True, help="keep a snapshot every N steps")
    ap.add_argument("--episodes", type=int, default=20, help="evaluation episodes per intermediate snapshot")
    ap.add_argument("--final-episodes", type=int, default=100)
    ap.add_argument("--mode", default="chunk", choices=("chunk", "ensemble"), help="for the snapshots")
    ap.add_argument("--chunk-steps", type=int, default=25)
    ap.add_argument("--final-modes", default="chunk:25,ensemble")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--results", type=Path, help="also copy the small outputs here (e.g. results/cpu/<cell>)")
    args = ap.parse_args(argv)
    args.out = args.out.resolve()
    modes = parse_modes(args.final_modes)

    train_process_s = train(args, overrides)
    store = args.out / "learn.json"
    done = json.loads(store.read_text()) if store.is_file() else {"rows": []}
    have = {r["steps"] for r in done["rows"]}
    snaps = snapshots(args.out)
    if not snaps:
        raise UserError(f"{args.out}/checkpoints: no step_* snapshots were kept")
    settings = dict(mode=args.mode, chunk_steps=args.chunk_steps if args.mode == "chunk" else None)
    curve_tag = EvalSettings(**settings).execution.tag
    for step, wall, path in snaps[:-1]:
        if step in have:
            continue
        t0 = time.perf_counter()
        snapshot_settings = EvalSettings(episodes=args.episodes, workers=args.workers, **settings)
        ok, n = success_rate(path, snapshot_settings)
        lo, hi = wilson_interval(ok, n)
        row = {"wall_s": wall, "steps": step, "success": ok / n, "ci_low": lo, "ci_high": hi, "episodes": n}
        row.update(mode=curve_tag)
        row["eval_s"] = round(time.perf_counter() - t0, 1)
        done["rows"].append(row)
        atomic_write_json(store, done, indent=1)
    step, wall, _ = snaps[-1]
    finals = {}
    for execution, episodes in modes:
        res = final_eval(args, execution, episodes)
        ok, n = res["successes"], res["episodes"]
        lo, hi = wilson_interval(ok, n)
        finals[execution.tag] = {
            "wall_s": wall, "steps": step, "success": ok / n, "ci_low": lo, "ci_high": hi, "episodes": n,
            "stage_successes": res["stage_successes"], "eval_s": res.get("wall_s"),
            "eval_seeds": [res["eval_seeds"][0], res["eval_seeds"][-1]],
        }  # fmt: skip
    rows = sorted(done["rows"], key=lambda r: r["steps"])
    if curve_tag in finals:
        rows.append({**{k: finals[curve_tag][k] for k in ("wall_s", "steps", "success", "ci_low", "ci_high")},
                     "episodes": finals[curve_tag]["episodes"], "mode": curve_tag})  # fmt: skip
    run = json.loads((args.out / "run.json").read_text())
    result = {
        "model": args.model,
        "task": args.task,
        "seed": args.seed,
        "precision": run.get("precision"),
        "train_wall_s": wall,
        "train_process_s": round(train_process_s, 1) or None,
        "rows": rows,
        "final": finals,
    }
    done.update({k: v for k, v in result.items() if k != "rows"})
    atomic_write_json(store, done, indent=1)
    plot(rows, args.out / "learn.png", f"{args.model} / {args.task} ({curve_tag} execution)")
    if args.results is not None:
        primary = args.out / "eval" / f"eval_results_{modes[0][0].tag}.json"
        shutil.copyfile(primary, args.out / "eval" / "eval_results.json")  # the table reads the first mode
        export_results(args.out, args.results)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "experiments/learn.py"))
