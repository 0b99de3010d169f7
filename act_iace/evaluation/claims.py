"""The paper's claims, checked against results: which hold, which the results contradict, and which the
paired comparisons cannot decide yet.

    python -m act_iace.evaluation.claims results/cpu [--mode chunk25,ensemble] [--alpha 0.05]
        [--format md|brief|json]

The claims, in the paper's words (Motoda et al., Sec. IV) and the issue's:
- on each *asynchronous* task, IACE with split decoders (`iace_split`) outperforms the other four models;
- on each *synchronous* task, IACE with a single decoder (`iace_single`) outperforms the other four;
- over the synchronous and asynchronous tasks together, each IACE model is ahead of `act` (the issue
  reads the paper's table as about +8-9 points on average) and of its own ablation without IACE
  (`iace_single` of `noiace_single`, `iace_split` of `noiace_split`).
A task's kind is the one its eval_results.json records; anchor tasks (transfer_cube) are left out, as the
paper has none.

Every comparison is the paired one of `act_iace.evaluation.paired`: the same training seeds and evaluation
seeds, the exact two-sided McNemar p and Newcombe's 95% interval, episodes as the unit (so the spread
between training seeds is not in them; the per-seed differences are shown). Pooled comparisons add the
2x2 tables of the tasks, so each task weighs by its pairs. Verdicts:
- a comparison *holds* when the claimed model is ahead with p < alpha, is *contradicted* when it is
  behind with p < alpha, and is *undecided* otherwise;
- a claim of k comparisons ("ahead of each of the other four") *holds* when all k hold (an
  intersection-union test: level alpha as it stands), is *contradicted* when one of them is behind with
  p < alpha / k (Bonferroni over the k, so that one chance loss among four does not refute it), and is
  *undecided* otherwise; a claim whose cells are not all there *waits* for them (and still shows what the
  cells so far say), unless what is there already contradicts it. A cell is wanted when another model has
  that training seed on the task, or, for a pooled claim, on any of its tasks.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

from act_iace.evaluation.paired import PairedRow, compare
from act_iace.evaluation.runs import RunRecord, load_sources, parse_sources, parse_train_seeds
from act_iace.evaluation.stats import mcnemar_exact_p, paired_difference_interval
from act_iace.evaluation.table import MODEL_ORDER, TASK_ORDER, mode_title, ordered
from act_iace.user_errors import UserError, run_main

CLAIMED_BEST = {"async": "iace_split", "sync": "iace_single"}
ABLATION = {"iace_single": "noiace_single", "iace_split": "noiace_split"}
CLAIM_KINDS = ("async", "sync")

HOLDS, CONTRADICTED, UNDECIDED, WAITS = "holds", "contradicted", "undecided", "waits"


@dataclass(frozen=True)
class Comparison:
    model: str  # the model the claim puts ahead
    rival: str
    scope: str  # a task, or "task + task" when pooled
    pairs: int
    seeds: list[int]  # training seeds that contributed pairs (on every task of the scope)
    diff: float  # model - rival over the pairs, in [-1, 1]
    ci_low: float
    ci_high: float
    p_value: float
    b: int  # model succeeded, rival failed
    c: int
    precision: str
    seed_diffs: list[float]  # the difference on each training seed's pairs alone
    verdict: str  # holds | contradicted | undecided


@dataclass(frozen=True)
class Claim:
    text: str
    mode: str | None
    comparisons: list[Comparison]
    expected: int  # comparisons the claim needs
    # "model/task s0,1": cells (training seeds) that another model of the task has and these lack
    missing: list[str] = field(default_factory=list)
    verdict: str = UNDECIDED
    # a comparison pairs runs trained in different precisions (on different machines): a confound
    confounded: bool = False


def _verdict(diff: float, p: float, alpha: float) -> str:
    if p < alpha:
        return HOLDS if diff > 0 else CONTRADICTED
    return UNDECIDED


def _pool(rows: Sequence[PairedRow], scope: str, alpha: float) -> Comparison:
    """One comparison from the 2x2 tables of rows (one per task) of the same model and rival."""
    a = sum(r.a for r in rows)
    b = sum(r.b for r in rows)
    c = sum(r.c for r in rows)
    n = sum(r.pairs for r in rows)
    lo, hi = paired_difference_interval(a, b, c, n - a - b - c)
    seeds = sorted(set.intersection(*(set(r.seeds) for r in rows)))
    seed_diffs = []
    for s in seeds:  # per seed: the pooled difference over the tasks' pairs of that seed
        num = sum(r.seed_diffs[r.seeds.index(s)] * r.seed_pairs[r.seeds.index(s)] for r in rows)
        seed_diffs.append(num / sum(r.seed_pairs[r.seeds.index(s)] for r in rows))
    labels = sorted({r.precision for r in rows})
    diff, p = (b - c) / n, mcnemar_exact_p(b, c)
    return Comparison(
        model=rows[0].model, rival=rows[0].baseline, scope=scope, pairs=n, seeds=seeds, diff=diff,
        ci_low=lo, ci_high=hi, p_value=p, b=b, c=c, precision="; ".join(labels), seed_diffs=seed_diffs,
        verdict=_verdict(diff, p, alpha),
    )  # fmt: skip


def _claim(text: str, mode: str | None, comps: list[Comparison], expected: int, missing: list[str],
           alpha: float) -> Claim:  # fmt: skip
    if any(c.verdict == CONTRADICTED and c.p_value < alpha / expected for c in comps):
        verdict = CONTRADICTED
    elif missing:
        verdict = WAITS
    elif len(comps) == expected and all(c.verdict == HOLDS for c in comps):
        verdict = HOLDS
    else:
        verdict = UNDECIDED
    confounded = any(" vs " in c.precision for c in comps)
    return Claim(text, mode, comps, expected, sorted(missing), verdict, confounded)


def check(records: Sequence[RunRecord], mode: str | None = None, alpha: float = 0.05) -> list[Claim]:
    """The claims of the module docstring, on the tasks of `records`."""
    kind_of = {r.result.task: r.result.kind for r in records if r.result is not None}
    present = {(r.result.model, r.result.task, r.result.seed) for r in records if r.result is not None}
    seeds_of: dict[str, set[int]] = {}  # a task's training seeds: those of any model on it
    for _, task, seed in present:
        seeds_of.setdefault(task, set()).add(seed)
    tasks = [t for t in ordered(list(kind_of), TASK_ORDER) if kind_of[t] in CLAIM_KINDS]
    reports: dict[str, list[PairedRow]] = {}

    def row(model: str, rival: str, task: str) -> PairedRow | None:
        if rival not in reports:
            reports[rival] = compare(records, baseline=rival, mode=mode).rows
        return next((r for r in reports[rival] if r.model == model and r.task == task), None)

    def missing_of(models: Sequence[str], among: Sequence[str]) -> list[str]:
        """ "model/task s0,1" for each cell that lacks a training seed another model has on a task of
        `among`: a pooled claim waits until each of its tasks has the seeds any of them has, so that a seed
        one task already has cannot tilt the pool towards that task."""
        wanted = set.union(*(seeds_of[t] for t in among))
        out = []
        for t in among:
            for m in models:
                lacking = [str(x) for x in sorted(wanted) if (m, t, x) not in present]
                if lacking:
                    out.append(f"{m}/{t} s{','.join(lacking)}")
        return out

    def unpaired(model: str, rivals: Sequence[str], among: Sequence[str]) -> list[str]:
        """Cells that are there but pair with nothing (no shared seed, or outcomes not kept)."""
        return [f"{model}/{t} paired with {r}" for t in among for r in rivals if row(model, r, t) is None]

    claims = []
    for task in tasks:
        best = CLAIMED_BEST[kind_of[task]]
        rivals = [m for m in MODEL_ORDER if m != best]
        comps = []
        for rival in rivals:
            r = row(best, rival, task)
            if r is not None:
                comps.append(_pool([r], task, alpha))
        text = f"{task} ({kind_of[task]}): `{best}` ahead of each of the other four models"
        missing = missing_of([best, *rivals], [task]) or unpaired(best, rivals, [task])
        claims.append(_claim(text, mode, comps, len(rivals), missing, alpha))
    if tasks:
        scope = " + ".join(tasks)
        for model in CLAIMED_BEST.values():
            for rival, what in (("act", "`act`"), (ABLATION[model], f"its ablation `{ABLATION[model]}`")):
                rows = [r for t in tasks if (r := row(model, rival, t)) is not None]
                comps = [_pool(rows, " + ".join(r.task for r in rows), alpha)] if rows else []
                text = f"{scope}, pooled: `{model}` ahead of {what}"
                missing = missing_of([model, rival], tasks) or unpaired(model, [rival], tasks)
                claims.append(_claim(text, mode, comps, 1, missing, alpha))
    return claims


@dataclass(frozen=True)
class Ordering:
    task: str
    mode: str | None
    models: list[tuple[str, float, list[int]]]  # (model, success rate over its seeds, seeds), best first


def orderings(records: Sequence[RunRecord], mode: str | None) -> list[Ordering]:
    """Per task, the models from best to worst success (pooled over each model's own seeds), so that the
    reader sees whether the execution mode changes the order; ties keep MODEL_ORDER."""
    by_seed: dict[tuple[str, str, int], list[tuple[int, int]]] = {}
    for rec in records:
        r = rec.result
        if r is not None and r.episodes > 0:
            by_seed.setdefault((r.task, r.model, r.seed), []).append((r.successes, r.episodes))
    counts: dict[tuple[str, str], list[tuple[int, int, int]]] = {}
    for (task, model, seed), found in by_seed.items():
        if len(found) == 1:  # two evaluated runs of one seed: both left out, as by the paired comparison
            counts.setdefault((task, model), []).append((seed, *found[0]))
    out = []
    for task in ordered(list({t for t, _ in counts}), TASK_ORDER):
        models = ordered([m for t, m in counts if t == task], MODEL_ORDER)
        rated = []
        for m in models:
            cells = counts[(task, m)]
            rate = sum(s for _, s, _ in cells) / sum(n for _, _, n in cells)
            rated.append((m, rate, sorted(seed for seed, _, _ in cells)))
        out.append(Ordering(task, mode, sorted(rated, key=lambda x: -x[1])))  # stable sort
    return out


def _qualifiers(cl: Claim) -> str:
    """What follows a verdict: the cells it waits for, and the precision confound."""
    text = ""
    if cl.missing:  # a contradiction stands before every cell is in; say which are still out
        text = f" ({'' if cl.verdict == WAITS else 'so far; waits '}for {', '.join(cl.missing)})"
    return text + (", confounded by precision" if cl.confounded else "")


def _pct(x: float) -> str:
    return f"{100 * x:+.1f}"


def to_markdown(claims: list[Claim], alpha: float, orders: Sequence[Ordering] = ()) -> str:
    lines = [
        f"**The paper's claims against these results** (alpha = {alpha}). Each comparison is paired on the "
        "same training and evaluation seeds: difference in points with Newcombe's 95% interval, exact "
        "McNemar p, the difference on each training seed alone; episodes are the unit. A claim of k "
        f"comparisons holds when all k do (p < {alpha}), is contradicted when one goes the other way with "
        f"p < {alpha}/k, and waits while cells are missing.",
        "",
        "| execution | claim | verdict | comparison | pairs | difference [95%] | per seed | p | precision |",
        "|---|---|---|---|---:|---|---|---:|---|",
    ]
    for cl in claims:
        verdict = cl.verdict + _qualifiers(cl)
        first = True
        for c in cl.comparisons or [None]:
            head = f"{mode_title(cl.mode)} | {cl.text} | **{verdict}**" if first else " | | "
            first = False
            if c is None:
                lines.append(f"| {head} | — | | | | | |")
                continue
            per_seed = _per_seed(c)
            lines.append(
                f"| {head} | {c.model} − {c.rival} ({c.scope}): {c.verdict} | {c.pairs} | "
                f"{_pct(c.diff)} [{_pct(c.ci_low)}, {_pct(c.ci_high)}] | {per_seed} | {c.p_value:.2g} | "
                f"{c.precision} |"
            )
    if orders:
        lines += ["", "**Order of the models** (success %, pooled over each model's training seeds):", "",
                  "| task | execution | best to worst |", "|---|---|---|"]  # fmt: skip
        for o in orders:
            seeds = {tuple(s) for _, _, s in o.models}
            ranked = ""
            for i, (m, rate, s) in enumerate(o.models):
                if i:  # "=" for a tie, so that the order of equal models is not read as a ranking
                    ranked += " = " if rate == o.models[i - 1][1] else " > "
                ranked += f"{m} {100 * rate:.0f}" + (
                    "" if len(seeds) == 1 else f" (s{','.join(map(str, s))})"
                )
            lines.append(f"| {o.task} | {mode_title(o.mode)} | {ranked} |")
    return "\n".join(lines) + "\n"


def _per_seed(c: Comparison) -> str:
    """The difference on each training seed alone, in points: "s0 -14, s1 +14"."""
    return ", ".join(f"s{s} {100 * d:+.0f}" for s, d in zip(c.seeds, c.seed_diffs))


def _seeds_split(c: Comparison) -> str:
    """The brief's warning (e.g. "; seeds split: s0 -14, s1 +14") when the training seeds' own differences
    have opposite signs: the difference and its p then average seeds that disagree, which episodes hide."""
    if not (any(d > 0 for d in c.seed_diffs) and any(d < 0 for d in c.seed_diffs)):
        return ""
    return "; seeds split: " + _per_seed(c)


def _brief_cell(cl: Claim) -> str:
    text = f"**{cl.verdict}**" + _qualifiers(cl)
    if cl.expected == 1 and cl.comparisons:
        (c,) = cl.comparisons
        scope = "" if " + " in c.scope or not cl.missing else f" ({c.scope} alone)"
        interval = f"{_pct(c.diff)} [{_pct(c.ci_low)}, {_pct(c.ci_high)}]{scope}"
        return text + f": {interval} (p = {c.p_value:.2g}{_seeds_split(c)})"
    parts = [
        f"{100 * c.diff:+.0f} vs `{c.rival}` (p = {c.p_value:.2g}{_seeds_split(c)})" for c in cl.comparisons
    ]
    return text + (": " + ", ".join(parts) if parts else "")


def to_brief(claims: list[Claim], modes: Sequence[str | None]) -> str:
    """One row per claim, one column per execution mode: the verdict and its differences (points)."""
    texts = list(dict.fromkeys(c.text for c in claims))
    cell = {(c.text, c.mode): _brief_cell(c) for c in claims}
    lines = [
        "| claim | " + " | ".join(mode_title(m) for m in modes) + " |",
        "|---|" + "---|" * len(modes),
    ]
    for t in texts:
        lines.append(f"| {t} | " + " | ".join(cell.get((t, m), "—") for m in modes) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.evaluation.claims", description=__doc__.splitlines()[0]
    )
    ap.add_argument("results", nargs="+", help="directories of run directories")
    ap.add_argument("--mode", default=None,
                    help="comma-separated eval_results_<MODE>.json to read (chunk25,ensemble); "
                         "default eval_results.json")  # fmt: skip
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--format", choices=["md", "brief", "json"], default="md",
                    help="md: every comparison; brief: a row per claim, a column per mode")  # fmt: skip
    ap.add_argument(
        "--train-seeds", default=None, help="only runs of these training seeds, e.g. 0 or 0,1 (default: all)"
    )
    args = ap.parse_args(argv)
    train_seeds = parse_train_seeds(args.train_seeds)
    if not 0.0 < args.alpha < 1.0:
        raise UserError(f"--alpha {args.alpha}: must be in (0, 1)")
    modes: list[str | None] = [None]
    if args.mode is not None:
        modes = [m.strip() for m in args.mode.split(",") if m.strip()]
        if not modes:
            raise UserError(f"--mode {args.mode!r}: no mode named")
    claims: list[Claim] = []
    orders: list[Ordering] = []
    for mode in modes:
        records = load_sources(parse_sources(args.results, mode), mode, train_seeds)
        for rec in records:
            for p in rec.problems:
                print(f"warning: {p}", file=sys.stderr)
        claims.extend(check(records, mode, args.alpha))
        orders.extend(orderings(records, mode))
    if not claims:
        raise UserError(
            f"results: no synchronous or asynchronous task evaluated in {', '.join(args.results)}"
        )
    if args.format == "json":
        doc = {"alpha": args.alpha, "claims": [asdict(c) for c in claims],
               "orderings": [asdict(o) for o in orders]}  # fmt: skip
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    elif args.format == "brief":
        sys.stdout.write(to_brief(claims, modes))
    else:
        order = {m: i for i, m in enumerate(modes)}  # by task, then mode
        orders.sort(key=lambda o: (TASK_ORDER.index(o.task) if o.task in TASK_ORDER else 99, order[o.mode]))
        sys.stdout.write(to_markdown(claims, args.alpha, orders))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "claims"))
