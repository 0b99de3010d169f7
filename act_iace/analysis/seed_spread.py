"""The spread between training seeds: each model against itself trained on another seed, episode by episode.

    python -m act_iace.analysis.seed_spread results/cpu [--mode chunk25] [--train-seeds 0,1]
        [--alpha 0.05] [--format md|json]
    python -m act_iace.analysis.seed_spread results/cpu --mode chunk25,ensemble --format brief

`paired` and `claims` compare two models with episodes as the unit, so the variance that comes from the
training seed is in neither their intervals nor their p-values. This measures it. For every (task, model)
with two or more evaluated training seeds and every pair of those seeds (s, t), s < t, the two runs'
episodes are paired by evaluation seed (the same initial state; only seeds present in both, and only when
both ran the same execution): success on each seed, the difference s - t in points with Newcombe's 95%
interval, the discordant counts (b: only seed s solved it, c: only seed t), the exact two-sided McNemar p
and the runs' training precision ("bf16 vs fp32": seed s trained in bf16, seed t in fp32, a confound).

A decided row (p < alpha) says that retraining the same model with another seed moved it by more than
episode noise allows: a difference of that size between two models on one training seed is then no
evidence that the models differ. The summary gives, per task and execution, the largest between-seed gap
and how many of the seed pairs are decided, to set beside the model-vs-model differences. `--format brief`
takes several modes and gives a row per (task, model, seed pair), a column per mode.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from itertools import combinations

from act_iace.analysis.paired import index_results, outcomes
from act_iace.analysis.runs import EvalResult, RunRecord, load_sources, parse_sources, parse_train_seeds
from act_iace.analysis.stats import mcnemar_exact_p, paired_difference_interval
from act_iace.analysis.table import MODEL_ORDER, TASK_ORDER, execution_label, mode_title, ordered
from act_iace.user_errors import UserError, run_main


@dataclass(frozen=True)
class SpreadRow:
    task: str
    model: str
    seed_a: int  # the smaller training seed
    seed_b: int
    pairs: int  # evaluation episodes both runs have
    rate_a: float  # success of seed_a's run over the pairs, in [0, 1]
    rate_b: float
    diff: float  # rate_a - rate_b
    b: int  # only seed_a's run succeeded
    c: int  # only seed_b's run succeeded
    p_value: float  # exact two-sided McNemar
    ci_low: float  # Newcombe 95% interval of diff
    ci_high: float
    precision: str  # "fp32", or "bf16 vs fp32" (seed_a's vs seed_b's)
    execution: str


@dataclass
class SpreadReport:
    rows: list[SpreadRow]
    mode: str | None
    alpha: float
    problems: list[str]


def _pair(task: str, model: str, ra: EvalResult, rb: EvalResult, prec: tuple[str, str],
          problems: list[str]) -> SpreadRow | None:  # fmt: skip
    """The row of two runs of one model, or None (a line in `problems` when they cannot be paired)."""
    try:
        ea, eb = outcomes(ra), outcomes(rb)
    except ValueError as e:
        problems.append(f"{e}; excluded")
        return None
    if ea is None or eb is None:
        missing = [f"s{r.seed}" for r, e in ((ra, ea), (rb, eb)) if e is None]
        problems.append(f"{model}/{task} {', '.join(missing)}: no per-episode outcomes; seeds "
                        f"{ra.seed} and {rb.seed} not paired")  # fmt: skip
        return None
    if ra.raw.get("execution") != rb.raw.get("execution"):
        problems.append(f"{model}/{task}: seeds {ra.seed} and {rb.seed} ran different executions "
                        f"({execution_label(ra.raw)}; {execution_label(rb.raw)}); not paired")  # fmt: skip
        return None
    common = sorted(set(ea) & set(eb))
    if not common:
        problems.append(f"{model}/{task}: seeds {ra.seed} and {rb.seed} share no evaluation seed; not paired")
        return None
    a = sum(ea[s] and eb[s] for s in common)
    b = sum(ea[s] and not eb[s] for s in common)
    c = sum(eb[s] and not ea[s] for s in common)
    n = len(common)
    lo, hi = paired_difference_interval(a, b, c, n - a - b - c)
    return SpreadRow(
        task=task, model=model, seed_a=ra.seed, seed_b=rb.seed, pairs=n, rate_a=(a + b) / n,
        rate_b=(a + c) / n, diff=(b - c) / n, b=b, c=c, p_value=mcnemar_exact_p(b, c), ci_low=lo, ci_high=hi,
        precision=prec[0] if prec[0] == prec[1] else f"{prec[0]} vs {prec[1]}",
        execution=execution_label(ra.raw),
    )  # fmt: skip


def compare(records: Sequence[RunRecord], mode: str | None = None, alpha: float = 0.05) -> SpreadReport:
    """Every pair of training seeds of every (task, model); see the module docstring."""
    problems: list[str] = []
    results, precision_of = index_results(records, problems)
    rows: list[SpreadRow] = []
    for task in ordered({t for _, t in results}, TASK_ORDER):
        for model in ordered({m for m, t in results if t == task}, MODEL_ORDER):
            runs = results[(model, task)]
            for sa, sb in combinations(sorted(runs), 2):
                prec = (precision_of[(model, task, sa)], precision_of[(model, task, sb)])
                row = _pair(task, model, runs[sa], runs[sb], prec, problems)
                if row is not None:
                    rows.append(row)
    return SpreadReport(rows, mode, alpha, problems)


def summary(report: SpreadReport) -> list[dict]:
    """Per (task, execution): seed pairs, how many are decided at alpha, and the largest |difference|."""
    out = []
    for key in dict.fromkeys((r.task, r.execution) for r in report.rows):
        rows = [r for r in report.rows if (r.task, r.execution) == key]
        top = max(rows, key=lambda r: abs(r.diff))
        out.append({
            "task": key[0], "execution": key[1], "seed_pairs": len(rows),
            "decided": sum(r.p_value < report.alpha for r in rows), "largest": asdict(top),
        })  # fmt: skip
    return out


def to_markdown(report: SpreadReport) -> str:
    source = "eval_results.json" if report.mode is None else f"eval_results_{report.mode}.json"
    lines = [
        f"**One model, two training seeds** (from {source}): each pair of a model's training seeds on the "
        "same evaluation episodes. Difference (seed a - seed b) in points with Newcombe's 95% interval; "
        "b: episodes only seed a's run solved, c: only seed b's; p: exact two-sided McNemar. A decided "
        f"row (p < {report.alpha:g}) is a gap the training seed alone made.",
        "",
        "| task | model | execution | seeds | pairs | seed a % | seed b % | difference [95%] | b | c | p | "
        "precision |",
        "|---|---|---|---|---:|---:|---:|---|---:|---:|---:|---|",
    ]
    for r in report.rows:
        lines.append(
            f"| {r.task} | {r.model} | {r.execution} | {r.seed_a} - {r.seed_b} | {r.pairs} | "
            f"{100 * r.rate_a:.1f} | {100 * r.rate_b:.1f} | {100 * r.diff:+.1f} [{100 * r.ci_low:+.1f}, "
            f"{100 * r.ci_high:+.1f}] | {r.b} | {r.c} | {r.p_value:.3g} | {r.precision} |"
        )
    lines.append("")
    for s in summary(report):
        top = s["largest"]
        lines.append(
            f"- {s['task']}, {s['execution']}: {s['decided']} of {s['seed_pairs']} seed pairs decided; "
            f"largest gap {100 * top['diff']:+.0f} points (`{top['model']}` s{top['seed_a']} - "
            f"s{top['seed_b']}, p = {top['p_value']:.2g}, {top['precision']})"
        )
    return "\n".join(lines) + "\n"


def to_json(report: SpreadReport) -> str:
    doc = {"mode": report.mode, "alpha": report.alpha, "rows": [asdict(r) for r in report.rows],
           "summary": summary(report)}  # fmt: skip
    return json.dumps(doc, indent=1) + "\n"


def _brief_cell(r: SpreadRow) -> str:
    return (
        f"{100 * r.rate_a:.0f} - {100 * r.rate_b:.0f} = {100 * r.diff:+.0f} [{100 * r.ci_low:+.1f}, "
        f"{100 * r.ci_high:+.1f}], p = {r.p_value:.2g}"
    )


def to_brief(reports: Sequence[SpreadReport]) -> str:
    """A row per (task, model, seed pair), a column per report's mode: `s_a - s_b = diff [95%], p`."""
    keys = list(dict.fromkeys((r.task, r.model, r.seed_a, r.seed_b) for rep in reports for r in rep.rows))
    cells = {(rep.mode, (r.task, r.model, r.seed_a, r.seed_b)): r for rep in reports for r in rep.rows}
    head = ["task", "model", "seeds", *(f"{mode_title(rep.mode)}: a - b [95%], p" for rep in reports)]
    lines = ["| " + " | ".join(head) + " | precision a vs b |", "|---" * (len(head) + 1) + "|"]
    for key in keys:
        task, model, sa, sb = key
        got = [cells.get((rep.mode, key)) for rep in reports]
        precision = next(r.precision for r in got if r is not None)
        row = [task, f"`{model}`", f"{sa} - {sb}", *("—" if r is None else _brief_cell(r) for r in got)]
        lines.append("| " + " | ".join(row) + f" | {precision} |")
    return "\n".join(lines) + "\n"


FORMATTERS = {"md": to_markdown, "json": to_json}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.seed_spread", description=__doc__.splitlines()[0]
    )
    ap.add_argument("results", nargs="+", help="directories of run directories; LABEL=DIR names a variant "
                    "(its models become <model>[LABEL])")  # fmt: skip
    ap.add_argument("--mode", default=None, help="read eval/eval_results_<MODE>.json (chunk25, ensemble); "
                    "--format brief: several, comma-separated")  # fmt: skip
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--format", choices=sorted([*FORMATTERS, "brief"]), default="md")
    ap.add_argument(
        "--train-seeds", default=None, help="only runs of these training seeds, e.g. 0,1 (default: all)"
    )
    args = ap.parse_args(argv)
    if not 0 < args.alpha < 1:
        raise UserError(f"--alpha {args.alpha}: give a level in (0, 1), e.g. 0.05")
    modes: list[str | None] = [args.mode]
    if args.mode is not None and "," in args.mode:
        modes = [m.strip() for m in args.mode.split(",") if m.strip()]
        if args.format != "brief" or len(set(modes)) != len(modes):
            raise UserError(f"--mode {args.mode!r}: several modes only with --format brief, each once")
    train_seeds = parse_train_seeds(args.train_seeds)
    reports = []
    for mode in modes:
        records = load_sources(parse_sources(args.results, mode), mode, train_seeds)
        reports.append(compare(records, mode=mode, alpha=args.alpha))
        sys.stderr.write("".join(f"warning: {p}\n" for p in reports[-1].problems))
    if any(rep.rows for rep in reports):
        text = to_brief(reports) if args.format == "brief" else FORMATTERS[args.format](reports[0])
        sys.stdout.write(text)
        return 0
    raise UserError(
        "no model has two evaluated training seeds with per-episode outcomes on the same "
        f"evaluation seeds in {', '.join(args.results)}"
    )


if __name__ == "__main__":
    sys.exit(run_main(main, "seed_spread"))
