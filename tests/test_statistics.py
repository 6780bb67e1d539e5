"""The statistics of ``estimate``: intervals against published values, the SPRT's decisions
and its error rates."""

from __future__ import annotations

import math
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncguard.verifier.statistics import Sprt, proportion_interval

# 95 % intervals as tabulated in Newcombe (1998), "Two-sided confidence intervals for the
# single proportion: comparison of seven methods", Stat. Med. 17, Table II (method 5: exact,
# Clopper–Pearson; method 3: Wilson score without continuity correction).
CLOPPER_PEARSON = [
    (81, 263, 0.2527, 0.3676),
    (15, 148, 0.0578, 0.1617),
    (0, 20, 0.0, 0.1684),
    (1, 29, 0.0009, 0.1776),
]
WILSON = [
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
    (0, 20, 0.0, 0.1611),
    (1, 29, 0.0061, 0.1718),
]


@pytest.mark.parametrize(("k", "n", "low", "high"), CLOPPER_PEARSON)
def test_clopper_pearson_matches_published_values(k: int, n: int, low: float, high: float) -> None:
    iv = proportion_interval(k, n, confidence=0.95, method="clopper-pearson")
    assert iv.low == pytest.approx(low, abs=6e-5)
    assert iv.high == pytest.approx(high, abs=6e-5)


@pytest.mark.parametrize(("k", "n", "low", "high"), WILSON)
def test_wilson_matches_published_values(k: int, n: int, low: float, high: float) -> None:
    iv = proportion_interval(k, n, confidence=0.95, method="wilson")
    assert iv.low == pytest.approx(low, abs=6e-5)
    assert iv.high == pytest.approx(high, abs=6e-5)


def test_clopper_pearson_edge_cases_have_closed_forms() -> None:
    # k = 0: upper bound 1 - (α/2)^(1/n); k = n: lower bound (α/2)^(1/n)
    for n in (1, 7, 50):
        iv = proportion_interval(0, n, confidence=0.9)
        assert iv.low == 0.0
        assert iv.high == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-9)
        iv = proportion_interval(n, n, confidence=0.9)
        assert iv.high == 1.0
        assert iv.low == pytest.approx(0.05 ** (1 / n), rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 400).flatmap(lambda n: st.tuples(st.integers(0, n), st.just(n))))
def test_intervals_contain_the_estimate(kn: tuple[int, int]) -> None:
    k, n = kn
    exact = proportion_interval(k, n, method="clopper-pearson")
    wilson = proportion_interval(k, n, method="wilson")
    for iv in (exact, wilson):
        assert 0.0 <= iv.low <= k / n <= iv.high <= 1.0


def test_wider_confidence_gives_wider_intervals() -> None:
    narrow = proportion_interval(30, 100, confidence=0.8)
    wide = proportion_interval(30, 100, confidence=0.99)
    assert wide.low < narrow.low < narrow.high < wide.high


@pytest.mark.parametrize(("k", "n", "confidence"), [(1, 0, 0.95), (5, 4, 0.95), (1, 2, 1.0)])
def test_bad_interval_arguments_are_refused(k: int, n: int, confidence: float) -> None:
    with pytest.raises(ValueError):
        proportion_interval(k, n, confidence=confidence)


def test_sprt_boundaries_are_walds() -> None:
    sprt = Sprt(0.5, 0.1, 0.05, 0.1)
    # each success moves log L(0.4)/L(0.6) by log(2/3), each failure by log(3/2)
    step = math.log(1.5)
    upper, lower = math.log(0.9 / 0.05), math.log(0.1 / 0.95)
    runs_to_below = math.ceil(upper / step)
    assert sprt.decide(0, runs_to_below - 1) is None
    assert sprt.decide(0, runs_to_below) == "below"
    runs_to_at_least = math.ceil(-lower / step)
    assert sprt.decide(runs_to_at_least - 1, runs_to_at_least - 1) is None
    assert sprt.decide(runs_to_at_least, runs_to_at_least) == "at_least"


@pytest.mark.parametrize(
    ("threshold", "delta"), [(0.02, 0.05), (0.98, 0.05), (0.5, 0.0), (0.5, 0.5)]
)
def test_sprt_indifference_region_must_lie_inside_the_unit_interval(
    threshold: float, delta: float
) -> None:
    with pytest.raises(ValueError, match="indifference"):
        Sprt(threshold, delta)


def _sprt_run(sprt: Sprt, p: float, rng: random.Random, limit: int = 100_000) -> str | None:
    good = 0
    for n in range(1, limit + 1):
        good += rng.random() < p
        decided = sprt.decide(good, n)
        if decided is not None:
            return decided
    return None


def test_sprt_error_rates_stay_within_walds_bounds() -> None:
    """At the edges of the indifference region the SPRT errs at most about α (β); Wald's
    bounds give α/(1−β) ≈ 0.053 here. Over 1,000 runs (fixed seed), the count of errors is
    Binomial(1000, ≤ 0.053): above 80 with probability below 10⁻⁴ (the false-alarm rate)."""
    sprt = Sprt(0.7, 0.05, 0.05, 0.05)
    rng = random.Random(20261222)
    wrong_high = sum(_sprt_run(sprt, 0.75, rng) == "below" for _ in range(1000))
    wrong_low = sum(_sprt_run(sprt, 0.65, rng) == "at_least" for _ in range(1000))
    assert wrong_high <= 80
    assert wrong_low <= 80
    # far from the threshold it decides right, and quickly
    assert all(_sprt_run(sprt, 0.95, rng, limit=200) == "at_least" for _ in range(50))
    assert all(_sprt_run(sprt, 0.3, rng, limit=200) == "below" for _ in range(50))
