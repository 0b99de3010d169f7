"""`make demo`: record a few scripted demos, train a small policy, evaluate it and the shipped policy.

1. record `--demos` scripted demonstrations (small images), 2. train a small policy on them (progress:
steps, loss, ETA), 3. evaluate it, 4. evaluate the policy shipped in `policies/` (trained by this
repository's train.py with the batch-16 profile, `cpu_b16`, then named `cpu`; its provenance.json says
the commit, config and demo seeds) on `--shipped-episodes` episodes with a video of each, 5. print both
tables and the video of a successful episode. The small policy shows the path working in minutes; the
shipped one shows what the recipe reaches (half an hour of training on 2 cores, docs/results.md)
without waiting for it.

Uses only the repository's entry points (record.py, train.py, eval.py, the table CLI) as subprocesses,
so it exercises exactly what a user runs. Defaults took 10.4 min on the slowest 2-core CPU we had
(docs/results.md); every step is skipped when its output is already complete (a rerun only prints the
tables).

    python experiments/demo.py [--task transfer_cube] [--demos 10] [--model act] [--train-steps 600]
        [--shipped policies/act_transfer_cube] [--shipped-episodes 20]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

from cells import Cell, run_cell, run_step  # experiments/cells.py (this script's folder)

from act_iace.policy import CONFIG_FILE, has_weights

REPO_ROOT = Path(__file__).resolve().parents[1]
SHIPPED = REPO_ROOT / "policies" / "act_transfer_cube"
MAKE_SHIPPED = (
    "OMP_NUM_THREADS=2 python experiments/learn.py --model act --steps 3400 --keep-every 850 "
    "--out outputs/learn/act -- train=cpu_b16 && python -m act_iace.policy.export outputs/learn/act "
    "--out policies/act_transfer_cube --shard-mb 4 (about 45 min on 2 cores; docs/results.md, `make demo`)"
)


def first_success_video(eval_dir: Path) -> Path | None:
    """The video of the first successful episode of an evaluation (None when no filmed episode succeeded)."""
    for line in (eval_dir / "episodes.jsonl").read_text().splitlines():
        rec = json.loads(line)
        if rec.get("success") and rec.get("video"):
            return eval_dir / rec["video"]
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="experiments/demo.py", description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="transfer_cube")
    ap.add_argument("--demos", type=int, default=10, help="scripted demonstrations to record")
    ap.add_argument("--model", default="act", help="one model, or a comma list (act,iace_split)")
    ap.add_argument("--train-steps", type=int, default=600, help="small-policy steps (docs/results.md)")
    ap.add_argument("--image-size", default="48,64", help="H,W of recorded and policy images")
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--data", type=Path, default=Path("data/demo"), help="demos go to <data>/<task>")
    ap.add_argument("--outputs", type=Path, default=Path("outputs/demo"))
    ap.add_argument("--shipped", type=Path, default=SHIPPED, help="a shipped policy directory ('' = skip)")
    ap.add_argument("--shipped-episodes", type=int, default=20)
    ap.add_argument("--shipped-chunk-steps", default="25",
                    help="the shipped policy's chunk steps (null: whole chunks)")  # fmt: skip
    args = ap.parse_args(argv)
    shipped = None if str(args.shipped) in ("", ".") else args.shipped.resolve()
    if shipped is not None and not has_weights(shipped):
        # a copy without its weight files (e.g. a checkout that left them out): say how to make them
        print(f"shipped policy: {shipped}: policy.json or a weight file it names is not here; skipping it. "
              f"Produce it with\n"
              f"  {MAKE_SHIPPED}", flush=True)  # fmt: skip
        shipped = None

    h, w = (int(x) for x in args.image_size.split(","))
    data = (args.data / args.task).resolve()
    outputs = args.outputs.resolve()
    py = sys.executable
    t0 = time.time()

    def step(title: str, cmd: list[str]) -> None:
        print(f"\n== [{time.time() - t0:6.0f} s] {title}\n$ {' '.join(cmd)}", flush=True)
        run_step(cmd, REPO_ROOT)  # a Ctrl-C reaches the step once, and is waited for

    # record.py is resumable: finished episodes are kept, so a rerun records nothing.
    step(f"record {args.demos} {args.task} demos", [
        py, "record.py", f"task={args.task}", f"num_episodes={args.demos}", f"out_dir={data}",
        f"render_size=[{h},{w}]", "compress=false", f"workers={args.workers}",
    ])  # fmt: skip
    steps = args.train_steps
    train = [
        "train=smoke", "train.progress=true", f"task.dataset_dir={data}", f"task.image_size=[{h},{w}]",
        f"train.max_steps={steps}",
        "train.epochs=100000", f"train.val_every_steps={max(1, steps // 5)}",
        f"train.ckpt_every_steps={max(1, steps // 5)}", f"train.log_every_steps={max(1, steps // 10)}",
    ]  # fmt: skip
    # train=smoke predicts chunks of 8 steps: play them whole (the profile's 25 is longer than one)
    evaluate = ["eval=quick", "chunk_steps=null", f"episodes={args.eval_episodes}", f"workers={args.workers}",
                "videos=2"]  # fmt: skip
    for model in args.model.split(","):
        print(f"\n== [{time.time() - t0:6.0f} s] train + evaluate {model}", flush=True)
        run_cell(Cell(model, args.task, 0, outputs, train, evaluate), REPO_ROOT)
    step("results table: the small policy trained now", [py, "-m", "act_iace.analysis.table", str(outputs)])
    if shipped is not None:
        # evaluated in a copy, so the repository's policies/ stays as committed (eval writes beside it)
        copy = args.outputs.resolve().with_name(args.outputs.name + "_shipped") / shipped.name
        if not (copy / CONFIG_FILE).is_file():
            shutil.copytree(shipped, copy, dirs_exist_ok=True)
        step(f"evaluate the shipped policy {shipped.name} on {args.shipped_episodes} episodes", [
            py, "eval.py", f"checkpoint={copy}", f"episodes={args.shipped_episodes}", "mode=chunk",
            f"chunk_steps={args.shipped_chunk_steps}", f"workers={args.workers}",
            f"videos={args.shipped_episodes}",
        ])  # fmt: skip
        step("results table: the shipped policy", [py, "-m", "act_iace.analysis.table", str(copy.parent)])
        video = first_success_video(copy / "eval")
        print("\nvideo of a successful episode: " + (str(video) if video else "none (no episode succeeded)"))
    print(f"\ndemo done in {time.time() - t0:.0f} s; runs, videos and eval results under {outputs}")
    return 0


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "experiments/demo.py"))
