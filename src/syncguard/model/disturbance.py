"""Disturbance envelopes, disturbance events, and the random disturbance model."""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True)
class Envelope:
    """Which disturbances may happen.

    ``agents`` may be disturbed at steps ``first..last`` (inclusive); a disturbed state lies
    within ``radius`` hops of the intended node (along the agent's own nodes) and has energy
    lower by at most ``energy_loss``; at most ``max_events`` events in a run, one per agent
    and step.
    """

    agents: tuple[str, ...]
    first: int
    last: int
    radius: int = 1
    energy_loss: int = 0
    max_events: int = 1

    def __post_init__(self) -> None:
        if self.first > self.last:
            raise ModelError("disturbance envelope: steps must be [first, last] with first <= last")
        if self.radius < 0 or self.energy_loss < 0 or self.max_events < 0:
            raise ModelError("disturbance envelope: radius, energy_loss, max_events must be >= 0")

    def covers(self, agent: str, step: int) -> bool:
        return agent in self.agents and self.first <= step <= self.last


@dataclass(frozen=True, order=True)
class DisturbanceEvent:
    """At ``step``, agent ``agent`` ends at ``to`` (``None``: its intended node), ``energy_loss``
    quanta lower than intended."""

    step: int
    agent: str
    to: str | None = None
    energy_loss: int = 0

    def __post_init__(self) -> None:
        if self.energy_loss < 0:
            raise ModelError("a disturbance's energy_loss must be >= 0")


DistributionForm = Literal["fixed", "uniform", "weights"]


@dataclass(frozen=True)
class Distribution:
    """A distribution of whole numbers >= 0, drawn by inverse CDF from one uniform number.

    Three forms (build them with :meth:`fixed`, :meth:`uniform` and :meth:`weighted`):

    - ``fixed``: always ``low`` (``high == low``);
    - ``uniform``: each of ``low..high`` equally likely;
    - ``weights``: value ``i`` with probability ``weights[i] / sum(weights)``; the weights are
      finite and >= 0 with a positive sum, and are read as the exact binary values of the
      floats given (the comparisons of :meth:`draw` are exact, with no rounding and no
      overflow).
    """

    form: DistributionForm
    low: int = 0
    high: int = 0
    weights: tuple[float, ...] = ()
    _cumulative: tuple[Fraction, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cumulative: list[Fraction] = []
        if self.form in ("fixed", "uniform"):
            if self.weights:
                raise ModelError(f"a {self.form} distribution has no weights")
            if not 0 <= self.low <= self.high:
                raise ModelError(
                    f"distribution: needs 0 <= low <= high, not [{self.low}, {self.high}]"
                )
            if self.form == "fixed" and self.low != self.high:
                raise ModelError("a fixed distribution has low == high")
        elif self.form == "weights":
            if not self.weights:
                raise ModelError("a weights distribution needs at least one weight")
            if any(not math.isfinite(w) or w < 0 for w in self.weights):
                raise ModelError("distribution weights must be finite and >= 0")
            total = Fraction(0)
            for w in self.weights:
                total += Fraction(w)
                cumulative.append(total)
            if total == 0:
                raise ModelError("distribution weights must not all be 0")
            cumulative = [c / total for c in cumulative]
            # low and high of a weights distribution are derived: the least and the largest
            # value with a positive weight
            positive = [i for i, w in enumerate(self.weights) if w > 0]
            object.__setattr__(self, "low", positive[0])
            object.__setattr__(self, "high", positive[-1])
        else:
            raise ModelError(f"unknown distribution form {self.form!r}")
        object.__setattr__(self, "_cumulative", tuple(cumulative))

    @classmethod
    def fixed(cls, value: int) -> Distribution:
        """Always ``value``."""
        return cls("fixed", value, value)

    @classmethod
    def uniform(cls, low: int, high: int) -> Distribution:
        """Each of ``low..high`` (inclusive) equally likely."""
        return cls("uniform", low, high)

    @classmethod
    def weighted(cls, weights: Iterable[float]) -> Distribution:
        """Value ``i`` with probability ``weights[i] / sum(weights)``."""
        return cls("weights", weights=tuple(float(w) for w in weights))

    @property
    def max_value(self) -> int:
        """The largest value the distribution can give (with a positive probability)."""
        return self.high

    @property
    def min_value(self) -> int:
        """The least value the distribution can give (with a positive probability)."""
        return self.low

    def draw(self, u: float) -> int:
        """The value of the uniform number ``u`` in ``[0, 1)``, by inverse CDF.

        - fixed: the value itself;
        - uniform: ``low + floor(u * (high - low + 1))`` (a double-precision product),
          clamped to ``high``;
        - weights: the smallest ``i`` with ``(w_0 + ... + w_i) / sum > u``, compared exactly.

        Raises
        ------
        ValueError
            If ``u`` is not in ``[0, 1)``.
        """
        if not 0.0 <= u < 1.0:
            raise ValueError(f"a uniform number in [0, 1) is needed, not {u!r}")
        if self.form == "fixed":
            return self.low
        if self.form == "uniform":
            return min(self.low + math.floor(u * (self.high - self.low + 1)), self.high)
        # exact: Fraction compares with a float by the float's exact value
        return bisect.bisect_right(self._cumulative, u)


@dataclass(frozen=True)
class RandomKind:
    """The random disturbances of every agent of kind ``kind``: at each step ``first..last``
    (inclusive), each such agent that takes its planned step is disturbed with probability
    ``probability``, pushed ``radius.draw(...)`` hops and losing ``energy_loss.draw(...)``
    quanta (see :func:`syncguard.executor.random_disturbances` for the exact draw)."""

    kind: str
    probability: float
    first: int
    last: int
    radius: Distribution = field(default_factory=lambda: Distribution.fixed(1))
    energy_loss: Distribution = field(default_factory=lambda: Distribution.fixed(0))

    def __post_init__(self) -> None:
        p = self.probability
        if isinstance(p, bool) or not isinstance(p, int | float) or not math.isfinite(p):
            raise ModelError(f"random disturbances of {self.kind}: probability must be a number")
        if not 0.0 <= p <= 1.0:
            raise ModelError(
                f"random disturbances of {self.kind}: probability {p} is outside [0, 1]"
            )
        if not 1 <= self.first <= self.last:
            raise ModelError(
                f"random disturbances of {self.kind}: steps must be [first, last] with "
                "1 <= first <= last"
            )

    def covers(self, step: int) -> bool:
        """Whether ``step`` is in the window ``first..last``."""
        return self.first <= step <= self.last


@dataclass(frozen=True)
class RandomModel:
    """A random disturbance model (``disturbances.random``): one entry per agent kind, in file
    order. Used by statistical estimation, never by ``verify`` (whose envelope is
    :class:`Envelope`)."""

    kinds: tuple[RandomKind, ...]

    def __post_init__(self) -> None:
        names = [k.kind for k in self.kinds]
        if len(set(names)) != len(names):
            raise ModelError("random disturbances: a kind is listed twice")

    def of(self, kind: str) -> RandomKind | None:
        """The entry of agent kind ``kind``, if there is one."""
        return next((k for k in self.kinds if k.kind == kind), None)

    @property
    def first(self) -> int:
        """The earliest step any kind may be disturbed at (1 with no kinds)."""
        return min((k.first for k in self.kinds), default=1)

    @property
    def last(self) -> int:
        """The latest step any kind may be disturbed at (``first`` with no kinds)."""
        return max((k.last for k in self.kinds), default=self.first)

    @property
    def max_radius(self) -> int:
        """The largest radius any kind's distribution can give."""
        return max((k.radius.max_value for k in self.kinds), default=0)

    @property
    def max_energy_loss(self) -> int:
        """The largest energy loss any kind's distribution can give."""
        return max((k.energy_loss.max_value for k in self.kinds), default=0)
