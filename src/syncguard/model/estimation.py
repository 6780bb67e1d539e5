"""What ``syncguard estimate`` is asked (a :class:`Question`), as plain data: built by the
command line and by a scenario's ``property: estimate`` check entries alike, and answered by
:mod:`syncguard.verifier.estimate`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

EstimateEvent = Literal["task", "sync", "satisfaction", "recoverable", "conditions"]
EVENTS: tuple[EstimateEvent, ...] = get_args(EstimateEvent)
EVENTS_WITH_AGENT: tuple[EstimateEvent, ...] = ("sync", "satisfaction")

IntervalMethod = Literal["clopper-pearson", "wilson"]
INTERVAL_METHODS: tuple[IntervalMethod, ...] = get_args(IntervalMethod)

Direction = Literal["at_least", "at_most"]

DEFAULT_RUNS = 100
"""Runs of the fixed-size estimate when neither a width nor a threshold is asked."""
DEFAULT_MAX_RUNS = 10_000
"""The most runs a sequential rule makes before it stops undecided."""
MAX_RUNS = 1_000_000


def sprt_problems(threshold: float, delta: float, alpha: float, beta: float) -> list[str]:
    """What makes Wald's SPRT on "P ≥ threshold" with indifference ``delta`` ill-posed: its
    indifference region must lie strictly inside (0, 1), its error bounds in (0, 0.5]."""
    out: list[str] = []
    if not (delta > 0 and threshold - delta > 0.0 and threshold + delta < 1.0):
        out.append(
            f"the indifference region {threshold:g} ± {delta:g} must lie strictly between 0 "
            "and 1 (a smaller indifference, or a threshold further from 0 and 1)"
        )
    for name, value in (("alpha", alpha), ("beta", beta)):
        if not 0.0 < value <= 0.5:
            out.append(f"{name} must be in (0, 0.5], not {value}")
    return out


@dataclass(frozen=True)
class Question:
    """What to estimate: the probability of ``event`` (for ``agent``), and how to stop.

    ``threshold`` with ``direction`` asks the SPRT whether P ≥ θ (``at_least``) or P ≤ θ
    (``at_most``); ``width`` asks for an interval at most that wide; neither: ``runs`` runs.
    """

    event: EstimateEvent
    agent: str | None = None
    max_steps: int | None = None
    runs: int | None = None
    width: float | None = None
    threshold: float | None = None
    direction: Direction = "at_least"
    confidence: float = 0.95
    method: IntervalMethod = "clopper-pearson"
    indifference: float = 0.05
    alpha: float = 0.05
    beta: float = 0.05
    seed: int = 0

    def problems(self) -> list[str]:
        """What is wrong with these parameters (empty: nothing)."""
        out: list[str] = []
        if self.event in EVENTS_WITH_AGENT and self.agent is None:
            out.append(f"{self.event} needs an agent")
        if self.event in ("task", "conditions") and self.agent is not None:
            out.append(f"{self.event} takes no agent")
        if self.max_steps is not None and self.event != "recoverable":
            out.append("max_steps is for recoverable only")
        if self.width is not None and self.threshold is not None:
            out.append("give a width or a threshold, not both")
        if self.threshold is not None:
            # θ's region lies inside (0, 1) iff 1 − θ's does: name the threshold as given
            out.extend(sprt_problems(self.threshold, self.indifference, self.alpha, self.beta))
        return out

    @property
    def sequential(self) -> bool:
        return self.width is not None or self.threshold is not None

    @property
    def limit(self) -> int:
        """The most runs this question makes."""
        if self.runs is not None:
            return self.runs
        return DEFAULT_MAX_RUNS if self.sequential else DEFAULT_RUNS

    def sprt_parameters(self) -> tuple[float, float, float, float]:
        """``(θ, δ, α, β)`` of the SPRT on "P(event) ≥ θ", or on "P(no event) ≥ 1 − θ" for
        ``at_most``."""
        assert self.threshold is not None
        theta = self.threshold if self.direction == "at_least" else 1.0 - self.threshold
        return (theta, self.indifference, self.alpha, self.beta)

    def label(self) -> str:
        parts = [f"P({self.event}"]
        if self.agent is not None:
            parts[0] += f" {self.agent}"
        if self.max_steps is not None:
            parts[0] += f" n<={self.max_steps}"
        parts[0] += ")"
        if self.threshold is not None:
            parts.append(f"{'>=' if self.direction == 'at_least' else '<='} {self.threshold:g}")
        return " ".join(parts)
