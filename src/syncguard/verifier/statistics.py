"""The statistics of ``syncguard estimate``: binomial confidence intervals and Wald's
sequential probability ratio test, over runs that each either meet an event or do not.

The intervals come from scipy (``scipy.stats.binomtest(...).proportion_ci``), not from formulas
written here: Clopper–Pearson ("exact", never below its confidence) and Wilson (the score
interval, shorter, close to its confidence on average). scipy is imported in this module only.

The SPRT (Wald 1945) decides between ``P ≥ θ + δ`` and ``P ≤ θ − δ`` for a threshold θ and an
indifference half-width δ, with error probabilities at most α (saying ``P < θ`` when
``P ≥ θ + δ``) and β (saying ``P ≥ θ`` when ``P ≤ θ − δ``) — Wald's bounds, which hold for the
test run to its decision; inside the indifference region either answer may come. It is stopped
at a maximum number of runs, undecided (``unknown``), which only lowers both error rates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from syncguard.model.estimation import INTERVAL_METHODS, IntervalMethod, sprt_problems

__all__ = ["INTERVAL_METHODS", "Interval", "IntervalMethod", "Sprt", "proportion_interval"]

_SCIPY_METHOD: dict[IntervalMethod, str] = {"clopper-pearson": "exact", "wilson": "wilson"}


@dataclass(frozen=True)
class Interval:
    """A confidence interval ``[low, high]`` for a probability."""

    low: float
    high: float
    confidence: float
    method: IntervalMethod

    @property
    def width(self) -> float:
        return self.high - self.low


def proportion_interval(
    successes: int,
    runs: int,
    *,
    confidence: float = 0.95,
    method: IntervalMethod = "clopper-pearson",
) -> Interval:
    """The confidence interval of a binomial proportion ``successes / runs``.

    Raises
    ------
    ValueError
        If ``runs`` is 0, ``successes`` is not in ``0..runs``, ``confidence`` not in (0, 1)
        or ``method`` unknown.
    """
    from scipy.stats import binomtest  # the one import of scipy (it takes a second)

    if runs < 1 or not 0 <= successes <= runs:
        raise ValueError(
            f"an interval needs 0 <= successes <= runs and runs >= 1: {successes}/{runs}"
        )
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"the confidence must be strictly between 0 and 1, not {confidence}")
    if method not in _SCIPY_METHOD:
        raise ValueError(f"unknown interval method {method!r}")
    ci = binomtest(successes, runs).proportion_ci(
        confidence_level=confidence, method=_SCIPY_METHOD[method]
    )
    # scipy gives numpy floats, and Wilson's bounds can stray from [0, 1] by a rounding error
    low = min(max(float(ci.low), 0.0), 1.0)
    high = min(max(float(ci.high), 0.0), 1.0)
    return Interval(low, high, confidence, method)


SprtDecision = Literal["at_least", "below"]


@dataclass(frozen=True)
class Sprt:
    """Wald's SPRT for "P ≥ threshold" with indifference half-width ``delta``.

    ``alpha`` bounds the probability of deciding ``below`` when ``P ≥ threshold + delta``;
    ``beta`` that of deciding ``at_least`` when ``P ≤ threshold − delta``.

    Raises
    ------
    ValueError
        If the indifference region ``[threshold − delta, threshold + delta]`` does not lie
        strictly inside (0, 1), or ``alpha``/``beta`` are not in (0, 0.5].
    """

    threshold: float
    delta: float = 0.05
    alpha: float = 0.05
    beta: float = 0.05

    def __post_init__(self) -> None:
        problems = sprt_problems(self.threshold, self.delta, self.alpha, self.beta)
        if problems:
            raise ValueError("; ".join(problems))

    @property
    def p_high(self) -> float:
        return self.threshold + self.delta

    @property
    def p_low(self) -> float:
        return self.threshold - self.delta

    def log_ratio(self, successes: int, runs: int) -> float:
        """log( L(p_low) / L(p_high) ) after ``runs`` runs with ``successes`` successes."""
        failures = runs - successes
        return successes * math.log(self.p_low / self.p_high) + failures * math.log(
            (1.0 - self.p_low) / (1.0 - self.p_high)
        )

    def decide(self, successes: int, runs: int) -> SprtDecision | None:
        """``below`` (P < threshold), ``at_least`` (P ≥ threshold), or ``None``: go on."""
        ratio = self.log_ratio(successes, runs)
        if ratio >= math.log((1.0 - self.beta) / self.alpha):
            return "below"
        if ratio <= math.log(self.beta / (1.0 - self.alpha)):
            return "at_least"
        return None
