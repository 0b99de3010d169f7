"""`make demo`: record a few scripted demos, train a small policy, evaluate it, print the table.

Uses only the repository's entry points (record.py, train.py, eval.py, the table CLI) as subprocesses,
so it exercises exactly what a user runs. Defaults fit in about 15 minutes on a 2-core CPU; every step
is skipped when its output is already complete (a rerun only prints the table).

    python experiments/demo.py [--task transfer_cube] [--demos 10] [--model act] [--train-steps 1500]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from cells import Cell, run_cell  # experiments/cells.py (this script's folder)

REPO_ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="experiments/demo.py", description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="transfer_cube")
    ap.add_argument("--demos", type=int, default=10, help="scripted demonstrations to record")
    ap.add_argument("--model", default="act", help="one model, or a comma list (act,iace_split)")
    ap.add_argument("--train-steps", type=int, default=1500)
    ap.add_argument("--image-size", default="48,64", help="H,W of recorded and policy images")
    ap.add_argument("--eval-episodes", type=int, default=10)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--data", type=Path, default=Path("data/demo"), help="demos go to <data>/<task>")
    ap.add_argument("--outputs", type=Path, default=Path("outputs/demo"))
    args = ap.parse_args(argv)

    h, w = (int(x) for x in args.image_size.split(","))
    data = (args.data / args.task).resolve()
    outputs = args.outputs.resolve()
    py = sys.executable
    t0 = time.time()

    def step(title: str, cmd: list[str]) -> None:
        print(f"\n== [{time.time() - t0:6.0f} s] {title}\n$ {' '.join(cmd)}", flush=True)
        subprocess.run(cmd, cwd=REPO_ROOT, check=True)

    # record.py is resumable: finished episodes are kept, so a rerun records nothing.
    step(f"record {args.demos} {args.task} demos", [
        py, "record.py", f"task={args.task}", f"num_episodes={args.demos}", f"out_dir={data}",
        f"image_size=[{h},{w}]", "compress=false", f"workers={args.workers}",
    ])  # fmt: skip
    steps = args.train_steps
    train = [
        "train=smoke", f"task.dataset_dir={data}", f"task.image_size=[{h},{w}]", f"train.max_steps={steps}",
        "train.epochs=100000", f"train.val_every_steps={max(1, steps // 5)}",
        f"train.ckpt_every_steps={max(1, steps // 5)}", f"train.log_every_steps={max(1, steps // 10)}",
    ]  # fmt: skip
    evaluate = ["eval=quick", f"episodes={args.eval_episodes}", f"workers={args.workers}", "videos=2"]
    for model in args.model.split(","):
        print(f"\n== [{time.time() - t0:6.0f} s] train + evaluate {model}", flush=True)
        run_cell(Cell(model, args.task, 0, outputs, train, evaluate), REPO_ROOT)
    step("results table", [py, "-m", "act_iace.evaluation.table", str(outputs)])
    print(f"\ndemo done in {time.time() - t0:.0f} s; runs, videos and eval results under {outputs}")
    return 0


if __name__ == "__main__":
    from act_iace.user_errors import run_main

    sys.exit(run_main(main, "experiments/demo.py"))
