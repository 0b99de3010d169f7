"""What a paired comparison can decide: the smallest difference in success rate that the exact McNemar
test finds with a given power, from the discordant rate the results show.

    python -m act_iace.analysis.power results/cpu [--mode chunk25] [--baseline act] [--tasks A,B]
        [--seeds 1,2,3] [--power 0.8] [--alpha 0.05] [--format md|json]
    python -m act_iace.analysis.power --discordant 0.2,0.35 --pairs 50 [--seeds 1,2,3]

From results: per task, every model's episodes are paired with the baseline's as in
`act_iace.analysis.paired`; the discordant rate is the share of pairs on which exactly one of the two
succeeded, pooled over the task's models ((b + c) / pairs), and "pairs per seed" the evaluation episodes a
training seed contributes. A last row pools the tasks (the paper's claims are averages over tasks). For
each number of training seeds S, the table gives the smallest difference (percentage points) that a
model shows over the baseline with probability >= the power, over S x pairs-per-seed pairs at that
discordant rate (`act_iace.analysis.stats.detectable_difference`).

Like the paired comparison it treats episodes as the unit: the spread between training seeds is left
out, so the differences that the grid can really decide are *larger* than these. The discordant rate is
estimated from the cells so far; a model close to the baseline has fewer discordant pairs than one far
from it.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict, dataclass

from act_iace.analysis.paired import compare
from act_iace.analysis.runs import load_sources, parse_sources
from act_iace.analysis.stats import detectable_difference
from act_iace.user_errors import UserError, run_main

ALL_TASKS = "all tasks"


@dataclass(frozen=True)
class PowerRow:
    task: str  # a task, ALL_TASKS, or "given" (--discordant)
    pairs_per_seed: int
    discordant: float  # in (0, 1]
    source: str  # where the discordant rate came from
    detectable: dict[int, float | None]  # training seeds -> smallest difference (fraction), None: never


def rows_from_results(
    results: list[str], mode: str | None, baseline: str, tasks: list[str] | None = None
) -> tuple[list[tuple], list[str]]:
    """(task, pairs per seed, discordant rate, source) per task and pooled, and the loader's problems."""
    report = compare(load_sources(parse_sources(results, mode), mode), baseline=baseline, mode=mode)
    per_task: dict[str, list] = {}
    for r in report.rows:
        if tasks is not None and r.task not in tasks:
            continue
        per_task.setdefault(r.task, []).append(r)
    out = []
    total_pairs = total_discordant = 0
    per_seed_sum = 0
    for task, rows in per_task.items():
        pairs = sum(r.pairs for r in rows)
        disc = sum(r.b + r.c for r in rows)
        seed_count = sum(len(r.seeds) for r in rows)
        per_seed = round(pairs / seed_count)
        models = ", ".join(r.model for r in rows)
        out.append((task, per_seed, disc / pairs, f"{disc}/{pairs} pairs ({models} vs {baseline})"))
        total_pairs += pairs
        total_discordant += disc
        per_seed_sum += per_seed
    if len(per_task) > 1:
        out.append((ALL_TASKS, per_seed_sum, total_discordant / total_pairs,
                    f"{total_discordant}/{total_pairs} pairs, {len(per_task)} tasks"))  # fmt: skip
    return out, report.problems


def build(inputs: list[tuple], seeds: list[int], power: float, alpha: float) -> list[PowerRow]:
    rows = []
    for task, per_seed, disc, source in inputs:
        if disc <= 0.0:
            rows.append(PowerRow(task, per_seed, disc, source, {s: None for s in seeds}))
            continue
        found = {s: detectable_difference(s * per_seed, disc, power=power, alpha=alpha) for s in seeds}
        rows.append(PowerRow(task, per_seed, disc, source, found))
    return rows


def to_markdown(rows: list[PowerRow], seeds: list[int], power: float, alpha: float, baseline: str,
                mode: str | None) -> str:  # fmt: skip
    source = "eval_results.json" if mode is None else f"eval_results_{mode}.json"
    head = " | ".join(f"{s} seed{'s' if s > 1 else ''}" for s in seeds)
    lines = [
        f"**What a paired comparison with `{baseline}` can decide** (from {source}): the smallest difference "
        f"in success (percentage points) that the exact two-sided McNemar test (alpha = {alpha}) finds with "
        f"{power:.0%} power, over (training seeds x pairs per seed) pairs at the observed discordant rate. "
        "Episodes are the unit: training-seed variance is not included, so real thresholds are larger. "
        '"—": not reachable at that discordant rate.',
        "",
        f"| task | pairs per seed | discordant | {head} | discordant from |",
        "|---|---:|---:|" + "---:|" * len(seeds) + "---|",
    ]
    for r in rows:
        cells = " | ".join("—" if r.detectable[s] is None else f"{100 * r.detectable[s]:.1f}" for s in seeds)
        lines.append(f"| {r.task} | {r.pairs_per_seed} | {100 * r.discordant:.1f}% | {cells} | {r.source} |")
    return "\n".join(lines) + "\n"


def _floats(text: str, name: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"{name} {text!r}: expected comma-separated numbers") from None
    if not values:
        raise UserError(f"{name} {text!r}: no values")
    return values


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.power", description=__doc__.splitlines()[0]
    )
    ap.add_argument(
        "results", nargs="*", help="directories of run directories (as for the paired comparison)"
    )
    ap.add_argument("--mode", default=None, help="read eval/eval_results_<MODE>.json (chunk25, ensemble)")
    ap.add_argument("--baseline", default="act")
    ap.add_argument(
        "--tasks", default=None, help="only these tasks (comma-separated), e.g. lift_board,handover_can"
    )
    ap.add_argument(
        "--discordant", default=None, help="discordant rates to use instead of results (e.g. 0.2,0.35)"
    )
    ap.add_argument("--pairs", type=int, default=50, help="pairs per training seed with --discordant")
    ap.add_argument("--seeds", default="1,2,3", help="numbers of training seeds to show")
    ap.add_argument("--power", type=float, default=0.8)
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--format", choices=["md", "json"], default="md")
    args = ap.parse_args(argv)
    try:
        seeds = [int(x) for x in args.seeds.split(",") if x.strip()]
    except ValueError:
        seeds = []
    if not seeds or min(seeds) < 1:
        raise UserError(f"--seeds {args.seeds!r}: expected positive whole numbers")
    if not 0.0 < args.power < 1.0:
        raise UserError(f"--power {args.power}: must be in (0, 1)")
    if not 0.0 < args.alpha < 1.0:
        raise UserError(f"--alpha {args.alpha}: must be in (0, 1)")
    if args.discordant is not None:
        if args.results:
            raise UserError("--discordant: give either results directories or --discordant, not both")
        if args.pairs < 1:
            raise UserError(f"--pairs {args.pairs}: must be >= 1")
        rates = _floats(args.discordant, "--discordant")
        if any(not 0.0 < d <= 1.0 for d in rates):
            raise UserError(f"--discordant {args.discordant!r}: each rate must be in (0, 1]")
        inputs = [("given", args.pairs, d, "--discordant") for d in rates]
    else:
        if not args.results:
            raise UserError("results: give one or more results directories, or --discordant")
        tasks = None if args.tasks is None else [t.strip() for t in args.tasks.split(",") if t.strip()]
        inputs, problems = rows_from_results(args.results, args.mode, args.baseline, tasks)
        for p in problems:
            print(f"warning: {p}", file=sys.stderr)
        if not inputs:
            only = "" if tasks is None else f" on tasks {', '.join(tasks)}"
            raise UserError(f"--baseline {args.baseline}: no other model shares a task, training seed and "
                            f"evaluation seeds with it{only} in {', '.join(args.results)}")  # fmt: skip
    rows = build(inputs, seeds, args.power, args.alpha)
    if args.format == "json":
        doc = {"baseline": args.baseline, "mode": args.mode, "power": args.power, "alpha": args.alpha,
               "rows": [asdict(r) for r in rows]}  # fmt: skip
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    else:
        sys.stdout.write(to_markdown(rows, seeds, args.power, args.alpha, args.baseline, args.mode))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "power"))
