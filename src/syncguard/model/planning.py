"""What the planner is asked and what it answers (plan knowledge of docs/design.md §3 step 5).

These live in the model so that the planner and the executor, which must not import each
other, speak the same plain data.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from syncguard.model.mission import Mission
from syncguard.model.state import AgentPlan, JointPlan, JointState
from syncguard.model.tasks import TaskSite


@dataclass(frozen=True)
class PlanRequest:
    """What the planner knows at step ``step``.

    ``estimate`` holds realized states of the agents in ``in_sync`` and believed states of the
    others; ``beliefs`` are ``τ^{k-1}_{i,plan}`` (an upload already replaced an in-sync agent's
    belief by its eigen plan); ``previous`` is ``τ^{k-1}_plan`` (``None`` at step 0);
    ``working_set`` is ``Ξ^k``.
    """

    mission: Mission
    step: int
    estimate: JointState
    in_sync: frozenset[str]
    beliefs: Mapping[str, AgentPlan]
    previous: JointPlan | None
    working_set: tuple[TaskSite, ...]


@dataclass(frozen=True)
class PlanResponse:
    """A joint plan from ``step`` to the horizon, or ``None`` with the reason."""

    plan: JointPlan | None
    explanation: str | None = None
