"""What a run records: per step, the realized states and everything that happened."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model import AgentPlan, AgentState, DisturbanceEvent, JointPlan, JointState, Recovery


@dataclass(frozen=True)
class AppliedDisturbance:
    """A disturbance event and its effect: the intended next state and the actual one."""

    event: DisturbanceEvent
    intended: AgentState
    actual: AgentState


@dataclass(frozen=True)
class Upload:
    """An in-sync agent's upload: its state and the sites it satisfied since its last sync."""

    agent: str
    state: AgentState
    sites: tuple[str, ...]


@dataclass(frozen=True)
class Abort:
    """Why a run aborts: an agent lost (``agent`` set) or the horizon reached first."""

    step: int
    agent: str | None
    reason: str


@dataclass(frozen=True)
class StepRecord:
    """Everything that happened at one step ``k`` (after steps 1–6 of docs/design.md §3).

    ``plan`` is ``τ^k_plan`` (the plan the planner holds after the step), ``eigen`` and
    ``beliefs`` are ``τ^k_{i,eigen}`` and ``τ^k_{i,plan}`` in agent order (``None`` for an agent
    that never received a plan).
    """

    step: int
    realized: JointState
    intended: JointState
    disturbances: tuple[AppliedDisturbance, ...]
    recoveries: tuple[Recovery, ...]
    unrecoverable: tuple[str, ...]
    lost: tuple[Abort, ...]
    synced: tuple[str, ...]
    uploads: tuple[Upload, ...]
    satisfied: tuple[tuple[str, str], ...]
    confirmed: tuple[str, ...]
    working_set: tuple[str, ...]
    planner_called: bool
    plan_found: bool
    explanation: str | None
    delivered: tuple[str, ...]
    plan: JointPlan | None
    eigen: tuple[AgentPlan | None, ...]
    beliefs: tuple[AgentPlan | None, ...]


@dataclass(frozen=True)
class Outcome:
    """How a run ended: task time (``None`` if never reached) and the aborts."""

    task_time: int | None
    aborts: tuple[Abort, ...]

    @property
    def aborted(self) -> bool:
        return bool(self.aborts)


@dataclass(frozen=True)
class Run:
    """A whole run: one record per step ``0..horizon`` (fewer if the initial plan failed)."""

    mission_name: str
    records: tuple[StepRecord, ...]
    outcome: Outcome

    def realized(self, agent_index: int) -> tuple[AgentState, ...]:
        """``ζ_i``: agent ``agent_index``'s realized trajectory."""
        return tuple(r.realized[agent_index] for r in self.records)
