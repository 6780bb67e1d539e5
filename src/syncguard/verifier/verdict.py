"""What a check produces, as typed immutable data (docs/design.md §5).

A :class:`Verdict` holds its :class:`CheckContext` (what was checked, on which scenario, within
which :class:`Bound`, by which tools), its status and reason, the :class:`Coverage` of the
bound, and for a violation the :class:`Violation` and the counterexample trace. Every type has
``to_data()``: the JSON of ``verify --format json`` (and of a trace's ``verdict``), key order
included, so that the same input gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.model import Mission
from syncguard.model.mission import Algorithm
from syncguard.model.properties import STATUSES, Status, is_status
from syncguard.scenario import Scenario
from syncguard.verifier.properties import PropertySpec

JsonValue = str | int | float | bool | None | list["JsonValue"] | dict[str, "JsonValue"]
"""A value of a JSON document."""

TraceData = dict[str, Any]
"""A ``syncguard-trace/1`` document as JSON data (built and replayed by
:mod:`syncguard.verifier.trace` and :mod:`syncguard.verifier.replay`)."""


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
        )
        out: dict[str, JsonValue] = {"method": self.method, "complete": self.complete}
        out.update((key, value) for key, value in counts if value is not None)
        return out


@dataclass(frozen=True)
class Provenance:
    """What produced a verdict: tool and z3 versions, the scenario file's hash, the planner."""

    tool: str
    z3: str
    scenario_sha256: str
    seed: int
    planner: Algorithm

    @classmethod
    def of(cls, scenario: Scenario, mission: Mission) -> Provenance:
        return cls(
            tool=f"syncguard {__version__}",
            z3=z3_version(),
            scenario_sha256=scenario.sha256,
            seed=mission.planner.seed,
            planner=mission.planner.algorithm,
        )

    def to_data(self) -> dict[str, JsonValue]:
        return {
            "tool": self.tool,
            "z3": self.z3,
            "scenario_sha256": self.scenario_sha256,
            "seed": self.seed,
            "planner": self.planner,
        }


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


@dataclass(frozen=True)
class RecoveryRow:
    """One row of the ``recoverability`` profile: the disturbances of ``agent`` at ``step``."""

    agent: str
    step: int
    bound: int | None
    """The ``n`` they must be recoverable within (``None``: only before the horizon)."""
    worst_n_star: int
    unrecoverable: tuple[str, ...]
    """The unrecoverable disturbances, described."""

    def to_data(self) -> dict[str, JsonValue]:
        return {
            "agent": self.agent,
            "step": self.step,
            "bound": self.bound,
            "worst_n_star": self.worst_n_star,
            "unrecoverable": list(self.unrecoverable),
        }


@dataclass(frozen=True)
class Location:
    """Where the ``check:`` entry is in the scenario file (1-based; 0: not from a file)."""

    line: int = 0
    column: int = 0


@dataclass(frozen=True)
class CheckContext:
    """What is checked, where, within which bound: shared by every verdict of the check."""

    scenario: str
    """The scenario file's path."""
    spec: PropertySpec
    mission: str
    """The mission's name."""
    bound: Bound
    provenance: Provenance
    expect: Status | None = None
    location: Location = Location()

    @classmethod
    def of(
        cls,
        scenario: Scenario,
        spec: PropertySpec,
        mission: Mission,
        *,
        expect: Status | None = None,
        location: Location = Location(),
    ) -> CheckContext:
        """The context of checking ``spec`` on ``scenario``, whose ``mission`` is planned by
        the property's planner (:func:`~syncguard.verifier.properties.mission_for`)."""
        return cls(
            scenario=scenario.path,
            spec=spec,
            mission=mission.name,
            bound=Bound.of(mission, spec),
            provenance=Provenance.of(scenario, mission),
            expect=expect,
            location=location,
        )


@dataclass(frozen=True)
class Verdict:
    """A property's verdict (docs/design.md §5).

    ``to_data()`` is deterministic (no wall-clock times): the same input gives the same JSON
    byte for byte; ``seconds`` is kept apart for people. ``violated`` comes with the violation
    and its trace, already confirmed by the executor; ``profile`` is ``recoverability``'s.
    """

    context: CheckContext
    status: Status
    reason: str
    coverage: Coverage
    violation: Violation | None = None
    trace: TraceData | None = None
    profile: tuple[RecoveryRow, ...] | None = None
    seconds: float = 0.0

    def to_data(self) -> dict[str, JsonValue]:
        ctx = self.context
        out: dict[str, JsonValue] = {
            "scenario": ctx.scenario,
            "mission": ctx.mission,
            "property": ctx.spec.label(),
            "status": self.status,
            "expect": ctx.expect,
            "reason": self.reason,
            "bound": ctx.bound.to_data(),
            "coverage": self.coverage.to_data(),
            "violation": None if self.violation is None else self.violation.to_data(),
            "provenance": ctx.provenance.to_data(),
        }
        if self.profile is not None:
            out["profile"] = [row.to_data() for row in self.profile]
        return out


__all__ = [
    "STATUSES",
    "Bound",
    "CheckContext",
    "Coverage",
    "EnvelopeBound",
    "JsonValue",
    "Location",
    "Provenance",
    "RecoveryRow",
    "Status",
    "TraceData",
    "Verdict",
    "Violation",
    "is_status",
]
