"""Learning curves of many runs: one panel per task, one colour per model, one line per training seed.

    python -m act_iace.analysis.curves results/cpu --out docs/images/grid_curves.png [--metric val/l1]
    python -m act_iace.analysis.curves results/cpu --metric val/l1_first --format md   # values

Reads each run's `metrics.jsonl` (the trainer's log, committed with every grid cell) and plots `--metric`
(any key the trainer logs: `val/l1`, `val/l1_first` (the first chunk's error, where a reach is decided),
`val/kl`, `train/loss`, ...) against the training step. `train/*` keys are logged every few steps and are
noisy: `--smooth N` averages each point with the N-1 before it. The markdown table gives, per model and
task, the metric's value at the last logged step, the mean over seeds (and each seed's value).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from act_iace.analysis.plots import save_figure
from act_iace.analysis.runs import RunRecord, load_sources, parse_sources
from act_iace.analysis.table import MODEL_ORDER, TASK_ORDER, ordered
from act_iace.user_errors import UserError, run_main

METRICS_FILE = "metrics.jsonl"


@dataclass
class Curve:
    model: str
    task: str
    seed: int
    steps: list[int]
    values: list[float]


def metrics_rows(path: Path) -> Iterator[tuple[int, dict[str, Any]]]:
    """(line number, row) of every non-empty line of a metrics.jsonl; a line that is not a JSON object with
    an integer 'step' is a UserError naming the file and line."""
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as e:
            raise UserError(f"{path}: line {i}: not JSON ({e.msg})") from None
        if not isinstance(row, dict) or not isinstance(row.get("step"), int):
            raise UserError(f"{path}: line {i}: expected an object with an integer 'step'")
        yield i, row


def read_curve(path: Path, metric: str) -> tuple[list[int], list[float]]:
    """(steps, values) of `metric` in one metrics.jsonl, in file order (see `metrics_rows` for errors).
    Non-finite values are kept (a diverged run shows as a gap, not as a fit)."""
    steps: list[int] = []
    values: list[float] = []
    for i, row in metrics_rows(path):
        if metric in row:
            value = row[metric]
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise UserError(f"{path}: line {i}: {metric}: expected a number, got {value!r}")
            steps.append(row["step"])
            values.append(float(value))
    return steps, values


def smooth(values: Sequence[float], n: int) -> list[float]:
    """Trailing mean over up to `n` points (n <= 1: unchanged)."""
    if n <= 1:
        return list(values)
    return [sum(values[max(0, i - n + 1) : i + 1]) / (i - max(0, i - n + 1) + 1) for i in range(len(values))]


def load_curves(records: Sequence[RunRecord], metric: str) -> tuple[list[Curve], list[str]]:
    """The curve of every run that has `metric` in its metrics.jsonl, and a line per run skipped."""
    curves: list[Curve] = []
    skipped: list[str] = []
    for rec in records:
        run = rec.run or {}
        model, task, seed = run.get("model"), run.get("task"), run.get("seed")
        if rec.result is not None:  # a labelled variant's name (``iace_split[capmatch]``) is the result's
            model, task, seed = rec.result.model, rec.result.task, rec.result.seed
        if not (isinstance(model, str) and isinstance(task, str) and isinstance(seed, int)):
            skipped.append(f"{rec.path}: no model/task/seed in run.json")
            continue
        path = rec.path / METRICS_FILE
        if not path.is_file():
            skipped.append(f"{path}: missing")
            continue
        steps, values = read_curve(path, metric)
        if not steps:
            skipped.append(f"{path}: no {metric!r} logged")
            continue
        curves.append(Curve(model, task, seed, steps, values))
    return curves, skipped


def final_values(curves: Sequence[Curve]) -> dict[tuple[str, str], list[tuple[int, float]]]:
    """(model, task) -> [(seed, value at the run's last logged step)], seeds sorted."""
    out: dict[tuple[str, str], list[tuple[int, float]]] = defaultdict(list)
    for c in curves:
        out[(c.model, c.task)].append((c.seed, c.values[-1]))
    return {k: sorted(v) for k, v in out.items()}


def to_markdown(curves: Sequence[Curve], metric: str) -> str:
    finals = final_values(curves)
    tasks = ordered({t for _, t in finals}, TASK_ORDER)
    models = ordered({m for m, _ in finals}, MODEL_ORDER)
    lines = [
        f"`{metric}` at each run's last logged step: mean over training seeds (each seed's value).",
        "",
        "| model | " + " | ".join(tasks) + " |",
        "|---|" + "---:|" * len(tasks),
    ]
    for m in models:
        row = [f"`{m}`"]
        for t in tasks:
            vals = finals.get((m, t))
            if not vals:
                row.append("—")
                continue
            mean = sum(v for _, v in vals) / len(vals)
            each = ", ".join(f"s{s} {v:.4g}" for s, v in vals)
            row.append(f"{mean:.4g} ({each})")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def curves_figure(curves: Sequence[Curve], metric: str, smooth_n: int = 1, log_y: bool = False) -> Any:
    """A matplotlib Figure: a panel per task, a colour per model, a line style per seed."""
    import matplotlib.pyplot as plt

    tasks = ordered({c.task for c in curves}, TASK_ORDER)
    models = ordered({c.model for c in curves}, MODEL_ORDER)
    colours = {m: plt.get_cmap("tab10")(i % 10) for i, m in enumerate(models)}
    styles = ["-", "--", ":", "-."]
    cols = min(3, len(tasks))
    rows = math.ceil(len(tasks) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.4 * rows), squeeze=False)
    for ax, task in zip(axes.flat, tasks, strict=False):
        for c in sorted((c for c in curves if c.task == task), key=lambda c: (models.index(c.model), c.seed)):
            ax.plot(
                c.steps,
                smooth(c.values, smooth_n),
                color=colours[c.model],
                linestyle=styles[c.seed % len(styles)],
                label=f"{c.model} s{c.seed}",
            )
        ax.set_title(task)
        ax.set_xlabel("training step")
        ax.set_ylabel(metric)
        if log_y:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(tasks) :]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.curves", description=__doc__.splitlines()[0]
    )
    ap.add_argument("outputs", nargs="+", help="directories holding run directories; LABEL=DIR for a variant")
    ap.add_argument("--metric", default="val/l1", help="a key of metrics.jsonl (default val/l1)")
    ap.add_argument("--out", type=Path, default=None, help="write the figure here (.png, .pdf, .svg)")
    ap.add_argument("--format", choices=["md"], default=None, help="print the last values as a table")
    ap.add_argument("--smooth", type=int, default=1, help="trailing mean over N logged points (default 1)")
    ap.add_argument("--log-y", action="store_true", help="logarithmic y axis")
    args = ap.parse_args(argv)
    if args.smooth < 1:
        raise UserError(f"--smooth: expected a positive integer, got {args.smooth}")
    if args.out is None and args.format is None:
        raise UserError("nothing to do: give --out FILE (the figure) and/or --format md (the values)")
    if args.out is not None and args.out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise UserError(f"--out: {args.out}: expected a .png, .pdf or .svg file")
    sources = parse_sources(args.outputs)
    records = load_sources(sources)
    curves, skipped = load_curves(records, args.metric)
    for line in skipped:
        print(f"warning: {line}", file=sys.stderr)
    if not curves:
        dirs = ", ".join(str(d) for _, d in sources)
        raise UserError(f"{dirs}: no run with {args.metric!r} in its {METRICS_FILE}")
    if args.format == "md":
        sys.stdout.write(to_markdown(curves, args.metric))
    if args.out is not None:
        import matplotlib

        matplotlib.use("Agg")  # a file, never a window (a notebook calls curves_figure with its own backend)
        save_figure(curves_figure(curves, args.metric, args.smooth, args.log_y), args.out)
        print(f"wrote {args.out} ({len(curves)} runs, {len({c.task for c in curves})} tasks)")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "curves"))
