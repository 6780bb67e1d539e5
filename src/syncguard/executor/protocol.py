"""The small protocol between the executor and any planner (the real one lives in
``syncguard.planner``; tests pass scripted ones)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

from syncguard.model import AgentPlan, JointPlan, JointState, Mission, TaskSite


@dataclass(frozen=True)
class PlanRequest:
    """What the planner knows at step ``step`` (DESIGN §3 step 5).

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


class Planner(Protocol):
    """Anything that answers a :class:`PlanRequest`."""

    def plan(self, request: PlanRequest) -> PlanResponse:
        """Return a plan for ``request``, or a response without a plan if there is none."""
        ...
