"""What a grid can decide with training runs as the unit: how far the training seed moves a model, whether
the sign-flip test of `act_iace.analysis.claims` keeps its level under that spread, and how many
training runs a difference of a given size needs.

    python -m act_iace.analysis.seed_power results/cpu [--mode chunk25,ensemble] [--diff 8.5]
        [--power 0.8] [--alpha 0.05] [--sims 400] [--format md|json]

Three tables, per execution mode:
- **Spread**: per (task, model) with two or more training seeds, the variance of the seeds' success rates
  over the binomial variance one run's evaluation episodes would give if the seed did not matter
  (p(1 - p) / episodes at the seeds' pooled rate p): about 1 when the seed does not matter. The
  chi-square p tests that the seeds' rates are equal (scipy.stats.chi2_contingency). Per task, the
  between-seed variance (observed minus binomial, at least 0) averaged over the models, `sigma_b` (tasks
  with two or more such models).
- **Size**: a model compared with itself. Both "models" of a unit draw their true success rate from one
  Beta distribution with the task's mean rate and between-seed variance `sigma_b^2`; each run plays
  `episodes` episodes. Over `sims` simulated grids of n units, the share that the sign-flip test over the
  units (the claims' test) and the exact McNemar test over the pooled episodes (the episode-level test)
  reject at alpha. The first stays at or below alpha, up to the simulation's error (it is exact; with few
  units its attainable levels are coarse); the second is the rate at which episodes-as-the-unit declares
  two equal architectures different.
- **Runs needed**: the standard deviation of a unit's difference between two models, pooled over every
  (task, pair of models) of the results (each group's spread around its own mean, so that real
  differences do not inflate it), and the number of units (training runs per model, summed over the tasks
  of a claim) that Student's t test over the units needs to find `diff` points with the given power, at
  alpha and at alpha / 4 (Holm's first step for a claim of four comparisons; statsmodels' TTestPower).
  Divided by the tasks of a kind (4) or of all eight, that is the training seeds per cell; beside it, the
  smallest difference that 3 seeds per cell (12 units for a kind, 24 over all eight) find.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from itertools import combinations

import numpy as np
from scipy import stats

from act_iace.analysis.paired import index_results, outcomes
from act_iace.analysis.runs import RunRecord, load_sources, parse_sources
from act_iace.analysis.stats import mcnemar_exact_p, seed_variance_ratio
from act_iace.analysis.table import MODEL_ORDER, TASK_ORDER, mode_title
from act_iace.user_errors import UserError, run_main

UNITS = (3, 6, 12, 24)  # simulated grid sizes: 3 seeds of one task, ..., 3 seeds of eight tasks
TASKS_PER_SCOPE = {"a kind (4 tasks)": 4, "all 8 tasks": 8}


@dataclass(frozen=True)
class SpreadRow:
    task: str
    model: str
    seeds: list[int]
    rates: list[float]  # success per seed, in [0, 1]
    episodes: int  # per seed (the smallest)
    ratio: float  # variance over seeds / mean binomial variance (nan when the binomial variance is 0)
    chi2_p: float  # equal rates over seeds


@dataclass(frozen=True)
class TaskSpread:
    task: str
    mean_rate: float
    sigma_b: float  # between-seed standard deviation of one model's success rate, averaged over models
    episodes: int


@dataclass(frozen=True)
class SizeRow:
    task: str
    units: int
    sign_flip: float  # share of simulated same-model grids the sign-flip test rejects
    mcnemar: float  # ... the exact McNemar over pooled episodes rejects


@dataclass(frozen=True)
class RunsNeeded:
    sd_unit: float  # standard deviation of one unit's model-minus-rival difference (fraction)
    groups: int  # (task, model pair) groups it is pooled over
    df: int
    diff: float  # the difference to find (fraction)
    units: dict[str, int | None]  # "alpha" / "alpha/4" -> units needed (None: beyond 10000)
    seeds_per_cell: dict[str, dict[str, int | None]]  # alpha label -> scope -> seeds per cell
    # alpha label -> scope -> the smallest difference (fraction) 3 seeds per cell find with that power
    detectable_3_seeds: dict[str, dict[str, float]]


def spread(records: Sequence[RunRecord]) -> tuple[list[SpreadRow], list[TaskSpread]]:
    results, _ = index_results(records, [])
    rows = []
    for (model, task), by_seed in results.items():
        if len(by_seed) < 2:
            continue
        seeds = sorted(by_seed)
        succ = [by_seed[s].successes for s in seeds]
        eps = [by_seed[s].episodes for s in seeds]
        rates = [k / n for k, n in zip(succ, eps)]
        ratio, chi2_p = seed_variance_ratio(succ, eps)
        rows.append(SpreadRow(task, model, seeds, rates, min(eps), ratio, chi2_p))

    def rank(name: str, known: Sequence[str]) -> int:
        return known.index(name) if name in known else len(known)

    rows.sort(key=lambda r: (rank(r.task, TASK_ORDER), rank(r.model, MODEL_ORDER), r.model))
    tasks = []
    for task in dict.fromkeys(r.task for r in rows):
        mine = [r for r in rows if r.task == task]
        if len(mine) < 2:
            continue  # one model: nothing to compare it with (an anchor task with one model's seeds)
        # observed minus binomial variance (var * (1 - 1 / ratio)); none when the binomial variance is 0
        between = [
            0.0
            if math.isnan(r.ratio) or r.ratio == 0
            else max(0.0, np.var(r.rates, ddof=1) * (1 - 1 / r.ratio))
            for r in mine
        ]
        mean_rate = float(np.mean([p for r in mine for p in r.rates]))
        tasks.append(
            TaskSpread(task, mean_rate, float(np.sqrt(np.mean(between))), min(r.episodes for r in mine))
        )
    return rows, tasks


def _beta(mean: float, sd: float, rng: np.random.Generator, size: tuple[int, ...]) -> np.ndarray:
    """Rates with this mean and standard deviation (a Beta by moments; the sd capped below its maximum)."""
    mean = min(max(mean, 1e-3), 1 - 1e-3)
    var = min(sd**2, 0.99 * mean * (1 - mean))
    if var <= 0:
        return np.full(size, mean)
    k = mean * (1 - mean) / var - 1
    return rng.beta(mean * k, (1 - mean) * k, size=size)


def size_of_tests(t: TaskSpread, units: int, sims: int, alpha: float, seed: int = 0) -> SizeRow:
    """Simulated rejection rates of a model against itself (module docstring, 'Size')."""
    rng = np.random.default_rng(seed)
    rates = _beta(t.mean_rate, t.sigma_b, rng, (sims, units, 2))
    ok = rng.random((sims, units, t.episodes, 2)) < rates[:, :, None, :]  # each run's episodes
    diffs = ok.mean(axis=2)[..., 0] - ok.mean(axis=2)[..., 1]
    b = (ok[..., 0] & ~ok[..., 1]).sum(axis=(1, 2))
    c = (~ok[..., 0] & ok[..., 1]).sum(axis=(1, 2))
    exact = units <= 12
    res = stats.permutation_test(
        (diffs,), np.mean, permutation_type="samples", vectorized=True, axis=-1,
        n_resamples=np.inf if exact else 499, rng=rng,
    )  # fmt: skip
    flat = np.all(diffs == 0, axis=-1)  # no difference at all: p = 1
    sign_flip = float(np.mean((res.pvalue < alpha) & ~flat))
    mcnemar = float(np.mean([mcnemar_exact_p(int(x), int(y)) < alpha for x, y in zip(b, c)]))
    return SizeRow(t.task, units, sign_flip, mcnemar)


def unit_sd(records: Sequence[RunRecord]) -> tuple[float, int, int]:
    """The pooled within-group standard deviation of unit differences (module docstring, 'Runs needed')."""
    results, _ = index_results(records, [])
    ss, df, groups = 0.0, 0, 0
    tasks = {t for _, t in results}
    for task in tasks:
        models = [m for m in MODEL_ORDER if (m, task) in results]
        for m, r in combinations(models, 2):
            diffs = []
            for seed in sorted(set(results[(m, task)]) & set(results[(r, task)])):
                ours, theirs = outcomes(results[(m, task)][seed]), outcomes(results[(r, task)][seed])
                if ours is None or theirs is None or not (common := set(ours) & set(theirs)):
                    continue
                diffs.append(sum(ours[s] - theirs[s] for s in common) / len(common))
            if len(diffs) >= 2:
                ss += float(np.sum((np.array(diffs) - np.mean(diffs)) ** 2))
                df += len(diffs) - 1
                groups += 1
    return (math.sqrt(ss / df) if df else math.nan), groups, df


def runs_needed(sd: float, groups: int, df: int, diff: float, power: float, alpha: float) -> RunsNeeded:
    from statsmodels.stats.power import TTestPower

    units: dict[str, int | None] = {}
    for label, level in (("alpha", alpha), ("alpha/4", alpha / 4)):
        try:
            n = TTestPower().solve_power(effect_size=diff / sd, alpha=level, power=power)
            units[label] = int(math.ceil(float(np.squeeze(n))))
        except (ValueError, RuntimeError):
            units[label] = None
        if units[label] is not None and units[label] > 10000:
            units[label] = None
    per_cell = {
        label: {scope: None if n is None else math.ceil(n / k) for scope, k in TASKS_PER_SCOPE.items()}
        for label, n in units.items()
    }
    detectable = {
        label: {
            scope: sd * float(np.squeeze(TTestPower().solve_power(nobs=3 * k, alpha=level, power=power)))
            for scope, k in TASKS_PER_SCOPE.items()
        }
        for label, level in (("alpha", alpha), ("alpha/4", alpha / 4))
    }
    return RunsNeeded(sd, groups, df, diff, units, per_cell, detectable)


def _g(x: float) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2g}"


def to_markdown(mode: str | None, rows: list[SpreadRow], tasks: list[TaskSpread], sizes: list[SizeRow],
                need: RunsNeeded, alpha: float, power: float) -> str:  # fmt: skip
    title = mode_title(mode)
    out = [f"**Spread over training seeds** ({title}): variance of the seeds' success over the binomial "
           "variance of one run's episodes (1: the seed does not matter); chi-square p: equal rates.", "",
           "| task | model | seeds | success per seed (%) | variance / binomial | chi-square p |",
           "|---|---|---|---|---:|---:|"]  # fmt: skip
    for r in rows:
        per = ", ".join(f"{100 * p:.0f}" for p in r.rates)
        out.append(f"| {r.task} | {r.model} | {','.join(map(str, r.seeds))} | {per} | {_g(r.ratio)} | "
                   f"{_g(r.chi2_p)} |")  # fmt: skip
    out += ["", f"**A model against itself** ({title}): the share of simulated grids in which each test "
            f"rejects at alpha = {alpha}, the models' rates drawn per run with the task's between-seed "
            "spread (sigma_b). The sign-flip test over runs is the claims' test; McNemar over the pooled "
            "episodes treats episodes as the unit.", "",
            "| task | mean success | sigma_b (points) | runs | sign-flip over runs | McNemar over episodes |",
            "|---|---:|---:|---:|---:|---:|"]  # fmt: skip
    spread_of = {t.task: t for t in tasks}
    for s in sizes:
        t = spread_of[s.task]
        out.append(f"| {s.task} | {100 * t.mean_rate:.0f}% | {100 * t.sigma_b:.1f} | {s.units} | "
                   f"{100 * s.sign_flip:.1f}% | {100 * s.mcnemar:.1f}% |")  # fmt: skip
    n = need.units
    out += ["", f"**Training runs needed** ({title}): one unit's difference between two models has a "
            f"standard deviation of {100 * need.sd_unit:.1f} points (pooled over {need.groups} "
            f"(task, model pair) groups, {need.df} d.f.). To find {100 * need.diff:.1f} points with "
            f"{100 * power:.0f}% power "
            f"(Student's t over units), a comparison needs {n['alpha'] or '> 10000'} units at "
            f"alpha = {alpha} and {n['alpha/4'] or '> 10000'} at alpha / 4:", "",
            "| level | units | seeds per cell, " + " | seeds per cell, ".join(TASKS_PER_SCOPE)
            + " | " + " | ".join(f"3 seeds find (points), {s}" for s in TASKS_PER_SCOPE) + " |",
            "|---|---:|" + "---:|" * 2 * len(TASKS_PER_SCOPE)]  # fmt: skip
    for label, units in n.items():
        cells, found = need.seeds_per_cell[label], need.detectable_3_seeds[label]
        out.append(f"| {label} | {units or '> 10000'} | "
                   + " | ".join(str(cells[s] or "—") for s in TASKS_PER_SCOPE) + " | "
                   + " | ".join(f"{100 * found[s]:.1f}" for s in TASKS_PER_SCOPE) + " |")  # fmt: skip
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m act_iace.analysis.seed_power",
                                 description=__doc__.splitlines()[0])  # fmt: skip
    ap.add_argument("results", nargs="+", help="directories of run directories")
    ap.add_argument("--mode", default=None, help="comma-separated modes (chunk25,ensemble); default primary")
    ap.add_argument("--diff", type=float, default=8.5, help="difference to find, in points (default 8.5)")
    ap.add_argument("--power", type=float, default=0.8)
    ap.add_argument("--alpha", type=float, default=0.05)
    ap.add_argument("--sims", type=int, default=400, help="simulated grids per size row (default 400)")
    ap.add_argument("--format", choices=["md", "json"], default="md")
    args = ap.parse_args(argv)
    if not 0 < args.alpha < 1 or not 0 < args.power < 1:
        raise UserError(f"--alpha {args.alpha} / --power {args.power}: both must be in (0, 1)")
    if not 0 < args.diff <= 100:
        raise UserError(f"--diff {args.diff}: must be in (0, 100] points")
    if args.sims < 10:
        raise UserError(f"--sims {args.sims}: must be >= 10")
    modes: list[str | None] = [None] if args.mode is None else [m.strip() for m in args.mode.split(",")]
    if args.mode is not None and not all(modes):
        raise UserError(f"--mode {args.mode!r}: an empty mode")
    docs, texts = [], []
    for mode in modes:
        records = load_sources(parse_sources(args.results, mode), mode)
        rows, tasks = spread(records)
        if not rows:
            raise UserError(f"results: no (task, model) with two or more training seeds in {args.results}")
        sizes = [size_of_tests(t, n, args.sims, args.alpha) for t in tasks for n in UNITS]
        need = runs_needed(*unit_sd(records), args.diff / 100, args.power, args.alpha)
        docs.append({"mode": mode, "spread": [asdict(r) for r in rows], "tasks": [asdict(t) for t in tasks],
                     "size": [asdict(s) for s in sizes], "runs_needed": asdict(need)})  # fmt: skip
        texts.append(to_markdown(mode, rows, tasks, sizes, need, args.alpha, args.power))
    if args.format == "json":
        sys.stdout.write(
            json.dumps({"alpha": args.alpha, "power": args.power, "modes": docs}, indent=1) + "\n"
        )
    else:
        sys.stdout.write("\n".join(texts))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main, "seed_power"))
