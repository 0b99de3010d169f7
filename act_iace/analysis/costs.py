"""What each run cost: training precision, seconds per step, training wall time, evaluation minutes.

    python -m act_iace.analysis.costs results/cpu [--format md|json]
    python -m act_iace.analysis.costs results/table --by-task [--grid experiments/conf/grid_table.yaml]
    python -m act_iace.analysis.costs results/table --eval-split

Per run: the code it trained from (run.json's `code` commit, then `code_at_resume`'s when it was resumed
from another; "+dirty" when the tree had uncommitted changes); `precision` and the machine from run.json
(`cpu`, its model name and bf16 units, for runs trained since it is recorded; else `host`); the median
seconds per training step from `metrics.jsonl` (the trainer logs a row every `log_every_steps` with a
wall-clock `time`: a median over those intervals is robust to validation, checkpoints and short bursts of
load); the training wall time, run.json's `train_wall_s` when the run recorded it, else an estimate from
metrics.jsonl (marked `~`: the sum of the logged intervals, each capped at 3x the median, so the downtime
between a kill and its resume is left out). Runs trained before run.json had `train_paused_s` counted a
SIGSTOP pause as training time: for those, a `train_wall_s` over 1.5x the estimate gives way to the
estimate (marked `~`). Then per evaluation mode the minutes its episodes took
(`episodes / episodes_per_min` of each `eval/eval_results_<mode>.json`). The last row sums them: the wall
time the runs took on their machines.

`--by-task` sums instead: a row per task (runs, mean training and evaluation minutes a run, hours in all)
and the total, the wall time a grid has taken so far. With `--grid <config>` (a grid's sweep:
`hydra.sweeper.params` model, task, seed) it also says what is left: the (model, task, seed) cells not
here yet, each at its task's mean minutes a run so far (a task with no cell yet has no estimate: `—`).

`--eval-split` says where evaluation time goes, per task and mode, from what each evaluation recorded:
the policy's time (`latency_ms`: its mean over every control step, times the steps) as a share of the
workers' time (`wall_s` x `settings.workers`), the rest being the simulator's (physics, rendering, the
frames made as training saw them) and the workers' start. A policy call's latency is wall-clock, so a
worker waiting for a core while the other renders counts it: the share is an upper bound of the policy's
CPU share.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from act_iace.analysis.curves import METRICS_FILE, metrics_rows
from act_iace.analysis.runs import RunRecord, base_model, grid_cells, load_sources, parse_sources
from act_iace.analysis.table import MISSING, MODEL_ORDER, TASK_ORDER, ordered
from act_iace.user_errors import UserError, run_main

CAP = 3.0  # an interval longer than CAP x the median counts as CAP x the median (a pause, not training)
PAUSED = 1.5  # a train_wall_s over PAUSED x the estimate, from a run that did not leave pauses out, had one


@dataclass
class RunCost:
    name: str  # model/task sN
    precision: str | None
    host: str | None
    cpu: str | None  # run.json "cpu" (model name and bf16 units), from runs trained since it was recorded
    steps: int | None
    s_per_step: float | None  # median over the logged intervals
    train_min: float | None
    train_estimated: bool  # True: from metrics.jsonl, not run.json's train_wall_s
    eval_min: dict[str, float] = field(default_factory=dict)  # mode tag -> minutes
    code: str | None = None  # "<commit>[+dirty][ / <resume commit>[+dirty]]", short commits
    model: str | None = None
    task: str | None = None
    seed: int | None = None


def code_label(run: dict) -> str | None:
    """run.json's code at the start, and at the (last) resume when that differs: `74cc236 / 3dcf54d`."""

    def one(key: str) -> str | None:
        code = run.get(key)
        if not isinstance(code, dict) or not isinstance(code.get("commit"), str):
            return None
        return code["commit"][:7] + ("+dirty" if code.get("dirty") else "")

    start, resume = one("code"), one("code_at_resume")
    if start is None:
        return resume
    return start if resume in (None, start) else f"{start} / {resume}"


def step_intervals(path: Path) -> list[tuple[int, float]]:
    """(steps, seconds) between consecutive logged training rows whose step increases."""
    rows = [
        (row["step"], float(row["time"]))
        for _, row in metrics_rows(path)
        if "train/loss" in row and "time" in row
    ]
    return [(b[0] - a[0], b[1] - a[1]) for a, b in zip(rows, rows[1:]) if b[0] > a[0] and b[1] >= a[1]]


def estimate_train_s(intervals: Sequence[tuple[int, float]]) -> tuple[float | None, float | None]:
    """(median s/step, estimated training seconds) from the logged intervals; (None, None) if none."""
    if not intervals:
        return None, None
    median = statistics.median(dt / n for n, dt in intervals)
    return median, sum(min(dt, CAP * median * n) for n, dt in intervals)


def eval_minutes(run_dir: Path) -> dict[str, float]:
    out = {}
    for f in sorted((run_dir / "eval").glob("eval_results_*.json")):
        doc = json.loads(f.read_text())
        rate = doc.get("episodes_per_min")
        if isinstance(rate, (int, float)) and rate > 0 and isinstance(doc.get("episodes"), int):
            out[f.stem.removeprefix("eval_results_")] = doc["episodes"] / rate
    return out


def run_cost(rec: RunRecord) -> RunCost:
    run = rec.run or {}
    model = rec.result.model if rec.result is not None else run.get("model")
    name = f"{model}/{run.get('task')} s{run.get('seed')}"
    metrics = rec.path / METRICS_FILE
    median, estimate = estimate_train_s(step_intervals(metrics)) if metrics.is_file() else (None, None)
    wall = run.get("train_wall_s")
    recorded = isinstance(wall, (int, float))
    if recorded and "train_paused_s" not in run and estimate is not None and wall > PAUSED * estimate:
        recorded = False  # trained before pauses were left out, and paused
    train_s = float(wall) if recorded else estimate
    return RunCost(
        name=name,
        precision=run.get("precision"),
        host=run.get("host"),
        cpu=run.get("cpu"),
        steps=run.get("step"),
        s_per_step=median,
        train_min=None if train_s is None else train_s / 60,
        train_estimated=not recorded and train_s is not None,
        eval_min=eval_minutes(rec.path),
        code=code_label(run),
        model=model,
        task=run.get("task"),
        seed=run.get("seed"),
    )


def _order(rec: RunRecord) -> tuple:
    """Seed-major, then the table's task and model order (a variant right after its base model)."""
    run = rec.run or {}
    model = rec.result.model if rec.result is not None else str(run.get("model"))
    task, seed = str(run.get("task")), run.get("seed")
    trank = TASK_ORDER.index(task) if task in TASK_ORDER else len(TASK_ORDER)
    mrank = MODEL_ORDER.index(base_model(model)) if base_model(model) in MODEL_ORDER else len(MODEL_ORDER)
    return (str(seed), trank, task, mrank, model)


def to_markdown(costs: Sequence[RunCost]) -> str:
    modes = sorted({m for c in costs for m in c.eval_min})
    head = [
        "run",
        "code (start / resume)",
        "precision",
        "machine",
        "steps",
        "s/step (median)",
        "training (min)",
    ]
    head += [f"eval {m} (min)" for m in modes]
    lines = ["| " + " | ".join(head) + " |", "|---|---|---|---|" + "---:|" * (len(head) - 4)]

    def num(v: float | None, fmt: str = "{:.1f}") -> str:
        return "—" if v is None else fmt.format(v)

    for c in costs:
        train = num(c.train_min)
        machine = c.cpu or c.host or "—"
        row = [c.name, f"`{c.code}`" if c.code else "—", c.precision or "—", machine, num(c.steps, "{}")]
        row += [num(c.s_per_step, "{:.3f}")]
        row += [("~" if c.train_estimated else "") + train] + [num(c.eval_min.get(m)) for m in modes]
        lines.append("| " + " | ".join(row) + " |")
    total_train = sum(c.train_min or 0.0 for c in costs)
    totals = [sum(c.eval_min.get(m, 0.0) for c in costs) for m in modes]
    lines.append(
        "| **total** | | | | | | "
        + " | ".join(f"{v:.1f}" for v in [total_train, *totals])
        + f" |\n\n{len(costs)} runs: {(total_train + sum(totals)) / 60:.1f} h of training and evaluation"
        + " (recording demos not included; `~`: estimated from metrics.jsonl)."
    )
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class EvalSplit:
    task: str
    mode: str
    steps: int  # control steps the evaluation played (latency_ms.n)
    policy_s: float  # latency_ms.mean x steps / 1000
    worker_s: float  # wall_s x workers
    wall_s: float


def eval_splits(records: Sequence[RunRecord]) -> list[EvalSplit]:
    """One EvalSplit per evaluation file that recorded its latency, wall time and workers."""
    out = []
    for rec in records:
        for f in sorted((rec.path / "eval").glob("eval_results_*.json")):
            doc = json.loads(f.read_text())
            lat, wall = doc.get("latency_ms") or {}, doc.get("wall_s")
            workers = (doc.get("settings") or {}).get("workers")
            if not (isinstance(lat.get("mean"), (int, float)) and isinstance(lat.get("n"), int)):
                continue
            if not (isinstance(wall, (int, float)) and wall > 0 and isinstance(workers, int) and workers > 0):
                continue
            task = str(doc.get("task") or (rec.run or {}).get("task"))
            mode = f.stem.removeprefix("eval_results_")
            out.append(EvalSplit(task, mode, lat["n"], lat["mean"] * lat["n"] / 1000, wall * workers, wall))
    return out


def eval_split_table(splits: Sequence[EvalSplit]) -> str:
    """A row per (task, mode): evaluations, minutes a run, control steps a run, policy ms a step, and
    the policy's share of the workers' time."""
    head = ["task", "mode", "runs", "min a run", "control steps a run", "policy ms a step", "policy share"]
    lines = ["| " + " | ".join(head) + " |", "|---|---|" + "---:|" * (len(head) - 2)]
    for task in ordered(list({x.task for x in splits}), TASK_ORDER):
        for mode in sorted({x.mode for x in splits if x.task == task}):
            xs = [x for x in splits if x.task == task and x.mode == mode]
            steps = sum(x.steps for x in xs)
            policy, worker = sum(x.policy_s for x in xs), sum(x.worker_s for x in xs)
            minutes = sum(x.wall_s for x in xs) / 60 / len(xs)
            row = [task, mode, str(len(xs)), f"{minutes:.1f}", f"{steps / len(xs):.0f}",
                   f"{1000 * policy / steps:.1f}", f"{100 * policy / worker:.0f}%"]  # fmt: skip
            lines.append("| " + " | ".join(row) + " |")
    note = (
        "\nPolicy share: the policy's wall-clock time over every control step (eval_results' latency_ms) "
        "over the workers' time (wall_s x workers); the rest is the simulator's (physics, rendering, the "
        "frames) and the workers' start. An upper bound of the policy's CPU share: a call's latency counts "
        "the time its worker waits for a core."
    )
    return "\n".join(lines) + "\n" + note + "\n"


def by_task(costs: Sequence[RunCost], grid: set[tuple[str, str, int]] | None = None) -> str:
    """A row per task (the table's order) and the total; with a grid's cells, what is left of it."""
    modes = sorted({m for c in costs for m in c.eval_min})
    tasks = {c.task or "?" for c in costs} | ({t for _, t, _ in grid} if grid else set())
    tasks_in_order = ordered(list(tasks), TASK_ORDER)
    head = (
        ["task", "runs", "training (min a run)"] + [f"eval {m} (min a run)" for m in modes] + ["in all (h)"]
    )
    if grid is not None:
        head += ["cells left", "left (h, est.)"]
    lines = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    total_h, left_h, left_cells, unknown = 0.0, 0.0, 0, []
    done = {(c.model, c.task, c.seed) for c in costs}
    for task in tasks_in_order:
        runs = [c for c in costs if (c.task or "?") == task]
        train = [c.train_min for c in runs if c.train_min is not None]
        per_mode = [[c.eval_min[m] for c in runs if m in c.eval_min] for m in modes]
        minutes = sum(train) + sum(sum(v) for v in per_mode)
        total_h += minutes / 60
        row = [task, str(len(runs)), f"{statistics.mean(train):.1f}" if train else MISSING]
        row += [f"{statistics.mean(v):.1f}" if v else MISSING for v in per_mode]
        row += [f"{minutes / 60:.1f}" if runs else MISSING]
        if grid is not None:
            left = len({cell for cell in grid if cell[1] == task} - done)
            left_cells += left
            if train:  # a cell: the task's mean training plus each mode's mean evaluation
                cell_min = statistics.mean(train) + sum(statistics.mean(v) for v in per_mode if v)
                left_h += left * cell_min / 60
                row += [str(left), f"{left * cell_min / 60:.1f}"]
            else:
                unknown.append(task)
                row += [str(left), MISSING]
        lines.append("| " + " | ".join(row) + " |")
    total = ["**total**", str(len(costs)), ""] + [""] * len(modes) + [f"**{total_h:.1f}**"]
    if grid is not None:
        total += [str(left_cells), f"**{left_h:.1f}**" + (" + " + MISSING if unknown else "")]
    lines.append("| " + " | ".join(total) + " |")
    note = (
        "\nMinutes a run: training as run.json and metrics.jsonl record it (pauses left out), evaluation "
        "from each mode's episodes per minute; recording demos not included."
    )
    if grid is not None:
        note += " Left: the grid's cells not yet here, each at its task's mean minutes so far"
        note += f"; {', '.join(unknown)}: no cell yet, no estimate." if unknown else "."
    return "\n".join(lines) + "\n" + note + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.costs", description=__doc__.splitlines()[0]
    )
    ap.add_argument("outputs", nargs="+", help="directories holding run directories; LABEL=DIR for a variant")
    ap.add_argument("--format", choices=["md", "json"], default="md")
    ap.add_argument("--by-task", action="store_true", help="a row per task and the total (markdown)")
    ap.add_argument(
        "--grid", type=Path, default=None, help="with --by-task: a grid config; what is left of it"
    )
    ap.add_argument("--eval-split", action="store_true", help="where evaluation time goes (markdown)")
    args = ap.parse_args(argv)
    if args.grid is not None and not args.by_task:
        raise UserError(f"--grid {args.grid}: only with --by-task")
    grid = grid_cells(args.grid) if args.grid is not None else None
    sources = parse_sources(args.outputs)
    records = [r for r in load_sources(sources) if r.run is not None]
    if not records:
        raise UserError(f"{', '.join(str(d) for _, d in sources)}: no run directories (no run.json below it)")
    if args.eval_split:
        splits = eval_splits(records)
        if not splits:
            raise UserError("results: no evaluation recorded latency_ms, wall_s and settings.workers")
        sys.stdout.write(eval_split_table(splits))
        return 0
    costs = [run_cost(r) for r in sorted(records, key=_order)]
    if args.by_task:
        sys.stdout.write(by_task(costs, grid))
    elif args.format == "json":
        print(json.dumps([asdict(c) for c in costs], indent=1))
    else:
        sys.stdout.write(to_markdown(costs))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "costs"))
