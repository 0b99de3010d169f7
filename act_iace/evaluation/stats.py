"""Success-rate statistics: Wilson score intervals and means over seeds."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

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
