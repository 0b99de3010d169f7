"""The results in the paper's layout: a row per model, the asynchronous tasks then the synchronous ones,
each kind's mean beside its tasks, one execution mode per table; and a figure with one dot per training
seed, so that the spread the seed makes is seen at a glance.

    python -m act_iace.analysis.paper_table results/table [--mode chunk25] [--train-seeds 0]
        [--grid experiments/conf/grid_table.yaml] [--figure docs/images/table_seeds.png]

A cell is a task's final-stage success (%), the mean over the model's training seeds, with the lowest and
highest seed in brackets when there are several: `58.7 (38-82)`. A kind's mean is the mean of the model's
task means over the kind's tasks, given only when the model has every task of the kind that any model
has (else `—`). The caption says which seeds and how many evaluation episodes each run played. Tasks
that are neither synchronous nor asynchronous (the transfer_cube anchor) get their own block after them.

With `--grid <config>` (a grid's sweep, as `experiments/grid.py` runs it) the table has the grid's every
task and model, those with no result yet as `—` (a task's kind from `table.TASK_KINDS`, the sim tasks'),
a kind's mean is over the tasks that have results (the header says how many of the kind's tasks that
is), and the caption counts the grid's cells that are in. Tasks of no known kind come last.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from act_iace.analysis.paired import index_results
from act_iace.analysis.plots import save_figure
from act_iace.analysis.runs import (
    RunRecord,
    grid_cells,
    load_sources,
    parse_sources,
    parse_train_seeds,
)
from act_iace.analysis.table import MISSING, MODEL_ORDER, TASK_KINDS, TASK_ORDER, mode_title, ordered
from act_iace.user_errors import UserError, run_main

KIND_BLOCKS = (("async", "async mean"), ("sync", "sync mean"), ("anchor", None), ("unknown", None))


@dataclass(frozen=True)
class PaperTable:
    mode: str | None
    models: list[str]
    blocks: list[tuple[str, list[str]]]  # (kind, tasks of that kind in the paper's order)
    rates: dict[tuple[str, str], dict[int, float]]  # (model, task) -> {training seed: success rate}
    episodes: list[int]  # distinct episode counts per run
    seeds: list[int]
    eval_seeds: tuple[int, int] | None = None  # the lowest and highest evaluation seed of any run
    grid_done: tuple[int, int] | None = None  # with a grid: (its cells with a result, its cells)


def build(
    records: Sequence[RunRecord],
    mode: str | None,
    grid: set[tuple[str, str, int]] | None = None,
) -> PaperTable:
    """The table of `records` in `mode`; with a `grid`'s cells also its tasks and models that have no
    result yet."""
    problems: list[str] = []
    results, _ = index_results(records, problems)
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    kind_of = {t: r.kind for (_, t), by_seed in results.items() for r in by_seed.values()}
    model_names = [m for m, _ in results]
    grid_done = None
    if grid is not None:
        kind_of.update({t: TASK_KINDS.get(t, "unknown") for _, t, _ in grid if t not in kind_of})
        model_names += [m for m, _, _ in grid]
        grid_done = (sum(1 for m, t, s in grid if s in results.get((m, t), {})), len(grid))
    rates = {key: {s: r.successes / r.episodes for s, r in by_seed.items() if r.episodes > 0}
             for key, by_seed in results.items()}  # fmt: skip
    tasks = ordered(list(kind_of), TASK_ORDER)
    blocks = [(k, [t for t in tasks if kind_of[t] == k]) for k, _ in KIND_BLOCKS]
    blocks = [(k, ts) for k, ts in blocks if ts]
    episodes = sorted({r.episodes for by_seed in results.values() for r in by_seed.values()})
    seeds = sorted({s for by_seed in results.values() for s in by_seed})
    models = ordered(model_names, MODEL_ORDER)
    evs = [
        int(x)
        for by_seed in results.values()
        for r in by_seed.values()
        for x in r.raw.get("eval_seeds") or []
    ]
    eval_range = (min(evs), max(evs)) if evs else None
    return PaperTable(mode, models, blocks, rates, episodes, seeds, eval_range, grid_done)


def _mean(values: Sequence[float]) -> float:
    return sum(values) / len(values)


def _cell(per_seed: dict[int, float] | None) -> str:
    if not per_seed:
        return MISSING
    vals = list(per_seed.values())
    text = f"{100 * _mean(vals):.1f}"
    return text if len(vals) == 1 else f"{text} ({100 * min(vals):.0f}-{100 * max(vals):.0f})"


def _eval_seeds(t: PaperTable) -> str:
    return "" if t.eval_seeds is None else f" (evaluation seeds {t.eval_seeds[0]}-{t.eval_seeds[1]})"


def to_markdown(t: PaperTable) -> str:
    mean_title = dict(KIND_BLOCKS)
    header, align = ["model"], ["---"]
    have = {task for (_, task), per_seed in t.rates.items() if per_seed}  # tasks some model has
    for kind, tasks in t.blocks:
        n = sum(task in have for task in tasks)
        part = f" ({n} of {len(tasks)})" if n < len(tasks) else ""
        title = mean_title[kind] and f"**{mean_title[kind]}**{part}"
        header += tasks + ([title] if title else [])
        align += ["---:"] * (len(tasks) + (1 if title else 0))
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    for m in t.models:
        row = [f"`{m}`"]
        for kind, tasks in t.blocks:
            row += [_cell(t.rates.get((m, task))) for task in tasks]
            if mean_title[kind]:
                present = [task for task in tasks if task in have]
                means = [_mean(list(t.rates[(m, k)].values())) for k in present if t.rates.get((m, k))]
                whole = means and len(means) == len(present)
                row.append(f"**{100 * _mean(means):.1f}**" if whole else MISSING)
        lines.append("| " + " | ".join(row) + " |")
    eps = (
        "-".join(str(e) for e in (t.episodes[0], t.episodes[-1]))
        if len(t.episodes) > 1
        else str(t.episodes[0])
    )
    cells = "" if t.grid_done is None else f" {t.grid_done[0]} of the grid's {t.grid_done[1]} cells are in."
    seeds = (
        f"mean over training seeds {', '.join(map(str, t.seeds))} (lowest-highest seed in brackets)"
        if len(t.seeds) > 1
        else f"training seed {t.seeds[0]}"
    )
    caption = (
        f"{mode_title(t.mode)}: final-stage success (%), {seeds}, of {eps} evaluation episodes "
        f"per run{_eval_seeds(t)}; a kind's mean (asynchronous, synchronous) over its tasks. {MISSING} = "
        f"not there yet.{cells} Wilson intervals: `python -m act_iace.analysis.table <results> --summary "
        "<modes>`."
    )
    return "\n".join(lines) + "\n\n" + caption + "\n"


def seed_dots(tables: Sequence[PaperTable], path: Path) -> None:
    """Write `seed_dots_figure(tables)` to `path` (PNG), with no window (the Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    save_figure(seed_dots_figure(tables), path)


def seed_dots_figure(tables: Sequence[PaperTable]) -> Any:
    """A matplotlib Figure: a panel per task, a row of panels per kind (asynchronous, synchronous, the
    anchor); in a panel each model's mean as a bar and each training seed as a dot, the tables' modes side
    by side (the first filled, the next hatched). A notebook shows it with its own backend."""
    import matplotlib.pyplot as plt
    from matplotlib.legend_handler import HandlerTuple
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    blocks = [(kind, ts) for kind, ts in tables[0].blocks if ts]
    models = ordered(list({m for t in tables for m in t.models}), MODEL_ORDER)
    ncols = max(len(ts) for _, ts in blocks)
    height = 2.5 * len(blocks) + 0.6  # 0.6 in for the legend on top
    fig, axes = plt.subplots(len(blocks), ncols, figsize=(2.6 * ncols, height), squeeze=False, sharey=True)
    width = 0.8 / len(tables)
    markers, hatches = "o^sD", ["", "////", "..", "xx"]
    for row, (kind, tasks) in zip(axes, blocks):
        for c, ax in enumerate(row):
            if c >= len(tasks):
                ax.axis("off")
                continue
            task = tasks[c]
            if not any(t.rates.get((m, task)) for t in tables for m in models):
                ax.text(0.5, 0.5, "not there yet", ha="center", va="center", fontsize=7, color="0.5",
                        transform=ax.transAxes)  # fmt: skip
            for j, t in enumerate(tables):
                for i, m in enumerate(models):
                    vals = [100 * v for v in t.rates.get((m, task), {}).values()]
                    if not vals:
                        continue
                    x = i + (j - (len(tables) - 1) / 2) * width
                    ax.bar(x, _mean(vals), width=0.9 * width, color=f"C{i}", alpha=0.3,
                           hatch=hatches[j % len(hatches)], edgecolor=f"C{i}", linewidth=0.5)  # fmt: skip
                    ax.scatter([x] * len(vals), vals, color=f"C{i}", marker=markers[j % len(markers)],
                               s=10, zorder=3)  # fmt: skip
            ax.set_title(f"{task} ({kind})", fontsize=8)
            ax.set_xticks(range(len(models)), models, rotation=60, ha="right", fontsize=6)
            ax.set_ylim(0, 102)
            ax.tick_params(axis="y", labelsize=7)
        row[0].set_ylabel("success (%)", fontsize=8)
    handles = [
        (Patch(facecolor="0.7", edgecolor="0.3", hatch=hatches[j % len(hatches)], linewidth=0.5),
         Line2D([], [], color="0.3", marker=markers[j % len(markers)], linestyle="", markersize=4))
        for j in range(len(tables))
    ]  # fmt: skip
    fig.legend(handles, [mode_title(t.mode) for t in tables], loc="upper center", ncol=len(tables) + 1,
               fontsize=7, frameon=False, handler_map={tuple: HandlerTuple(ndivide=None)},
               title="bar: mean over training seeds, dot: one seed", title_fontsize=7,
               alignment="center")  # fmt: skip
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.6 / height))
    return fig


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m act_iace.analysis.paper_table",
                                 description=__doc__.splitlines()[0])  # fmt: skip
    ap.add_argument("results", nargs="+", help="directories of run directories (LABEL=DIR for a variant)")
    ap.add_argument("--mode", default=None, help="comma-separated modes, a table each (chunk25,ensemble)")
    ap.add_argument("--train-seeds", default=None, help="only these training seeds, e.g. 0 or 0,1")
    ap.add_argument("--figure", type=Path, default=None, help="also write the seed-dot figure (PNG) here")
    grid_help = "a grid config: its every task and model, and how many of its cells are in"
    ap.add_argument("--grid", type=Path, default=None, help=grid_help)
    args = ap.parse_args(argv)
    train_seeds = parse_train_seeds(args.train_seeds)
    grid = grid_cells(args.grid) if args.grid is not None else None
    if grid is not None and train_seeds is not None:
        grid = {cell for cell in grid if cell[2] in train_seeds}
    modes: list[str | None] = [None] if args.mode is None else [m.strip() for m in args.mode.split(",")]
    if args.mode is not None and not all(modes):
        raise UserError(f"--mode {args.mode!r}: an empty mode")
    tables = []
    for mode in modes:
        t = build(load_sources(parse_sources(args.results, mode), mode, train_seeds), mode, grid)
        if not t.rates:
            raise UserError(f"results: no evaluated run in {', '.join(args.results)} for mode {mode}")
        tables.append(t)
    sys.stdout.write("\n".join(to_markdown(t) for t in tables))
    if args.figure is not None:
        seed_dots(tables, args.figure)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "paper_table"))
