"""The bound a check speaks of, how much of it a check covered, and where a run violates the
property: the parts of a verdict that its counterexample trace records too (docs/design.md §5,
§7). Every type has ``to_data()`` (key order included) and ``from_data()``, its inverse on
schema-checked data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from syncguard.model import Mission
from syncguard.model.properties import PropertySpec

JsonValue = str | int | float | bool | None | list["JsonValue"] | dict[str, "JsonValue"]
"""A value of a JSON document."""


@dataclass(frozen=True)
class EnvelopeBound:
    """The disturbance envelope the runs ranged over (the scenario's ``disturbances``)."""

    agents: tuple[str, ...]
    first: int
    last: int
    radius: int
    energy_loss: int
    max_events: int

    def to_data(self) -> dict[str, JsonValue]:
        return {
            "agents": list(self.agents),
            "steps": [self.first, self.last],
            "radius": self.radius,
            "energy_loss": self.energy_loss,
            "max_events": self.max_events,
        }

    @classmethod
    def from_data(cls, data: Any) -> EnvelopeBound:
        first, last = data["steps"]
        return cls(
            tuple(data["agents"]),
            first,
            last,
            data["radius"],
            data["energy_loss"],
            data["max_events"],
        )


@dataclass(frozen=True)
class Bound:
    """The bound of a check: the horizon, and the envelope (``None``: no disturbance, because
    the scenario has none or the property is checked on the undisturbed run only)."""

    horizon: int
    envelope: EnvelopeBound | None

    @classmethod
    def of(cls, mission: Mission, spec: PropertySpec) -> Bound:
        env = mission.envelope
        envelope = None
        if env is not None and spec.disturbed and spec.name != "plan":
            envelope = EnvelopeBound(
                agents=env.agents,
                first=env.first,
                last=env.last,
                radius=env.radius,
                energy_loss=env.energy_loss,
                max_events=env.max_events,
            )
        return cls(mission.horizon, envelope)

    def to_data(self) -> dict[str, JsonValue]:
        return {
            "horizon": self.horizon,
            "envelope": None if self.envelope is None else self.envelope.to_data(),
        }

    @classmethod
    def from_data(cls, data: Any) -> Bound:
        envelope = data["envelope"]
        return cls(data["horizon"], None if envelope is None else EnvelopeBound.from_data(envelope))


@dataclass(frozen=True)
class Coverage:
    """How much of the bound a check covered.

    ``method`` is ``symbolic`` for ``plan`` (one solver call decides it) and ``explicit`` for
    the others. A count is ``None`` when that kind of check does not count it: the search over
    runs counts ``runs`` … ``states``, ``recoverability`` counts ``disturbances``, and a check
    stopped by its budget counts nothing. ``None`` counts are left out of the JSON.
    """

    method: Literal["explicit", "symbolic"]
    complete: bool
    runs: int | None = None
    runs_by_events: tuple[tuple[int, int], ...] | None = None
    """``(number of events, runs)`` pairs, fewest events first."""
    runs_holding: int | None = None
    runs_excluded_by_hypothesis: int | None = None
    runs_vacuous: int | None = None
    states: int | None = None
    disturbances: int | None = None
    solver_calls: int | None = None
    cache_hits: int | None = None
    choice_points: int | None = None
    """``plans: every-optimal``: the steps at which a run branched on a choice."""
    choices: int | None = None
    """``plans: every-optimal``: the branches taken there (optimal plans × shortest recovery
    paths), all together."""
    merged: int | None = None
    """``plans: every-optimal``: states not explored again, an equivalent one having been."""

    def to_data(self) -> dict[str, JsonValue]:
        by_events: dict[str, JsonValue] | None = None
        if self.runs_by_events is not None:
            by_events = {str(events): runs for events, runs in self.runs_by_events}
        counts: tuple[tuple[str, JsonValue], ...] = (
            ("runs", self.runs),
            ("runs_by_events", by_events),
            ("runs_holding", self.runs_holding),
            ("runs_excluded_by_hypothesis", self.runs_excluded_by_hypothesis),
            ("runs_vacuous", self.runs_vacuous),
            ("states", self.states),
            ("disturbances", self.disturbances),
            ("solver_calls", self.solver_calls),
            ("cache_hits", self.cache_hits),
            ("choice_points", self.choice_points),
            ("choices", self.choices),
            ("merged", self.merged),
        )
        out: dict[str, JsonValue] = {"method": self.method, "complete": self.complete}
        out.update((key, value) for key, value in counts if value is not None)
        return out

    @classmethod
    def from_data(cls, data: Any) -> Coverage:
        by_events = data.get("runs_by_events")
        return cls(
            data["method"],
            data["complete"],
            runs=data.get("runs"),
            runs_by_events=None
            if by_events is None
            else tuple((int(events), runs) for events, runs in by_events.items()),
            runs_holding=data.get("runs_holding"),
            runs_excluded_by_hypothesis=data.get("runs_excluded_by_hypothesis"),
            runs_vacuous=data.get("runs_vacuous"),
            states=data.get("states"),
            disturbances=data.get("disturbances"),
            solver_calls=data.get("solver_calls"),
            cache_hits=data.get("cache_hits"),
            choice_points=data.get("choice_points"),
            choices=data.get("choices"),
            merged=data.get("merged"),
        )


@dataclass(frozen=True)
class Violation:
    """Where and how a run violates the property: ``step`` 0 for an infeasible ``plan``;
    ``agent`` ``None`` when no single agent does (``step`` ``None`` when no single step does,
    as the trace format allows; no property of §5 gives one)."""

    step: int | None
    agent: str | None
    what: str

    def to_data(self) -> dict[str, JsonValue]:
        return {"step": self.step, "agent": self.agent, "what": self.what}

    @classmethod
    def from_data(cls, data: Any) -> Violation:
        return cls(data["step"], data["agent"], data["what"])


__all__ = ["Bound", "Coverage", "EnvelopeBound", "JsonValue", "Violation"]
