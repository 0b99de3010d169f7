"""Success against training length, raw and averaged weights: the training-length experiment's tables and
figure (experiments/conf/grid_length.yaml; docs/results.md, "Training length").

    python -m act_iace.analysis.length results/length results/length-1x results/table \
        [--task handover_can] [--models act,iace_split] [--mode chunk25,ensemble] [--format md|json]
        [--figure docs/images/length_seeds.png]

A *point* is one evaluation of one training run: its model and training seed, the schedule the run trained
to (run.json's `total_steps`: 3400 in the `cpu` profile, 13600 stretched 4x), the step of the checkpoint
(`last` is the schedule's end; `step_006800` a snapshot, read from `eval/snapshots/<checkpoint>/`), its
weights (`raw`, or their EMA: a mode tag ending in `_ema`) and the execution mode. A *length* is
"step / schedule": `3400 / 3400` is the profile as it is; `3400 / 13600` is as many steps into the 4x
schedule, whose learning rate has not decayed yet, so it is another point.

Per execution mode, three tables:
- **Success**: per model, weights and length, the mean final-stage success (%) over the training seeds,
  each seed's beside it.
- **Spread**: the variance of the seeds' success over the binomial variance one run's episodes give at
  the seeds' pooled rate (`seed_power`'s measure: about 1 when the seed does not matter), and the
  chi-square p that the seeds' rates are equal (scipy.stats.chi2_contingency).
- **Comparison**: the second model of `--models` minus the first, training runs as the unit: per training
  seed the difference of the two runs' success over the evaluation seeds both played, the mean of those,
  Student's t interval and the exact sign-flip p (`stats.sign_flip_p`; with 3 seeds it cannot go below
  0.25).

Several sources may hold the same point (results/table's 1x cells, and the 1x arm trained again with an
EMA beside its raw weights): the first source given wins, and a warning says whether their episodes agree.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from act_iace.analysis.paired import outcomes
from act_iace.analysis.plots import save_figure
from act_iace.analysis.runs import EvalResult, parse_eval_results
from act_iace.analysis.stats import mean_interval, seed_variance_ratio, sign_flip_p
from act_iace.analysis.table import mode_title
from act_iace.user_errors import UserError, run_main

WEIGHTS = ("raw", "ema")


@dataclass(frozen=True, order=True)
class Length:
    step: int
    schedule: int

    @property
    def label(self) -> str:
        return f"{self.step} / {self.schedule}"


@dataclass(frozen=True)
class Point:
    model: str
    mode: str  # the execution's tag: chunk25, ensemble
    weights: str  # raw | ema
    length: Length
    seed: int  # the training seed


def _checkpoint_step(name: str, run: dict) -> int | None:
    if name == "last":
        step = run.get("step")
        return step if isinstance(step, int) else None
    if name.startswith("step_") and name[5:].isdigit():
        return int(name[5:])
    return None  # best, top/...: not a point along the schedule


def _split_tag(tag: str) -> tuple[str, str]:
    return (tag.removesuffix("_ema"), "ema") if tag.endswith("_ema") else (tag, "raw")


def read_points(root: Path, task: str, warnings: list[str]) -> dict[Point, EvalResult]:
    """Every point of `task` under `root` (run directories found by their run.json)."""
    points: dict[Point, EvalResult] = {}
    for run_file in sorted(root.rglob("run.json")):
        run_dir = run_file.parent
        try:
            run = json.loads(run_file.read_text())
        except (OSError, json.JSONDecodeError) as e:
            warnings.append(f"{run_file}: unreadable JSON ({e})")
            continue
        if run.get("task") != task or run.get("status") != "complete":
            continue
        schedule = run.get("total_steps", run.get("step"))
        files = [(f, None) for f in sorted((run_dir / "eval").glob("eval_results_*.json"))]
        files += [
            (f, f.parent.name) for f in sorted((run_dir / "eval" / "snapshots").glob("*/eval_results_*.json"))
        ]
        for path, snapshot in files:
            mode, weights = _split_tag(path.stem.removeprefix("eval_results_"))
            try:
                r = parse_eval_results(json.loads(path.read_text()), str(path))
            except (OSError, ValueError) as e:
                warnings.append(str(e))
                continue
            if r.raw.get("weights", "raw") != weights:
                warnings.append(f"{path}: weights {r.raw.get('weights')!r}, but the file name says {weights}")
                continue
            if snapshot is not None and r.checkpoint != snapshot:
                warnings.append(f"{path}: checkpoint {r.checkpoint!r}, but it is kept as {snapshot}")
                continue
            step = _checkpoint_step(r.checkpoint, run)
            if step is None or not isinstance(schedule, int):
                continue
            point = Point(r.model, mode, weights, Length(step, schedule), r.seed)
            if point in points:
                warnings.append(f"{path}: {point} twice under {root}; the first kept")
                continue
            points[point] = r
    return points


def merge(sources: Sequence[dict[Point, EvalResult]], warnings: list[str]) -> dict[Point, EvalResult]:
    """The sources' points, the first source's where several have one (a warning says if they differ)."""
    merged: dict[Point, EvalResult] = {}
    for points in sources:
        for point, r in points.items():
            if point not in merged:
                merged[point] = r
                continue
            kept = merged[point]
            same = outcomes(kept) == outcomes(r) and kept.successes == r.successes
            p = point
            warnings.append(
                f"{p.model} s{p.seed} {p.mode} {p.weights} at {p.length.label}: in two sources, "
                + (
                    "the same episodes"
                    if same
                    else f"{kept.successes} vs {r.successes} successes; the first kept"
                )
            )
    return merged


@dataclass
class Cell:
    """One (model, mode, weights, length): its seeds' success rates."""

    model: str
    mode: str
    weights: str
    length: str
    seeds: list[int]
    rates: list[float]
    episodes: int
    mean: float
    ratio: float  # between-seed variance / binomial variance (nan with fewer than 2 seeds or p in {0, 1})
    chi2_p: float  # nan with fewer than 2 seeds


@dataclass
class Comparison:
    mode: str
    weights: str
    length: str
    seeds: list[int]
    diffs: list[float]  # per training seed: the second model minus the first, over shared evaluation seeds
    mean: float
    lo: float
    hi: float
    p: float


def _cell(point: Point, results: dict[int, EvalResult]) -> Cell:
    seeds = sorted(results)
    succ = [results[s].successes for s in seeds]
    eps = [results[s].episodes for s in seeds]
    rates = [k / n for k, n in zip(succ, eps)]
    ratio, chi2_p = seed_variance_ratio(succ, eps) if len(seeds) >= 2 else (math.nan, math.nan)
    return Cell(point.model, point.mode, point.weights, point.length.label, seeds, rates, min(eps),
                float(np.mean(rates)), ratio, chi2_p)  # fmt: skip


def _diff(a: EvalResult, b: EvalResult) -> float:
    """b's success minus a's over the evaluation seeds both played (their rates without outcomes)."""
    oa, ob = outcomes(a), outcomes(b)
    if oa is None or ob is None:
        return b.successes / b.episodes - a.successes / a.episodes
    shared = sorted(set(oa) & set(ob))
    if not shared:
        return math.nan
    return (sum(ob[s] for s in shared) - sum(oa[s] for s in shared)) / len(shared)


@dataclass
class LengthReport:
    task: str
    models: list[str]
    modes: list[str]
    lengths: list[str]
    cells: list[Cell]
    comparisons: list[Comparison]
    warnings: list[str]


def build(points: dict[Point, EvalResult], task: str, models: Sequence[str], modes: Sequence[str] | None,
          warnings: list[str]) -> LengthReport:  # fmt: skip
    groups: dict[tuple[str, str, str, Length], dict[int, EvalResult]] = defaultdict(dict)
    for p, r in points.items():
        if p.model in models and (modes is None or p.mode in modes):
            groups[(p.model, p.mode, p.weights, p.length)][p.seed] = r
    found_modes = (
        sorted({k[1] for k in groups})
        if modes is None
        else [m for m in modes if any(k[1] == m for k in groups)]
    )
    lengths = sorted({k[3] for k in groups})
    cells = []
    for mode in found_modes:
        for model in models:
            for weights in WEIGHTS:
                for length in lengths:
                    results = groups.get((model, mode, weights, length))
                    if results:
                        cells.append(_cell(Point(model, mode, weights, length, -1), results))
    comparisons = []
    if len(models) == 2:
        first, second = models
        for mode in found_modes:
            for weights in WEIGHTS:
                for length in lengths:
                    a, b = (
                        groups.get((first, mode, weights, length), {}),
                        groups.get((second, mode, weights, length), {}),
                    )
                    seeds = sorted(set(a) & set(b))
                    if not seeds:
                        continue
                    diffs = [_diff(a[s], b[s]) for s in seeds]
                    lo, hi = mean_interval(diffs)
                    mean = float(np.mean(diffs))
                    comparisons.append(
                        Comparison(
                            mode, weights, length.label, seeds, diffs, mean, lo, hi, sign_flip_p(diffs)
                        )
                    )
    return LengthReport(
        task, list(models), found_modes, [x.label for x in lengths], cells, comparisons, warnings
    )


def _pct(x: float, signed: bool = False) -> str:
    return "—" if math.isnan(x) else (f"{100 * x:+.1f}" if signed else f"{100 * x:.1f}")


def to_markdown(rep: LengthReport) -> str:
    out = []
    for mode in rep.modes:
        title = mode_title(mode)
        mine = [c for c in rep.cells if c.mode == mode]
        head = "| model | weights | " + " | ".join(rep.lengths) + " |"
        rule = "|---|---|" + "---:|" * len(rep.lengths)
        success, spread = [head, rule], [head, rule]
        for model in rep.models:
            for weights in WEIGHTS:
                row = {c.length: c for c in mine if c.model == model and c.weights == weights}
                if not row:
                    continue

                def seeds(c: Cell) -> str:
                    return ", ".join(f"{100 * r:.0f}" for r in c.rates)

                s_cells = [f"{_pct(row[x].mean)} ({seeds(row[x])})" if x in row else "—" for x in rep.lengths]
                v_cells = [
                    "—"
                    if x not in row or math.isnan(row[x].ratio)
                    else f"{row[x].ratio:.1f} (p {row[x].chi2_p:.2g})"
                    for x in rep.lengths
                ]
                success.append(f"| `{model}` | {weights} | " + " | ".join(s_cells) + " |")
                spread.append(f"| `{model}` | {weights} | " + " | ".join(v_cells) + " |")
        episodes = sorted({c.episodes for c in mine})
        seeds_all = sorted({s for c in mine for s in c.seeds})
        out += [f"**Success by training length** ({rep.task}, {title}): final-stage success (%), mean over "
                f"training seeds {', '.join(map(str, seeds_all))} (each seed's in brackets), "
                f"{'/'.join(map(str, episodes))} evaluation episodes a run; a length is step / schedule.", "",
                *success, "",
                f"**Spread over training seeds** ({rep.task}, {title}): variance of the seeds' success over "
                "the binomial variance of one run's episodes (about 1 when the seed does not matter), and "
                "the chi-square p that the seeds' rates are equal.", "", *spread, ""]  # fmt: skip
        comps = [c for c in rep.comparisons if c.mode == mode]
        if comps:
            first, second = rep.models
            out += [f"**`{second}` minus `{first}`** ({rep.task}, {title}), training runs as the unit: per "
                    "seed, the difference over the evaluation episodes both runs played (points); the mean, "
                    "its Student's t 95% interval and the exact sign-flip p.", "",
                    "| weights | length | seeds | per seed | mean | 95% interval | sign-flip p |",
                    "|---|---|---:|---|---:|---|---:|"]  # fmt: skip
            for c in comps:
                per = ", ".join(_pct(d, signed=True) for d in c.diffs)
                ci = "—" if math.isnan(c.lo) else f"[{_pct(c.lo, True)}, {_pct(c.hi, True)}]"
                row = [c.weights, c.length, str(len(c.seeds)), per, _pct(c.mean, True), ci, f"{c.p:.2f}"]
                out.append("| " + " | ".join(row) + " |")
            out.append("")
    return "\n".join(out)


def figure(rep: LengthReport, path: Path) -> None:
    """A panel per (mode, weights): success against length, a dot per training seed, a line through means."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        (m, w) for m in rep.modes for w in WEIGHTS if any(c.mode == m and c.weights == w for c in rep.cells)
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(3.2 * len(panels), 3.0), squeeze=False, sharey=True)
    x_of = {label: i for i, label in enumerate(rep.lengths)}
    for ax, (mode, weights) in zip(axes[0], panels):
        for i, model in enumerate(rep.models):
            cells = [c for c in rep.cells if c.mode == mode and c.weights == weights and c.model == model]
            offset = (i - (len(rep.models) - 1) / 2) * 0.12
            xs = [x_of[c.length] + offset for c in cells]
            ax.plot(xs, [100 * c.mean for c in cells], color=f"C{i}", lw=1, label=model)
            for x, c in zip(xs, cells):
                ax.scatter([x] * len(c.rates), [100 * r for r in c.rates], color=f"C{i}", s=14, zorder=3)
        ax.set_title(f"{rep.task}, {mode_title(mode)}, {weights}", fontsize=8)
        ax.set_xticks(range(len(rep.lengths)), rep.lengths, rotation=30, ha="right", fontsize=7)
        ax.set_ylim(0, 102)
        ax.tick_params(axis="y", labelsize=7)
    axes[0][0].set_ylabel("success (%)", fontsize=8)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _finite(x: object) -> object:
    """NaN (no estimate) as null, so that the JSON is standard."""
    if isinstance(x, float):
        return None if math.isnan(x) else x
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_finite(v) for v in x]
    return x


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.length", description=__doc__.splitlines()[0]
    )
    ap.add_argument("results", nargs="+", type=Path, help="directories of run directories; the first wins")
    ap.add_argument("--task", default="handover_can")
    ap.add_argument("--models", default="act,iace_split", help="comma-separated; with two, their comparison")
    ap.add_argument(
        "--mode", default=None, help="comma-separated modes (chunk25,ensemble); default: all found"
    )
    ap.add_argument("--format", choices=["md", "json"], default="md")
    ap.add_argument("--figure", type=Path, default=None, help="also write the seed-dot figure (PNG) here")
    args = ap.parse_args(argv)
    models = [m.strip() for m in args.models.split(",") if m.strip()]
    if not models or len(set(models)) < len(models):
        raise UserError(f"--models {args.models!r}: give distinct model names")
    modes = None if args.mode is None else [m.strip() for m in args.mode.split(",")]
    if modes is not None and not all(modes):
        raise UserError(f"--mode {args.mode!r}: an empty mode")
    for d in args.results:
        if not d.is_dir():
            raise UserError(f"{d}: not a directory")
    warnings: list[str] = []
    points = merge([read_points(d, args.task, warnings) for d in args.results], warnings)
    rep = build(points, args.task, models, modes, warnings)
    if not rep.cells:
        names = ", ".join(str(d) for d in args.results)
        raise UserError(f"{names}: no evaluated {args.task} runs of {', '.join(models)}")
    for w in warnings:
        print(f"warning: {w}", file=sys.stderr)
    if args.format == "json":
        print(json.dumps(_finite(asdict(rep)), indent=1))
    else:
        sys.stdout.write(to_markdown(rep))
    if args.figure is not None:
        figure(rep, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "length"))
