"""The paper's claims, tested with training runs as the unit: which hold, which the results contradict,
and which the grid cannot decide.

    python -m act_iace.analysis.claims results/table [--mode chunk25,ensemble] [--alpha 0.05]
        [--format md|brief|json] [--train-seeds 0,1]

The claims, in the paper's words (Motoda et al., Sec. IV), each a *claim set* of comparisons:
- over the *asynchronous* tasks, IACE with split decoders (`iace_split`) is ahead of each of the other
  four models; over the *synchronous* tasks, IACE with a single decoder (`iace_single`) is;
- over all synchronous and asynchronous tasks, each IACE model is ahead of `act` (the paper's table reads
  as about +8-9 points on average), and each is ahead of its own ablation without IACE (`iace_single` of
  `noiace_single`, `iace_split` of `noiace_split`);
- per task, the model the paper puts first for the task's kind is ahead of each of the other four (left
  out where the task is its kind's only one: the kind's claim is then the task's).
A task's kind is the one its eval_results.json records; anchor tasks (transfer_cube) are left out, as the
paper has none.

**The unit is the training run.** A comparison of model M with a rival R has one unit per (task, training
seed) that both have: the difference of the two runs' success rates over the evaluation episodes both ran,
paired by evaluation seed (the pairs of `act_iace.analysis.paired`). Its test is the exact two-sided
sign-flip permutation test of the mean unit difference (`stats.sign_flip_p`), its interval Student's t
interval over the units (`stats.mean_interval`); each unit weighs the same, whatever its task. With n
units that are not ties the test cannot reach a p below 2 / 2^n (0.25 with 3 seeds of one task), which
every row shows: a tie (both runs at 50 of 50 on a ceiling task, say) flips to itself, so it is no
evidence either way and lowers no floor.
**Multiplicity**: Holm's correction within each claim set and execution mode (`stats.holm`): the four
comparisons of a kind's or a task's claim, the two of "ahead of `act`", the two of "ahead of its
ablation". A comparison *holds* when the claimed model is ahead with Holm-adjusted p < alpha, is
*contradicted* when it is behind with adjusted p < alpha, and is *undecided* otherwise. A claim *holds*
when every comparison of it does, is *contradicted* when one is, *waits* while cells are missing (a
training seed another model has on one of its tasks; a contradiction stands without them) and is
*undecided* otherwise.

Each comparison also keeps the exact McNemar p over the pooled episodes, labelled "networks differ": it
answers whether these particular trained networks differ, never whether the architectures do (the spread
between training seeds is not in it), so it decides no verdict here.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

from act_iace.analysis.paired import PairedRow, compare
from act_iace.analysis.runs import RunRecord, load_sources, parse_sources, parse_train_seeds
from act_iace.analysis.stats import holm, mcnemar_exact_p, mean_interval, sign_flip_p, smallest_sign_flip_p
from act_iace.analysis.table import MODEL_ORDER, TASK_ORDER, mode_title, ordered
from act_iace.user_errors import UserError, run_main

CLAIMED_BEST = {"async": "iace_split", "sync": "iace_single"}
ABLATION = {"iace_single": "noiace_single", "iace_split": "noiace_split"}
CLAIM_KINDS = ("async", "sync")
KIND_WORDS = {"async": "asynchronous", "sync": "synchronous"}

HOLDS, CONTRADICTED, UNDECIDED, WAITS = "holds", "contradicted", "undecided", "waits"


@dataclass(frozen=True)
class Comparison:
    model: str  # the model the claim puts ahead
    rival: str
    scope: str  # a task, or "task + task" over several
    units: list[str]  # "task s<seed>": the training runs compared, one difference each
    unit_diffs: list[float]  # model - rival on each unit's paired episodes, in [-1, 1]
    diff: float  # mean of unit_diffs
    ci_low: float | None  # Student's t 95% interval over the units (None: fewer than 2, or no spread)
    ci_high: float | None
    p_value: float  # exact two-sided sign-flip permutation test over the units
    p_holm: float  # Holm-adjusted within the claim set
    min_p: float  # the smallest p the test can reach with these units: 2 / 2^(units that are not ties)
    verdict: str  # holds | contradicted | undecided (from p_holm)
    pairs: int  # evaluation episodes paired, over all units
    b: int  # model succeeded, rival failed (pooled episodes)
    c: int
    networks_p: float  # exact McNemar over the pooled episodes: do these trained networks differ?
    precision: str


@dataclass(frozen=True)
class Claim:
    text: str
    family: str  # the claim set its Holm correction runs over
    mode: str | None
    comparisons: list[Comparison]
    expected: int  # comparisons the claim needs
    # "model/task s0,1": cells (training seeds) that another model of the task has and these lack
    missing: list[str] = field(default_factory=list)
    verdict: str = UNDECIDED
    # a comparison pairs runs trained in different precisions (on different machines): a confound
    confounded: bool = False


def _units(rows: Sequence[PairedRow]) -> tuple[list[str], list[float]]:
    names, diffs = [], []
    for r in rows:
        for seed, d in zip(r.seeds, r.seed_diffs):
            names.append(f"{r.task} s{seed}")
            diffs.append(d)
    return names, diffs


def _compare(rows: Sequence[PairedRow], p_holm: float | None = None, alpha: float = 0.05) -> Comparison:
    """One comparison over the units of `rows` (one PairedRow per task, same model and rival)."""
    names, diffs = _units(rows)
    lo, hi = mean_interval(diffs)
    b, c = sum(r.b for r in rows), sum(r.c for r in rows)
    p = sign_flip_p(diffs)
    adjusted = p if p_holm is None else p_holm
    diff = sum(diffs) / len(diffs)
    verdict = (HOLDS if diff > 0 else CONTRADICTED) if adjusted < alpha else UNDECIDED
    return Comparison(
        model=rows[0].model, rival=rows[0].baseline, scope=" + ".join(r.task for r in rows), units=names,
        unit_diffs=diffs, diff=diff, ci_low=None if math.isnan(lo) else lo,
        ci_high=None if math.isnan(hi) else hi, p_value=p, p_holm=adjusted,
        min_p=smallest_sign_flip_p(sum(d != 0 for d in diffs)), verdict=verdict,
        pairs=sum(r.pairs for r in rows), b=b, c=c, networks_p=mcnemar_exact_p(b, c),
        precision="; ".join(sorted({r.precision for r in rows})),
    )  # fmt: skip


def _family(groups: Sequence[Sequence[PairedRow]], alpha: float) -> list[Comparison]:
    """The comparisons of one claim set, Holm-corrected together."""
    raw = [_compare(g, alpha=alpha) for g in groups]
    adjusted = holm([c.p_value for c in raw])
    return [_compare(g, p, alpha) for g, p in zip(groups, adjusted)]


def _claim(text: str, family: str, mode: str | None, comps: list[Comparison], expected: int,
           missing: list[str]) -> Claim:  # fmt: skip
    if any(c.verdict == CONTRADICTED for c in comps):
        verdict = CONTRADICTED
    elif missing:
        verdict = WAITS
    elif len(comps) == expected and all(c.verdict == HOLDS for c in comps):
        verdict = HOLDS
    else:
        verdict = UNDECIDED
    confounded = any(" vs " in c.precision for c in comps)
    return Claim(text, family, mode, comps, expected, sorted(missing), verdict, confounded)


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

    def rows_of(model: str, rival: str, among: Sequence[str]) -> list[PairedRow]:
        return [r for t in among if (r := row(model, rival, t)) is not None]

    def missing_of(models: Sequence[str], among: Sequence[str]) -> list[str]:
        """ "model/task s0,1" for each cell that lacks a training seed another model has on a task of
        `among`, or that is there but pairs with nothing (no per-episode outcomes)."""
        wanted = set.union(*(seeds_of[t] for t in among))
        out = []
        for t in among:
            for m in models:
                lacking = [str(x) for x in sorted(wanted) if (m, t, x) not in present]
                if lacking:
                    out.append(f"{m}/{t} s{','.join(lacking)}")
        return out

    def unpaired(pairs: Sequence[tuple[str, str]], among: Sequence[str]) -> list[str]:
        return [f"{m}/{t} paired with {r}" for t in among for m, r in pairs if row(m, r, t) is None]

    def claim_set(family: str, claims: Sequence[tuple[str, str, str]], among: Sequence[str]) -> list[Claim]:
        """Claims (text, model, rival) over the tasks `among`, one Holm family; a claim of one model against
        several rivals is given as several entries with the same text."""
        pairs = [(m, r) for _, m, r in claims]
        groups = [g for m, r in pairs if (g := rows_of(m, r, among))]
        comps = iter(_family(groups, alpha))
        by_pair = {(m, r): next(comps) for m, r in pairs if rows_of(m, r, among)}
        out = []
        for text in dict.fromkeys(t for t, _, _ in claims):
            mine = [(m, r) for t, m, r in claims if t == text]
            models = sorted({x for p in mine for x in p}, key=MODEL_ORDER.index)
            missing = missing_of(models, among) or unpaired(mine, among)
            found = [by_pair[p] for p in mine if p in by_pair]
            out.append(_claim(text, family, mode, found, len(mine), missing))
        return out

    out: list[Claim] = []
    for kind in CLAIM_KINDS:
        among = [t for t in tasks if kind_of[t] == kind]
        if among:
            best = CLAIMED_BEST[kind]
            text = f"{KIND_WORDS[kind]} tasks ({', '.join(among)}): `{best}` ahead of each of the other four"
            out += claim_set(kind, [(text, best, r) for r in MODEL_ORDER if r != best], among)
    if tasks:
        models = list(CLAIMED_BEST.values())
        scope = f"{len(tasks)} tasks" if len(tasks) > 1 else tasks[0]
        out += claim_set(
            "ahead of act", [(f"{scope}: `{m}` ahead of `act`", m, "act") for m in models], tasks
        )
        out += claim_set("ahead of its ablation", [
            (f"{scope}: `{m}` ahead of its ablation `{ABLATION[m]}`", m, ABLATION[m]) for m in models
        ], tasks)  # fmt: skip
    for task in tasks:
        if sum(kind_of[t] == kind_of[task] for t in tasks) == 1:
            continue  # the kind's claim is this task's
        best = CLAIMED_BEST[kind_of[task]]
        text = f"{task} ({kind_of[task]}): `{best}` ahead of each of the other four"
        out += claim_set(task, [(text, best, r) for r in MODEL_ORDER if r != best], [task])
    return out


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


def _qualifiers(cl: Claim, alpha: float) -> str:
    """What follows a verdict: the cells it waits for, a test that cannot reach alpha, a precision
    confound."""
    text = ""
    if cl.missing:  # a contradiction stands before every cell is in; say which are still out
        text = f" ({'' if cl.verdict == WAITS else 'so far; waits '}for {', '.join(cl.missing)})"
    if cl.verdict in (UNDECIDED, WAITS) and cl.comparisons and all(c.min_p >= alpha for c in cl.comparisons):
        best = min(cl.comparisons, key=lambda c: c.min_p)  # the comparison that could go lowest
        n, ties = len(best.units), sum(d == 0 for d in best.unit_diffs)
        reach = "reaches" if n == 1 else "reach"
        tied = f", {ties} of them ties," if ties else ""
        text += f" (cannot decide: {_runs(n, 'training run')}{tied} {reach} p >= {best.min_p:.2g})"
    return text + (", confounded by precision" if cl.confounded else "")


def _runs(n: int, noun: str = "run") -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:+.1f}"


def _interval(c: Comparison) -> str:
    return f"{_pct(c.diff)} [{_pct(c.ci_low)}, {_pct(c.ci_high)}]"


def _per_unit(c: Comparison) -> str:
    """The unit differences in points: every unit when few, else their range."""
    if len(c.units) <= 4:
        return ", ".join(f"{u.split(' ')[-1] if ' + ' not in c.scope else u} {100 * d:+.0f}"
                         for u, d in zip(c.units, c.unit_diffs))  # fmt: skip
    return f"{len(c.units)} runs, {100 * min(c.unit_diffs):+.0f} to {100 * max(c.unit_diffs):+.0f}"


def to_markdown(claims: list[Claim], alpha: float, orders: Sequence[Ordering] = ()) -> str:
    lines = [
        f"**The paper's claims, training runs as the unit** (alpha = {alpha}). A unit is one training "
        "seed on one task: the two models' difference in success on the same evaluation episodes. "
        "Difference: mean over the units, in points, with Student's t 95% interval; p: exact sign-flip "
        "permutation test over the units; Holm: adjusted within the claim set. The last p (McNemar over "
        "the pooled episodes) says only whether these trained networks differ.",
        "",
        "| execution | claim | verdict | comparison | runs | difference [95%] | per run | p | Holm p | "
        "networks differ p | precision |",
        "|---|---|---|---|---:|---|---|---:|---:|---:|---|",
    ]
    for cl in claims:
        verdict = cl.verdict + _qualifiers(cl, alpha)
        first = True
        for c in cl.comparisons or [None]:
            head = f"{mode_title(cl.mode)} | {cl.text} | **{verdict}**" if first else " | | "
            first = False
            if c is None:
                lines.append(f"| {head} | — | | | | | | | |")
                continue
            lines.append(
                f"| {head} | {c.model} − {c.rival}: {c.verdict} | {len(c.units)} | {_interval(c)} | "
                f"{_per_unit(c)} | {c.p_value:.2g} | {c.p_holm:.2g} | {c.networks_p:.2g} | {c.precision} |"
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


def _brief_cell(cl: Claim, alpha: float) -> str:
    text = f"**{cl.verdict}**" + _qualifiers(cl, alpha)
    if cl.expected == 1 and cl.comparisons:
        (c,) = cl.comparisons
        tested = f"(p = {c.p_value:.2g}, Holm {c.p_holm:.2g})"
        return text + f": {_interval(c)} over {_runs(len(c.units))} {tested}"
    parts = [f"{100 * c.diff:+.0f} vs `{c.rival}` (Holm p = {c.p_holm:.2g})" for c in cl.comparisons]
    return text + (": " + ", ".join(parts) if parts else "")


def to_brief(claims: list[Claim], modes: Sequence[str | None], alpha: float = 0.05) -> str:
    """One row per claim, one column per execution mode: the verdict and its differences (points)."""
    texts = list(dict.fromkeys(c.text for c in claims))
    cell = {(c.text, c.mode): _brief_cell(c, alpha) for c in claims}
    lines = [
        "| claim | " + " | ".join(mode_title(m) for m in modes) + " |",
        "|---|" + "---|" * len(modes),
    ]
    for t in texts:
        lines.append(f"| {t} | " + " | ".join(cell.get((t, m), "—") for m in modes) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.claims", description=__doc__.splitlines()[0]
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
        sys.stdout.write(to_brief(claims, modes, args.alpha))
    else:
        order = {m: i for i, m in enumerate(modes)}  # by task, then mode
        orders.sort(key=lambda o: (TASK_ORDER.index(o.task) if o.task in TASK_ORDER else 99, order[o.mode]))
        sys.stdout.write(to_markdown(claims, args.alpha, orders))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "claims"))
