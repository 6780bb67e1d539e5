"""What a check produces, as typed immutable data (docs/design.md §5).

A :class:`Verdict` holds its :class:`CheckContext` (what was checked, on which scenario, within
which :class:`Bound`, by which tools), its status and reason, the :class:`Coverage` of the
bound, and for a violation the :class:`Violation` and the counterexample trace. Every type has
``to_data()``: the JSON of ``verify --format json`` (and of a trace's ``verdict``), key order
included, so that the same input gives the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.model import Mission
from syncguard.model.mission import Algorithm
from syncguard.model.properties import STATUSES, PropertySpec, Status, is_status
from syncguard.scenario import Location, Scenario
from syncguard.verifier.coverage import Bound, Coverage, EnvelopeBound, JsonValue, Violation
from syncguard.verifier.trace import Trace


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
        the property's planner (:func:`~syncguard.verifier.properties.planned_by`)."""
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
    trace: Trace | None = None
    profile: tuple[RecoveryRow, ...] | None = None
    seconds: float = 0.0

    def to_data(self) -> dict[str, JsonValue]:
        ctx = self.context
        out: dict[str, JsonValue] = {
            "scenario": ctx.scenario,
            "mission": ctx.mission,
            "property": ctx.spec.label(),
            "plans": ctx.spec.plans,
            "engine": self.coverage.method,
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
    "Verdict",
    "Violation",
    "is_status",
]
