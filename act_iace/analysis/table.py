"""The paper-style results table (Table I): models x (task, stage), async tasks above sync ones.

    python -m act_iace.analysis.table outputs/ [--format md|latex|csv] [--out FILE] [--checkpoint best]
    python -m act_iace.analysis.table results/cpu --mode ensemble        # eval/eval_results_ensemble.json
    python -m act_iace.analysis.table results/cpu capmatch=results/cpu-capmatch   # a labelled variant
    python -m act_iace.analysis.table results/cpu --summary chunk25,ensemble [--capacity FILE]

Cell = mean over training seeds of the per-seed success rate (%), with the Wilson 95% interval of the
episode counts pooled over seeds. A cell with no evaluated run is shown as missing ("—"), never as 0.
`--mode TAG` reads each run's `eval/eval_results_<TAG>.json` (a run without one is missing); without it,
the primary `eval/eval_results.json`. The caption names the execution the results record and the training
precision of the runs (run.json `precision`: bf16 or fp32 depends on the CPU, so a grid run on several
machines can mix them; the caption then names which runs used which). A directory
given as `LABEL=DIR` shows its models as `<model>[LABEL]` rows (act_iace.analysis.runs.load_sources).

`--summary MODES` is the README's view: one row per model and, for each task and each mode (comma-separated
tags), only the task's overall success (its last column), so several execution modes sit side by side. A
cell with fewer training seeds than the most any cell has says how many. `--capacity FILE` adds each
model's parameters and training GFLOP per step from `python -m act_iace.bench capacity --format json`.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import re
import sys
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from act_iace.analysis.runs import (
    EvalResult,
    RunRecord,
    base_model,
    load_sources,
    parse_sources,
    parse_train_seeds,
    results_name,
)
from act_iace.analysis.stats import CellStats, pool_seeds
from act_iace.user_errors import UserError, run_main

MODEL_ORDER = ("act", "iace_single", "iace_split", "noiace_single", "noiace_split")
# The kind of each sim task (sim_envs.TASKS declares it; tests/analysis/test_paper_table.py keeps the two
# equal), for a task that has no result yet to say it: the paper's division, asynchronous or synchronous.
TASK_KINDS = {
    "fold_towel": "async", "handover_bag": "async", "hit_hammer": "async", "handover_can": "async",
    "open_lid": "sync", "open_toolbox": "sync", "lift_place_towel": "sync", "lift_board": "sync",
    "transfer_cube": "anchor", "insertion": "anchor",
}  # fmt: skip
TASK_ORDER = tuple(TASK_KINDS)  # the paper's order: asynchronous, synchronous, then the anchors
KIND_ORDER = ("async", "sync", "anchor", "unknown")
KIND_TITLES = {"async": "Asynchronous tasks", "sync": "Synchronous tasks", "anchor": "Anchor tasks (ACT sim)"}
MISSING = "—"
UNRECORDED = "precision not recorded"  # a run.json without "precision" (runs from before it was written)
SUCCESS = "success"  # the extra column when overall success is not simply the last stage


@dataclass
class TaskColumns:
    task: str
    kind: str
    columns: list[str]  # stage names, maybe followed by SUCCESS


@dataclass
class ResultsTable:
    models: list[str]
    tasks: list[TaskColumns]
    cells: dict[tuple[str, str, str], CellStats]  # (model, task, column) -> stats
    episodes: list[int]  # distinct per-run episode counts
    seeds: list[int]  # distinct training seeds
    checkpoints: list[str]
    problems: list[str] = field(default_factory=list)
    executions: list[str] = field(default_factory=list)  # execution_label of every result used
    mode: str | None = None  # the results file read: eval_results_<mode>.json (None: eval_results.json)
    precisions: dict[str, list[str]] = field(default_factory=dict)  # run.json precision -> "model/task sN"

    def cell(self, model: str, task: str, column: str) -> CellStats | None:
        return self.cells.get((model, task, column))

    def caption(self, missing: str = MISSING) -> str:
        source = "eval_results.json" if self.mode is None else f"eval_results_{self.mode}.json"
        return (
            f"Success rate (%): mean over {len(self.seeds)} training seed(s) "
            f"({', '.join(map(str, self.seeds))}) of {_span(self.episodes)} evaluation episodes each "
            f"(checkpoint: {', '.join(self.checkpoints) or MISSING}; execution: "
            f"{'; '.join(self.executions) or 'unknown'}, from {source}); [95% Wilson interval from the "
            f"episodes pooled over seeds]{self.precision_note()}. {missing} = not evaluated."
        )

    def precision_note(self) -> str:
        """The caption's "; trained in bf16"; when runs differ, the most common precision with its count and
        each other with the runs that used it (or their count, beyond four). Empty if none is recorded."""
        if set(self.precisions) <= {UNRECORDED}:
            return ""
        if len(self.precisions) == 1:
            return f"; trained in {next(iter(self.precisions))}"
        parts = []
        for prec, runs in sorted(self.precisions.items(), key=lambda kv: (-len(kv[1]), kv[0])):
            named = ", ".join(runs) if len(runs) <= 4 else f"{len(runs)} runs"
            parts.append(f"{prec} ({named})" if parts else f"{prec} ({len(runs)} runs)")
        return "; trained in " + ", ".join(parts)


def _span(values: Iterable[int]) -> str:
    """The range of per-run episode counts: 25, or 25-100."""
    values = list(values)
    lo, hi = min(values, default=0), max(values, default=0)
    return str(lo) if lo == hi else f"{lo}-{hi}"


def execution_label(raw: dict) -> str:
    """How an eval_results.json document says its episodes were executed, in words."""
    ex = raw.get("execution")
    if not isinstance(ex, dict) or "mode" not in ex:
        return "not recorded"
    if ex["mode"] == "ensemble":
        return f"temporal ensembling (k={ex.get('k')})"
    if ex["mode"] == "chunk":
        steps = ex.get("chunk_steps")
        return f"chunked, a new chunk every {steps} steps" if steps else "chunked, whole chunks"
    return str(ex["mode"])


def ordered(values: Sequence[str], known: Sequence[str]) -> list[str]:
    """Known names in `known`'s order, a variant (``name[label]``) right after its base name."""
    rank = {v: i for i, v in enumerate(known)}
    return sorted(set(values), key=lambda v: (rank.get(base_model(v), len(rank)), base_model(v), v))


def _count(r: EvalResult, column: str) -> int:
    return r.successes if column == SUCCESS else r.stage_successes[column]


def build_table(
    records: Sequence[RunRecord | EvalResult], checkpoint: str | None = None, mode: str | None = None
) -> ResultsTable:
    """Group results by (model, task) cell; problems (bad runs, duplicates, stage mismatch) are listed.
    `mode` only labels the caption: the records were loaded with it (act_iace.analysis.runs)."""
    problems: list[str] = []
    results: list[tuple[str, EvalResult, str | None]] = []  # (path, result, run.json precision)
    for rec in records:
        if isinstance(rec, EvalResult):
            results.append(("(given)", rec, None))
            continue
        problems.extend(rec.problems)
        if rec.result is None:
            if rec.status is not None:
                problems.append(f"{rec.path}: status {rec.status!r}, not evaluated (no {rec.results_file})")
            continue
        if rec.status not in (None, "complete"):  # e.g. a run stopped at a time limit: used, but said
            problems.append(f"{rec.path}: evaluated although run.json status is {rec.status!r}")
        precision = None if rec.run is None else str(rec.run.get("precision") or UNRECORDED)
        results.append((str(rec.path), rec.result, precision))
    if checkpoint is not None:
        results = [x for x in results if x[1].checkpoint == checkpoint]

    by_key: dict[tuple[str, str, int], list[tuple[str, EvalResult, str | None]]] = defaultdict(list)
    for x in results:
        by_key[(x[1].model, x[1].task, x[1].seed)].append(x)
    kept: list[EvalResult] = []
    precision_of: dict[tuple[str, str, int], str] = {}  # (model, task, seed) of a kept run -> its precision
    for (model, task, seed), group in sorted(by_key.items()):
        if len(group) > 1:  # which one is right is not ours to guess
            paths = ", ".join(p for p, _, _ in group)
            problems.append(
                f"{model}/{task} seed {seed}: {len(group)} evaluated runs ({paths}); all excluded "
                "(a variant's directory can be labelled: LABEL=DIR)"
            )
            continue
        _, result, precision = group[0]
        kept.append(result)
        if precision is not None:
            precision_of[(model, task, seed)] = precision

    stages_of: dict[str, list[str]] = {}
    kind_of: dict[str, str] = {}
    usable: list[EvalResult] = []
    for r in kept:
        if r.task not in stages_of:
            stages_of[r.task], kind_of[r.task] = r.stages, r.kind
        if r.stages != stages_of[r.task] or r.kind != kind_of[r.task]:
            problems.append(
                f"{r.model}/{r.task} seed {r.seed}: stages {r.stages} ({r.kind}) differ from "
                f"{stages_of[r.task]} ({kind_of[r.task]}) of other runs; excluded"
            )
            continue
        usable.append(r)

    tasks: list[TaskColumns] = []
    for task in ordered(stages_of, TASK_ORDER):
        cols = list(stages_of[task])
        rs = [r for r in usable if r.task == task]
        if not cols or any(r.successes != r.stage_successes[cols[-1]] for r in rs):
            cols.append(SUCCESS)
        tasks.append(TaskColumns(task, kind_of[task], cols))
    kind_rank = {k: i for i, k in enumerate(KIND_ORDER)}
    tasks.sort(key=lambda t: kind_rank.get(t.kind, len(kind_rank)))  # stable: keeps TASK_ORDER within

    precisions: dict[str, list[str]] = defaultdict(list)
    for r in usable:
        if (r.model, r.task, r.seed) in precision_of:
            precisions[precision_of[(r.model, r.task, r.seed)]].append(f"{r.model}/{r.task} s{r.seed}")
    cells: dict[tuple[str, str, str], CellStats] = {}
    grouped: dict[tuple[str, str], list[EvalResult]] = defaultdict(list)
    for r in usable:
        grouped[(r.model, r.task)].append(r)
    for t in tasks:
        for (model, task), rs in grouped.items():
            if task == t.task:
                for col in t.columns:
                    cells[(model, task, col)] = pool_seeds([(_count(r, col), r.episodes) for r in rs])
    return ResultsTable(
        models=ordered([r.model for r in usable] + list(MODEL_ORDER), MODEL_ORDER),
        tasks=tasks,
        cells=cells,
        episodes=sorted({r.episodes for r in usable}),
        seeds=sorted({r.seed for r in usable}),
        checkpoints=sorted({r.checkpoint for r in usable}),
        problems=problems,
        executions=sorted({execution_label(r.raw) for r in usable}),
        mode=mode,
        precisions=dict(precisions),
    )


def format_cell(c: CellStats | None) -> str:
    if c is None:
        return MISSING
    return f"{100 * c.mean:.1f} [{100 * c.lo:.1f}, {100 * c.hi:.1f}]"


def _blocks(table: ResultsTable) -> list[tuple[str, list[TaskColumns]]]:
    out = []
    for kind in ordered([t.kind for t in table.tasks], KIND_ORDER):
        out.append((KIND_TITLES.get(kind, f"{kind} tasks"), [t for t in table.tasks if t.kind == kind]))
    return out


def to_markdown(table: ResultsTable) -> str:
    lines = [f"**Table.** {table.caption()}", ""]
    for title, tasks in _blocks(table):
        header = ["model"] + [f"{t.task}: {c}" for t in tasks for c in t.columns]
        lines += [f"*{title}*", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for m in table.models:
            row = [m] + [format_cell(table.cell(m, t.task, c)) for t in tasks for c in t.columns]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


def _tex(s: str) -> str:
    return s.replace("\\", r"\textbackslash{}").replace("_", r"\_").replace("%", r"\%").replace("&", r"\&")


def to_latex(table: ResultsTable) -> str:
    """A `table*` with one tabular per block (async, sync, anchors); needs `\\usepackage{booktabs}`."""
    out = [r"\begin{table*}[t]", r"\centering", rf"\caption{{{_tex(table.caption(missing='--'))}}}"]
    for title, tasks in _blocks(table):
        ncol = sum(len(t.columns) for t in tasks)
        out += [
            rf"\begin{{tabular}}{{l{'c' * ncol}}}",
            r"\toprule",
            rf"\multicolumn{{{ncol + 1}}}{{l}}{{{title}}} \\",
        ]
        out.append(
            " & ".join([""] + [rf"\multicolumn{{{len(t.columns)}}}{{c}}{{{_tex(t.task)}}}" for t in tasks])
            + r" \\"
        )
        out.append(" & ".join(["model"] + [_tex(c) for t in tasks for c in t.columns]) + r" \\")
        out.append(r"\midrule")
        for m in table.models:
            cells = []
            for t in tasks:
                for c in t.columns:
                    s = table.cell(m, t.task, c)
                    cells.append(
                        "--"
                        if s is None
                        else f"{100 * s.mean:.1f} \\tiny[{100 * s.lo:.0f}, {100 * s.hi:.0f}]"
                    )
            out.append(" & ".join([_tex(m)] + cells) + r" \\")
        out += [r"\bottomrule", r"\end{tabular}", r"\par\medskip"]
    out.append(r"\end{table*}")
    return "\n".join(out) + "\n"


def to_csv(table: ResultsTable) -> str:
    """Long format, one row per (model, task, column); empty numbers for missing cells."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        ["kind", "task", "stage", "model", "mean_pct", "lo_pct", "hi_pct", "successes", "episodes", "seeds"]
    )
    for t in table.tasks:
        for c in t.columns:
            for m in table.models:
                s = table.cell(m, t.task, c)
                nums = (
                    ["", "", "", "", "", ""]
                    if s is None
                    else [
                        f"{100 * s.mean:.2f}",
                        f"{100 * s.lo:.2f}",
                        f"{100 * s.hi:.2f}",
                        s.successes,
                        s.episodes,
                        s.seeds,
                    ]
                )
                w.writerow([t.kind, t.task, c, m, *nums])
    return buf.getvalue()


def mode_title(tag: str | None) -> str:
    """A column title for a results mode: `chunk25` -> "chunked (25)", `ensemble` -> "ensembled"."""
    if tag is None:
        return "primary"
    if tag == "ensemble":
        return "ensembled"
    m = re.fullmatch(r"chunk(\d*)", tag)
    if m:
        return f"chunked ({m.group(1)})" if m.group(1) else "chunked"
    return tag


def read_capacity(path: Path) -> tuple[str, dict[str, tuple[float, float]]]:
    """`bench capacity --format json` output -> (profile, {row name: (params, train FLOPs per step)})."""
    try:
        doc = json.loads(path.read_text())
        rows = {
            str(r["name"]): (float(r["params"]["total"]), float(r["train_flops_per_step"]))
            for r in doc["rows"]
        }
        return str(doc.get("profile", "?")), rows
    except FileNotFoundError:
        raise UserError(f"--capacity {path}: no such file") from None
    except (ValueError, KeyError, TypeError) as e:
        raise UserError(
            f"--capacity {path}: not the JSON of `python -m act_iace.bench capacity --format json` "
            f"(rows[].name, params.total, train_flops_per_step): {type(e).__name__} {e}"
        ) from None


def to_summary(
    tables: Sequence[tuple[str | None, ResultsTable]],
    capacity: tuple[str, dict[str, tuple[float, float]]] | None = None,
    caption: bool = True,
) -> str:
    """One markdown table: models x (task, mode), each cell a task's overall success (its last column);
    `caption=False`: the table's lines alone (a README that writes its own caption)."""
    kind_rank = {k: i for i, k in enumerate(KIND_ORDER)}
    task_rank = {t: i for i, t in enumerate(TASK_ORDER)}
    kinds = {tc.task: tc.kind for _, t in tables for tc in t.tasks}
    tasks = sorted(kinds, key=lambda x: (kind_rank.get(kinds[x], len(kind_rank)), task_rank.get(x, 99), x))
    models = ordered([m for _, t in tables for m in t.models], MODEL_ORDER)
    cells: dict[tuple[str, str, str | None], CellStats] = {}
    for mode, t in tables:
        for tc in t.tasks:
            for m in t.models:
                c = t.cell(m, tc.task, tc.columns[-1])
                if c is not None:
                    cells[(m, tc.task, mode)] = c
    most = max((c.seeds for c in cells.values()), default=0)

    def text(c: CellStats | None) -> str:
        if c is None or c.seeds == most:
            return format_cell(c)
        return f"{format_cell(c)} ({c.seeds} seed{'s' if c.seeds > 1 else ''})"

    header = ["model"] + [
        f"{task} ({kinds[task]}), {mode_title(mode)}" for task in tasks for mode, _ in tables
    ]
    if capacity:
        header += ["params (M)", "train GFLOP/step"]
    lines = ["| " + " | ".join(header) + " |", "|---|" + "---:|" * (len(header) - 1)]
    for m in models:
        row = [f"`{m}`"] + [text(cells.get((m, task, mode))) for task in tasks for mode, _ in tables]
        if capacity:
            params, flops = capacity[1].get(m, (None, None))
            row += [MISSING, MISSING] if params is None else [f"{params / 1e6:.2f}", f"{flops / 1e9:.1f}"]
        lines.append("| " + " | ".join(row) + " |")
    if not caption:
        return "\n".join(lines) + "\n"

    seeds = sorted({s for _, t in tables for s in t.seeds})
    merged: dict[str, list[str]] = defaultdict(list)
    for _, t in tables:
        for prec, runs in t.precisions.items():
            merged[prec] += [r for r in runs if r not in merged[prec]]
    modes = "; ".join(
        f"{mode_title(mode)} = {', '.join(t.executions) or 'not recorded'} ({results_name(mode)})"
        for mode, t in tables
    )
    note = replace(tables[0][1], precisions=dict(merged)).precision_note() if tables else ""
    text = (
        f"Success (%) at each task's last stage, mean over training seeds ({', '.join(map(str, seeds))}) of "
        f"{_span({e for _, t in tables for e in t.episodes})} evaluation episodes per run, [95% Wilson "
        f"interval of the episodes pooled over seeds]; {modes}; checkpoint "
        f"{', '.join(sorted({c for _, t in tables for c in t.checkpoints})) or MISSING}{note}. "
        + ("(n seeds) = a cell with fewer training seeds than the others. " if most > 1 else "")
        + f"{MISSING} = not evaluated."
    )
    if capacity:
        text += (
            f" Params and training GFLOP per step (forward + backward, CVAE included) of the `{capacity[0]}` "
            "profile, from `python -m act_iace.bench capacity --format json`."
        )
    return "\n".join(lines) + "\n\n" + text + "\n"


FORMATTERS = {"md": to_markdown, "latex": to_latex, "csv": to_csv}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.table", description=__doc__.splitlines()[0]
    )
    ap.add_argument(
        "outputs",
        nargs="+",
        help="directories holding run directories (searched recursively); LABEL=DIR "
        "shows that directory's models as <model>[LABEL]",
    )
    ap.add_argument("--format", choices=sorted(FORMATTERS), default="md")
    ap.add_argument("--out", type=Path, default=None, help="write here (atomically) instead of stdout")
    ap.add_argument("--checkpoint", default=None, help="only results of this checkpoint (best|last)")
    ap.add_argument("--mode", default=None, help="read eval/eval_results_<MODE>.json (chunk25, ensemble)")
    ap.add_argument(
        "--summary",
        default=None,
        metavar="MODES",
        help="comma-separated modes side by side, each task's overall success only (markdown)",
    )
    ap.add_argument("--capacity", type=Path, default=None, help="with --summary: `bench capacity` JSON")
    ap.add_argument("--no-caption", action="store_true", help="with --summary: the table without its caption")
    ap.add_argument(
        "--train-seeds", default=None, help="only runs of these training seeds, e.g. 0 or 0,1 (default: all)"
    )
    args = ap.parse_args(argv)
    train_seeds = parse_train_seeds(args.train_seeds)
    if args.summary is not None and (args.mode is not None or args.format != "md"):
        raise UserError("--summary: takes its modes itself and prints markdown (no --mode, no --format)")
    if args.capacity is not None and args.summary is None:
        raise UserError("--capacity: only with --summary")
    if args.no_caption and args.summary is None:
        raise UserError("--no-caption: only with --summary")
    modes: list[str | None] = [args.mode]
    if args.summary is not None:
        modes = [m.strip() for m in args.summary.split(",") if m.strip()]
        if not modes or len(set(modes)) != len(modes):
            raise UserError(f"--summary {args.summary!r}: give distinct modes, e.g. chunk25,ensemble")
    capacity = None if args.capacity is None else read_capacity(args.capacity)
    tables: list[tuple[str | None, ResultsTable]] = []
    for mode in modes:
        sources = parse_sources(args.outputs, mode)
        records = load_sources(sources, mode, train_seeds)
        table = build_table(records, checkpoint=args.checkpoint, mode=mode)
        for p in table.problems:
            print(f"warning: {p}", file=sys.stderr)
        if not table.cells:
            dirs = ", ".join(str(d) for _, d in sources)
            raise UserError(f"{dirs}: no evaluated runs (no {results_name(mode)} below it)")
        tables.append((mode, table))
    text = (
        to_summary(tables, capacity, caption=not args.no_caption)
        if args.summary is not None
        else FORMATTERS[args.format](tables[0][1])
    )
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.out.with_name(args.out.name + ".tmp")
        tmp.write_text(text)
        tmp.replace(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "table"))
