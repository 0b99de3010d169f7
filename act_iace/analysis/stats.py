"""Success-rate statistics: Wilson score intervals, means over seeds, paired comparisons of two trained
networks over episodes (McNemar, Newcombe's interval), and comparisons of two models over training runs
(the sign-flip permutation test, the t interval and Holm's correction, through scipy and statsmodels).

Two questions, two units (CONTRIBUTING.md, 'Statistics'): "do these two trained networks differ?" has the
episode as its unit (`mcnemar_exact_p`, `paired_difference_interval`); "is architecture A better than B?"
has the training run as its unit (`sign_flip_p`, `mean_interval`, `holm`), because retraining a model with
another seed moves it far more than the episodes of one run vary."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as _scipy_stats

Z95 = 1.959963984540054  # two-sided 95% normal quantile


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion, as fractions in [0, 1].

    Unlike the normal (Wald) interval it stays inside [0, 1] and is not degenerate at 0/n or n/n,
    which matters at the 25-episode scale of the paper.
    """
    if n <= 0:
        raise ValueError(f"wilson_interval: n must be positive, got {n}")
    if not 0 <= successes <= n:
        raise ValueError(f"wilson_interval: successes must be in [0, {n}], got {successes}")
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = (z / denom) * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    # Clamp rounding noise at the boundaries (0/n gives lo = -1e-17 otherwise).
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class CellStats:
    """One table cell: several seeds' (successes, episodes) pooled into a rate and an interval."""

    mean: float  # mean over seeds of each seed's success rate, in [0, 1]
    lo: float  # Wilson 95% interval from the pooled counts, in [0, 1]
    hi: float
    successes: int  # pooled over seeds
    episodes: int  # pooled over seeds
    seeds: int


def pool_seeds(counts: Sequence[tuple[int, int]], z: float = Z95) -> CellStats:
    """Combine per-seed ``(successes, episodes)`` pairs into one cell.

    The point estimate is the mean over seeds of the per-seed rates (each training seed weighs the
    same); the interval is Wilson's on the pooled counts sum(successes) / sum(episodes). With equal
    episode counts per seed the two centres coincide.
    """
    if not counts:
        raise ValueError("pool_seeds: no seeds given")
    for s, n in counts:
        if n <= 0 or not 0 <= s <= n:
            raise ValueError(f"pool_seeds: invalid (successes, episodes) = ({s}, {n})")
    mean = sum(s / n for s, n in counts) / len(counts)
    succ = sum(s for s, _ in counts)
    eps = sum(n for _, n in counts)
    lo, hi = wilson_interval(succ, eps, z)
    return CellStats(mean=mean, lo=lo, hi=hi, successes=succ, episodes=eps, seeds=len(counts))


def mcnemar_exact_p(b: int, c: int) -> float:
    """Exact two-sided McNemar p-value from the discordant pair counts `b` and `c`.

    Under "no difference" each discordant pair falls either way with probability 1/2, so b ~ Bin(b + c,
    1/2); the p-value is twice the smaller tail, capped at 1 (1 when there are no discordant pairs).
    """
    if b < 0 or c < 0:
        raise ValueError(f"mcnemar_exact_p: counts must be >= 0, got b={b}, c={c}")
    if b + c == 0:
        return 1.0
    # the binomial test of b out of b + c at 1/2; for a symmetric null its two-sided p is twice the tail
    return float(_scipy_stats.binomtest(b, b + c, 0.5).pvalue)


def paired_difference_interval(a: int, b: int, c: int, d: int, z: float = Z95) -> tuple[float, float]:
    """95% interval for p1 - p2 from paired binary outcomes: Newcombe's method 10 (square-and-add of
    Wilson intervals, with a correlation term), as fractions in [-1, 1].

    Pairs: a = both succeed, b = first only, c = second only, d = both fail; p1 = (a + b) / n,
    p2 = (a + c) / n, difference (b - c) / n. With (l1, u1), (l2, u2) the Wilson intervals of p1 and p2:

        lower = D - sqrt((p1 - l1)^2 - 2 phi (p1 - l1)(u2 - p2) + (u2 - p2)^2)
        upper = D + sqrt((p2 - l2)^2 - 2 phi (p2 - l2)(u1 - p1) + (u1 - p1)^2)

    phi estimates the correlation of the two outcomes: (ad - bc) / sqrt((a+b)(c+d)(a+c)(b+d)), with
    ad - bc replaced by ad - bc - n/2 when it exceeds n/2 and by 0 when it lies in [0, n/2], and phi = 0
    when a margin is empty (Newcombe, Stat. Med. 17:2635-2650, 1998; the form of Fagerland, Lydersen &
    Laake, "Statistical Analysis of Contingency Tables", 2017, ch. 8, and of Altman et al., "Statistics
    with Confidence", 2000). The pairs are treated as independent.
    """
    if min(a, b, c, d) < 0:
        raise ValueError(f"paired_difference_interval: counts must be >= 0, got {(a, b, c, d)}")
    n = a + b + c + d
    if n == 0:
        raise ValueError("paired_difference_interval: no pairs")
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = wilson_interval(a + b, n, z)
    l2, u2 = wilson_interval(a + c, n, z)
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    phi = 0.0
    if margins > 0:
        cross = a * d - b * c
        if cross > n / 2:
            phi = (cross - n / 2) / math.sqrt(margins)
        elif cross < 0:
            phi = cross / math.sqrt(margins)
    diff = p1 - p2
    lower = diff - math.sqrt(max(0.0, (p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2))
    upper = diff + math.sqrt(max(0.0, (p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2))
    return max(-1.0, lower), min(1.0, upper)


def _log_comb(n: int, k: int) -> float:
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def _binom_pmf(n: int, p: float) -> list[float]:
    """P(X = k) for X ~ Bin(n, p), k = 0..n, computed in log space (stable for n in the thousands)."""
    if p <= 0.0 or p >= 1.0:
        return [1.0 if k == round(p * n) else 0.0 for k in range(n + 1)]
    lp, lq = math.log(p), math.log1p(-p)
    return [math.exp(_log_comb(n, k) + k * lp + (n - k) * lq) for k in range(n + 1)]


@functools.lru_cache(maxsize=4096)
def _lower_critical(m: int, alpha: float) -> int:
    """The largest k with `mcnemar_exact_p(k, m - k)` <= alpha (-1 when there is none): with m discordant
    pairs, the exact McNemar test rejects exactly when min(b, c) <= k. The same exact tail as
    `mcnemar_exact_p`, grown one term at a time."""
    tail, k = 0, -1
    for j in range(m // 2 + 1):
        tail += math.comb(m, j)
        if min(1.0, 2.0 * tail / 2**m) > alpha:
            break
        k = j
    return k


def mcnemar_power(pairs: int, discordant: float, diff: float, alpha: float = 0.05) -> float:
    """Probability that the exact two-sided McNemar test at level `alpha` (`mcnemar_exact_p` <= alpha)
    finds the *model* better, over `pairs` independent pairs of episodes.

    The alternative: each pair is discordant with probability `discordant` (b + c ~ Bin(pairs,
    discordant)), and the success rates differ by `diff` = P(b) - P(c), so a discordant pair is the
    model's with probability (discordant + diff) / (2 discordant). Exact: a sum over the number of
    discordant pairs m of P(m) * P(b >= the test's critical value for m); rejections with b < c (the
    model found *worse*) are not counted. Needs 0 < discordant <= 1 and |diff| <= discordant.
    """
    if pairs < 1:
        raise ValueError(f"mcnemar_power: pairs must be >= 1, got {pairs}")
    if not 0.0 < discordant <= 1.0:
        raise ValueError(f"mcnemar_power: discordant must be in (0, 1], got {discordant}")
    if abs(diff) > discordant + 1e-12:
        raise ValueError(f"mcnemar_power: |diff| = {abs(diff)} exceeds the discordant rate {discordant}")
    q = min(1.0, max(0.0, (discordant + diff) / (2.0 * discordant)))
    p_m = _binom_pmf(pairs, discordant)
    power = 0.0
    for m in range(1, pairs + 1):
        k = _lower_critical(m, alpha)
        if k < 0:
            continue  # too few discordant pairs to ever reject
        pmf_b = _binom_pmf(m, q)
        power += p_m[m] * sum(pmf_b[m - k :])
    return min(1.0, power)


def detectable_difference(
    pairs: int, discordant: float, power: float = 0.8, alpha: float = 0.05, tol: float = 1e-3
) -> float | None:
    """The smallest difference in success rate (a fraction) that `mcnemar_power` finds with probability
    >= `power` over `pairs` pairs with that discordant rate, to within `tol`; None when even
    diff = discordant (every discordant pair the model's) does not reach it."""
    if not 0.0 < power < 1.0:
        raise ValueError(f"detectable_difference: power must be in (0, 1), got {power}")
    if mcnemar_power(pairs, discordant, discordant, alpha) < power:
        return None
    lo, hi = 0.0, discordant  # power(lo) < target <= power(hi); power grows with diff
    while hi - lo > tol:
        mid = (lo + hi) / 2
        if mcnemar_power(pairs, discordant, mid, alpha) >= power:
            hi = mid
        else:
            lo = mid
    return hi


# Above this many units the sign-flip test draws random sign patterns instead of enumerating all 2^n.
EXACT_SIGN_FLIP_UNITS = 16
SIGN_FLIP_RESAMPLES = 99_999


def sign_flip_p(diffs: Sequence[float], seed: int = 0) -> float:
    """Two-sided p of the paired sign-flip permutation test that the mean of `diffs` is 0.

    Each value is one unit's difference between two models (one training seed on one task: the two runs'
    success rates on the same evaluation episodes). Under the null that the two architectures are
    exchangeable, each difference is as likely to have either sign, so the test compares the observed mean
    with the means of every sign pattern (scipy.stats.permutation_test, one sample, exact up to
    EXACT_SIGN_FLIP_UNITS units, else SIGN_FLIP_RESAMPLES random patterns from `seed`). It assumes nothing
    about the shape of the differences; with n units its smallest attainable p is `smallest_sign_flip_p(n)`
    (0.25 with 3). 1.0 for fewer than two units or all differences zero.
    """
    d = np.asarray(diffs, dtype=float)
    if d.ndim != 1:
        raise ValueError(f"sign_flip_p: diffs must be one-dimensional, got shape {d.shape}")
    if d.size < 2 or not np.any(d):
        return 1.0  # one unit's sign says nothing: both signs are one pattern each, p = 1
    exact = d.size <= EXACT_SIGN_FLIP_UNITS
    res = _scipy_stats.permutation_test(
        (d,), np.mean, permutation_type="samples", vectorized=True, alternative="two-sided",
        n_resamples=np.inf if exact else SIGN_FLIP_RESAMPLES, rng=np.random.default_rng(seed),
    )  # fmt: skip
    return float(min(1.0, res.pvalue))


def smallest_sign_flip_p(n: int) -> float:
    """The smallest two-sided p the exact sign-flip test can give with `n` units: 2 / 2^n (1 for n <= 1)."""
    return 1.0 if n <= 1 else 2.0 / 2**n


def mean_interval(diffs: Sequence[float], confidence: float = 0.95) -> tuple[float, float]:
    """Student's t interval for the mean of `diffs` (one value per unit), from scipy.stats.ttest_1samp;
    (nan, nan) with fewer than two units or no spread (a t interval needs an estimate of the variance)."""
    d = np.asarray(diffs, dtype=float)
    if d.size < 2 or float(np.ptp(d)) == 0.0:  # all equal (np.std can leave ~1e-17 of rounding)
        return math.nan, math.nan
    ci = _scipy_stats.ttest_1samp(d, 0.0).confidence_interval(confidence)
    return float(ci.low), float(ci.high)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values of one family of tests (statsmodels.stats.multitest): rejecting
    where the adjusted p < alpha keeps the chance of any false rejection in the family at most alpha."""
    if not p_values:
        return []
    from statsmodels.stats.multitest import multipletests  # statsmodels is slow to import

    return [float(p) for p in multipletests(list(p_values), method="holm")[1]]


def seed_variance_ratio(successes: Sequence[int], episodes: Sequence[int]) -> tuple[float, float]:
    """How far the training seed moves a model: the variance of several runs' success rates (one per
    training seed, `successes[i]` of `episodes[i]`) over the binomial variance one run's episodes give at
    the runs' pooled rate (about 1 when the seed does not matter; nan when that rate is 0 or 1), and the
    chi-square p that the runs' rates are equal (scipy.stats.chi2_contingency; 1 when no run or every run
    succeeded). Needs two runs or more."""
    if len(successes) < 2 or len(successes) != len(episodes):
        raise ValueError(
            f"seed_variance_ratio: needs two runs or more, got {len(successes)} / {len(episodes)}"
        )
    rates = [k / n for k, n in zip(successes, episodes)]
    pooled = sum(successes) / sum(episodes)  # under "the seed does not matter", every run's rate
    binomial = pooled * (1 - pooled) / float(np.mean(episodes))
    ratio = float(np.var(rates, ddof=1)) / binomial if binomial > 0 else math.nan
    table = np.array([list(successes), [n - k for k, n in zip(successes, episodes)]])
    chi2_p = 1.0 if (table.sum(axis=1) == 0).any() else float(_scipy_stats.chi2_contingency(table)[1])
    return ratio, chi2_p
