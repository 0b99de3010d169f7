"""Paired comparison of each model with a baseline, episode by episode, on the same evaluation seeds.

    python -m act_iace.analysis.paired results/cpu [capmatch=results/cpu-capmatch] [--mode chunk25]
        [--baseline act] [--format md|csv|json]

For each task and each model other than the baseline, an episode of the model is paired with the
baseline's episode of the same training seed and the same evaluation seed (both policies saw the same
initial state), using only pairs present in both (`per_episode_success` of `eval_results.json`, aligned
with `eval_seeds`). Per (task, model): the pairs, the training seeds they came from, both success rates
over those pairs, the difference, the discordant counts b (model succeeded, baseline failed) and c (the
reverse), the exact two-sided McNemar p-value (binomial on b + c) and Newcombe's 95% interval for the
paired difference (act_iace.analysis.stats.paired_difference_interval), and the training precision of
the two runs (run.json `precision`): "fp32 vs bf16" marks pairs whose runs trained in different precisions,
on different machines, so that their difference is confounded with it.

This answers "do these particular trained networks differ?", never "is this architecture better?" (that
is a question about training runs, and `act_iace.analysis.claims` answers it with the run as the unit).
Both treat *episodes* as the unit: pairs pooled over training seeds are taken as independent, so the
spread between training seeds (a second source of variance) is not in the interval or the p-value.
With more than one training seed, each row also gives the difference on each seed's pairs alone
(`seed_diffs`; a "per seed" column in markdown), so that the reader sees that spread.
Results written before per-episode outcomes were kept carry no `per_episode_success`; their seeds are
left out (one warning line names them), never guessed from the totals.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

from act_iace.analysis.runs import EvalResult, RunRecord, load_sources, parse_sources, parse_train_seeds
from act_iace.analysis.stats import mcnemar_exact_p, paired_difference_interval
from act_iace.analysis.table import MODEL_ORDER, TASK_ORDER, execution_label, ordered
from act_iace.user_errors import UserError, run_main


@dataclass(frozen=True)
class PairedRow:
    task: str
    model: str
    baseline: str
    pairs: int
    seeds: list[int]  # training seeds that contributed pairs
    model_rate: float  # over the pairs, in [0, 1]
    baseline_rate: float
    diff: float  # model_rate - baseline_rate
    b: int  # model succeeded, baseline failed
    c: int  # model failed, baseline succeeded
    p_value: float  # exact two-sided McNemar
    ci_low: float  # Newcombe 95% interval of diff
    ci_high: float
    # run.json precision of both runs: "bf16", or "fp32 vs bf16" (model vs baseline), per seed if they vary
    precision: str = "?"
    # the difference on each training seed's pairs alone (same order as `seeds`), in [-1, 1]: how much of
    # the pooled difference each seed carries, the spread the interval above leaves out
    seed_diffs: list[float] = field(default_factory=list)
    seed_pairs: list[int] = field(default_factory=list)  # pairs on each training seed (order of `seeds`)
    a: int = 0  # both succeeded (with b, c and pairs: the whole 2x2 table)


@dataclass
class PairedReport:
    rows: list[PairedRow]
    baseline: str
    mode: str | None
    executions: list[str]
    problems: list[str]  # one line each (broken runs, duplicates, mismatched executions)
    unpaired: list[str]  # "model/task s<seed>" without per-episode outcomes (the one warning line)


def outcomes(r: EvalResult) -> dict[int, int] | None:
    """{evaluation seed: 0/1} of one result, or None when it keeps no per-episode outcomes."""
    raw = r.raw
    seeds, success = raw.get("eval_seeds"), raw.get("per_episode_success")
    if success is None or seeds is None:
        return None
    if len(seeds) != len(success) or len(seeds) != r.episodes or any(v not in (0, 1) for v in success):
        raise ValueError(
            f"{r.model}/{r.task} seed {r.seed}: per_episode_success ({len(success)} values) does not align "
            f"with eval_seeds ({len(seeds)}) and episodes ({r.episodes}), or is not 0/1"
        )
    if sum(success) != r.successes:
        raise ValueError(f"{r.model}/{r.task} seed {r.seed}: per_episode_success sums to {sum(success)}, "
                         f"not successes {r.successes}")  # fmt: skip
    return dict(zip((int(s) for s in seeds), (int(v) for v in success)))


def index_results(
    records: Sequence[RunRecord], problems: list[str]
) -> tuple[dict[tuple[str, str], dict[int, EvalResult]], dict[tuple[str, str, int], str]]:
    """{(model, task): {training seed: result}} and {(model, task, seed): run.json precision} of the
    evaluated runs; the records' problems, and one line per (model, task, seed) evaluated more than once
    (all of its runs excluded), are appended to `problems`."""
    by_key: dict[tuple[str, str, int], list[EvalResult]] = defaultdict(list)
    precision_of: dict[tuple[str, str, int], str] = {}
    for rec in records:
        problems.extend(rec.problems)
        if rec.result is not None:
            key = (rec.result.model, rec.result.task, rec.result.seed)
            by_key[key].append(rec.result)
            precision_of[key] = str((rec.run or {}).get("precision") or "?")
    results: dict[tuple[str, str], dict[int, EvalResult]] = defaultdict(dict)
    for (model, task, seed), group in sorted(by_key.items()):
        if len(group) > 1:
            problems.append(f"{model}/{task} seed {seed}: {len(group)} evaluated runs; all excluded")
            continue
        results[(model, task)][seed] = group[0]
    return results, precision_of


def compare(records: Sequence[RunRecord], baseline: str = "act", mode: str | None = None) -> PairedReport:
    """Pair every model's episodes with `baseline`'s, per task; see the module docstring."""
    problems: list[str] = []
    results, precision_of = index_results(records, problems)

    unpaired: set[str] = set()
    cache: dict[tuple[str, str, int], dict[int, int] | None] = {}

    def episodes_of(r: EvalResult) -> dict[int, int] | None:
        key = (r.model, r.task, r.seed)
        if key not in cache:
            try:
                cache[key] = outcomes(r)
            except ValueError as e:
                problems.append(f"{e}; excluded")
                cache[key] = None
            if cache[key] is None and "per_episode_success" not in r.raw:
                unpaired.add(f"{r.model}/{r.task} s{r.seed}")
        return cache[key]

    rows: list[PairedRow] = []
    executions: set[str] = set()
    tasks = ordered({t for _, t in results}, TASK_ORDER)
    for task in tasks:
        base = results.get((baseline, task), {})
        models = [m for m in ordered({m for m, t in results if t == task}, MODEL_ORDER) if m != baseline]
        for model in models:
            counts = {"a": 0, "b": 0, "c": 0, "d": 0}
            seeds, precisions, seed_diffs, seed_pairs = [], [], [], []
            for seed, r in sorted(results[(model, task)].items()):
                if seed not in base:
                    continue
                ours, theirs = episodes_of(r), episodes_of(base[seed])
                if ours is None or theirs is None:
                    continue
                ex, base_ex = r.raw.get("execution"), base[seed].raw.get("execution")
                if ex != base_ex:
                    problems.append(f"{model}/{task} seed {seed}: execution {ex} differs from {baseline}'s "
                                    f"{base_ex}; not paired")  # fmt: skip
                    continue
                common = sorted(set(ours) & set(theirs))
                if not common:
                    continue
                seeds.append(seed)
                ours_p, theirs_p = precision_of[(model, task, seed)], precision_of[(baseline, task, seed)]
                precisions.append(ours_p if ours_p == theirs_p else f"{ours_p} vs {theirs_p}")
                executions.update({execution_label(r.raw), execution_label(base[seed].raw)})
                for s in common:
                    key = {(1, 1): "a", (1, 0): "b", (0, 1): "c", (0, 0): "d"}[(ours[s], theirs[s])]
                    counts[key] += 1
                seed_diffs.append(sum(ours[s] - theirs[s] for s in common) / len(common))
                seed_pairs.append(len(common))
            n = sum(counts.values())
            if n == 0:
                continue
            a, b, c, d = counts["a"], counts["b"], counts["c"], counts["d"]
            lo, hi = paired_difference_interval(a, b, c, d)
            rows.append(PairedRow(
                task=task, model=model, baseline=baseline, pairs=n, seeds=seeds, model_rate=(a + b) / n,
                baseline_rate=(a + c) / n, diff=(b - c) / n, b=b, c=c, p_value=mcnemar_exact_p(b, c),
                ci_low=lo, ci_high=hi, precision=_precision_label(seeds, precisions), seed_diffs=seed_diffs,
                seed_pairs=seed_pairs, a=a,
            ))  # fmt: skip
    return PairedReport(rows, baseline, mode, sorted(executions), problems, sorted(unpaired))


def _precision_label(seeds: list[int], labels: list[str]) -> str:
    """One label when every seed's pair has it, else each seed's: "s0 fp32 vs bf16, s1 fp32"."""
    if len(set(labels)) == 1:
        return labels[0]
    return ", ".join(f"s{s} {x}" for s, x in zip(seeds, labels))


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def to_markdown(report: PairedReport) -> str:
    source = "eval_results.json" if report.mode is None else f"eval_results_{report.mode}.json"
    by_seed = any(len(r.seeds) > 1 for r in report.rows)
    lines = [
        f"**Do these trained networks differ from `{report.baseline}`'s?** (execution: "
        f"{'; '.join(report.executions) or '—'}, from {source}; whether the *architectures* differ is a "
        "question about training runs: `act_iace.analysis.claims`). Pairs: the same training seed and "
        "evaluation seed. Difference in percentage points with Newcombe's 95% interval (method 10); p: "
        "exact two-sided McNemar test; b: episodes only "
        f"the model solved, c: only `{report.baseline}` solved. Episodes are the unit: training-seed "
        "variance is not included"
        + ("; per seed: the difference on each training seed's pairs alone, the spread it leaves out. "
           if by_seed else ". ")
        + "Precision: the runs' training precision (run.json); "
        "\"A vs B\": the model's run trained in A, the baseline's in B, a confound of the difference.",
        "",
        f"| task | model | pairs | seeds | model % | {report.baseline} % | difference [95%] | "
        + ("per seed | " if by_seed else "")
        + "b | c | p | precision |",
        "|---|---|---|---|---|---|---|" + ("---|" if by_seed else "") + "---|---|---|---|",
    ]  # fmt: skip
    for r in report.rows:
        diff = f"{100 * r.diff:+.1f} [{100 * r.ci_low:+.1f}, {100 * r.ci_high:+.1f}]"
        if by_seed:
            diff += " | " + ", ".join(f"s{s} {100 * d:+.0f}" for s, d in zip(r.seeds, r.seed_diffs))
        seeds = ",".join(map(str, r.seeds))
        lines.append(f"| {r.task} | {r.model} | {r.pairs} | {seeds} | {_pct(r.model_rate)} | "
                     f"{_pct(r.baseline_rate)} | {diff} | {r.b} | {r.c} | {r.p_value:.3g} | "
                     f"{r.precision} |")  # fmt: skip
    return "\n".join(lines) + "\n"


def to_csv(report: PairedReport) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    fields = list(PairedRow.__dataclass_fields__)
    w.writerow(fields)
    for r in report.rows:
        w.writerow([" ".join(map(str, v)) if isinstance(v, list) else v for v in asdict(r).values()])
    return buf.getvalue()


def to_json(report: PairedReport) -> str:
    doc = {"baseline": report.baseline, "mode": report.mode, "executions": report.executions,
           "rows": [asdict(r) for r in report.rows], "unpaired": report.unpaired}  # fmt: skip
    return json.dumps(doc, indent=1) + "\n"


FORMATTERS = {"md": to_markdown, "csv": to_csv, "json": to_json}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m act_iace.analysis.paired", description=__doc__.splitlines()[0]
    )
    ap.add_argument("results", nargs="+", help="directories of run directories; LABEL=DIR names a variant "
                    "(its models become <model>[LABEL])")  # fmt: skip
    ap.add_argument("--mode", default=None, help="read eval/eval_results_<MODE>.json (chunk25, ensemble)")
    ap.add_argument("--baseline", default="act", help="the model every other one is paired with")
    ap.add_argument("--format", choices=sorted(FORMATTERS), default="md")
    ap.add_argument(
        "--train-seeds", default=None, help="only runs of these training seeds, e.g. 0 or 0,1 (default: all)"
    )
    args = ap.parse_args(argv)
    sources = parse_sources(args.results, args.mode)
    records = load_sources(sources, args.mode, parse_train_seeds(args.train_seeds))
    report = compare(records, baseline=args.baseline, mode=args.mode)
    for p in report.problems:
        print(f"warning: {p}", file=sys.stderr)
    if report.unpaired:
        names = ", ".join(report.unpaired)
        print(f"warning: no per-episode outcomes (results from before they were kept) in {names}: "
              "those seeds are left out of the pairing", file=sys.stderr)  # fmt: skip
    if not report.rows:
        where = ", ".join(args.results)
        raise UserError(f"--baseline {args.baseline}: no other model shares a task, training seed and "
                        f"evaluation seeds with it (per-episode outcomes kept) in {where}")  # fmt: skip
    sys.stdout.write(FORMATTERS[args.format](report))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "paired"))
