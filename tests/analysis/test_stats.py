import math

import pytest

from act_iace.analysis.stats import (
    mcnemar_exact_p,
    mean_interval,
    paired_difference_interval,
    pool_seeds,
    wilson_interval,
)


@pytest.mark.parametrize(
    "s, n, lo, hi",
    [
        # Hand-computed: centre = (p + z^2/2n) / (1 + z^2/n), half = z/(1 + z^2/n) sqrt(p(1-p)/n + z^2/4n^2)
        (22, 25, 0.70045, 0.95834),
        (0, 10, 0.0, 0.27753),  # upper = z^2 / (n + z^2)
        (10, 10, 0.72247, 1.0),  # lower = n / (n + z^2)
        (5, 10, 0.23659, 0.76341),
    ],
)
def test_wilson_hand_computed(s, n, lo, hi):
    got_lo, got_hi = wilson_interval(s, n)
    assert got_lo == pytest.approx(lo, abs=1e-4)
    assert got_hi == pytest.approx(hi, abs=1e-4)


def test_wilson_rejects_bad_counts():
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(11, 10)
    with pytest.raises(ValueError, match="n must be positive"):
        wilson_interval(0, 0)


def test_pool_seeds_mean_of_rates_and_pooled_interval():
    # seeds: 20/25 = 0.8, 5/10 = 0.5 -> mean 0.65; pooled 25/35 for the interval
    c = pool_seeds([(20, 25), (5, 10)])
    assert c.mean == pytest.approx(0.65)
    assert (c.successes, c.episodes, c.seeds) == (25, 35, 2)
    assert (c.lo, c.hi) == pytest.approx(wilson_interval(25, 35))
    # 25/35: p = 0.714286 -> hand-computed Wilson [0.5495, 0.8367]
    assert c.lo == pytest.approx(0.5494, abs=1e-3)
    assert c.hi == pytest.approx(0.8367, abs=1e-3)


def test_pool_seeds_rejects_empty_and_invalid():
    with pytest.raises(ValueError, match="no seeds"):
        pool_seeds([])
    with pytest.raises(ValueError, match="invalid"):
        pool_seeds([(3, 2)])


@pytest.mark.parametrize(
    "b, c, p",
    [
        (1, 7, 18 / 256),  # 2 * P(X <= 1), X ~ Bin(8, 1/2) = 2 * (1 + 8) / 256
        (7, 1, 18 / 256),  # symmetric
        (0, 5, 2 / 32),  # 2 * (1/2)^5
        (3, 3, 1.0),  # 2 * P(X <= 3) for Bin(6, 1/2) = 2 * 42/64 > 1: capped
        (0, 0, 1.0),  # no discordant pairs: no evidence either way
        (6, 16, 220112 / 2**22),  # 2 * sum_{k<=6} C(22, k) / 2^22 = 2 * 110056 / 4194304
    ],
)
def test_mcnemar_exact_hand_computed(b, c, p):
    assert mcnemar_exact_p(b, c) == pytest.approx(p, rel=1e-12)


@pytest.mark.parametrize(
    "abcd, lo, hi",
    [
        # Bentur et al. 2009 (Fagerland, Lydersen & Laake 2017, ch. 8): a=1, b=1, c=7, d=12, n=21.
        # p1 = 2/21, p2 = 8/21, Wilson (0.02652, 0.28914) and (0.20751, 0.59121); ad - bc = 5 <= n/2 so
        # phi = 0: lower = -0.28571 - sqrt(0.06872^2 + 0.21026^2),
        #          upper = -0.28571 + sqrt(0.17344^2 + 0.19391^2)
        ((1, 1, 7, 12), -0.50692, -0.02556),
        # Cavo et al. 2012 (same chapter): a=59, b=6, c=16, d=80, n=161; ad - bc = 4624 > n/2, so
        # phi = (4624 - 80.5) / sqrt(65 * 96 * 75 * 86) = 0.71617
        ((59, 6, 16, 80), -0.11862, -0.00463),
        # ad - bc = -2 < 0: phi = -2 / sqrt(8 * 2 * 4 * 6) = -0.10206
        ((3, 5, 1, 1), -0.04354, 0.68471),
    ],
)
def test_newcombe_paired_interval_hand_computed(abcd, lo, hi):
    got_lo, got_hi = paired_difference_interval(*abcd)
    assert got_lo == pytest.approx(lo, abs=1e-5)
    assert got_hi == pytest.approx(hi, abs=1e-5)


def test_newcombe_paired_interval_edges():
    lo, hi = paired_difference_interval(0, 0, 0, 10)  # all fail in both: difference 0, interval around it
    assert lo < 0 < hi and hi == pytest.approx(wilson_interval(0, 10)[1])  # phi = 0: u1 - p1 on the upper
    lo, hi = paired_difference_interval(0, 10, 0, 0)  # model always, baseline never
    assert hi == 1.0 and 0 < lo < 1
    with pytest.raises(ValueError, match="no pairs"):
        paired_difference_interval(0, 0, 0, 0)
    with pytest.raises(ValueError, match=">= 0"):
        mcnemar_exact_p(-1, 2)


@pytest.mark.parametrize("s, n", [(0, 10), (3, 10), (10, 10), (37, 50), (1, 100)])
def test_wilson_agrees_with_statsmodels(s, n):
    from statsmodels.stats.proportion import proportion_confint

    from act_iace.analysis.stats import wilson_interval

    assert wilson_interval(s, n) == pytest.approx(proportion_confint(s, n, method="wilson"), abs=1e-12)


def test_sign_flip_exact_and_drawn():
    import itertools

    import numpy as np

    from act_iace.analysis.stats import EXACT_SIGN_FLIP_UNITS, sign_flip_p, smallest_sign_flip_p

    d = np.array([0.3, 0.1, -0.2, 0.4, 0.25, -0.05, 0.15])
    means = [np.mean(np.array(sgn) * d) for sgn in itertools.product((1, -1), repeat=d.size)]
    assert sign_flip_p(d) == pytest.approx(np.mean(np.abs(means) >= abs(d.mean()) - 1e-12))
    assert sign_flip_p([0.2] * 5) == pytest.approx(smallest_sign_flip_p(5)) == pytest.approx(2 / 32)
    assert sign_flip_p([0.4]) == 1.0 and sign_flip_p([0.0, 0.0, 0.0]) == 1.0 and sign_flip_p([]) == 1.0
    # beyond the exact limit the patterns are drawn: close to the exact answer, and reproducible
    big = np.tile(d, 3)[: EXACT_SIGN_FLIP_UNITS + 2]
    drawn = sign_flip_p(big)
    assert drawn == sign_flip_p(big)
    n = big.size
    signs = ((np.arange(2**n)[:, None] >> np.arange(n)) & 1) * 2 - 1  # every sign pattern
    exact = np.mean(np.abs((signs * big).mean(axis=1)) >= abs(big.mean()) - 1e-12)
    assert drawn == pytest.approx(exact, abs=0.01)


def test_equal_differences_have_no_t_interval_whatever_the_rounding():
    lo, hi = mean_interval([0.2, 0.2, 0.2])  # np.std leaves ~3e-17 here; the interval is undefined
    assert math.isnan(lo) and math.isnan(hi)
