import pytest

from act_iace.evaluation.stats import pool_seeds, wilson_interval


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
