"""Checks of plans against the problem (validators, as in networkx) and plan queries."""

from __future__ import annotations

from syncguard.model.exceptions import PlanError
from syncguard.model.mission import Mission
from syncguard.model.state import JointPlan, JointState
from syncguard.model.transitions import is_joint_transition


def validate_joint_plan(mission: Mission, plan: JointPlan, start: JointState) -> None:
    """Raise :class:`PlanError` unless ``plan`` is a trajectory of the coupled system that
    starts in ``start`` at ``plan.start`` and runs to the horizon.

    Raises
    ------
    PlanError
        Naming the first step and agent that fail.
    """
    if plan.agents != mission.agent_names:
        raise PlanError(
            f"plan agents {plan.agents} differ from the mission's {mission.agent_names}"
        )
    if plan.end != mission.horizon:
        raise PlanError(f"plan ends at step {plan.end}, not at the horizon {mission.horizon}")
    first = plan.at(plan.start)
    if first != start:
        bad = [a for a, x, y in zip(plan.agents, first, start, strict=True) if x != y]
        raise PlanError(f"plan does not start in the current state at step {plan.start} ({bad})")
    for k in range(plan.start, plan.end):
        before, after = plan.at(k), plan.at(k + 1)
        if not is_joint_transition(mission, before, after):
            raise PlanError(f"plan step {k}→{k + 1} is not a transition of the system")


def next_sync_step(mission: Mission, plan: JointPlan, agent: str, after: int) -> int | None:
    """``k*_i``: the first step ``> after`` at which ``plan`` puts the joint state in
    ``X^agent_sync``, or ``None``."""
    for k in range(max(after + 1, plan.start), plan.end + 1):
        if mission.in_sync(agent, plan.at(k)):
            return k
    return None


def sync_steps(mission: Mission, plan: JointPlan, agent: str, after: int) -> tuple[int, ...]:
    """Every step ``> after`` at which ``plan`` is in ``X^agent_sync`` (Alg. 3's 𝒦)."""
    return tuple(
        k
        for k in range(max(after + 1, plan.start), plan.end + 1)
        if mission.in_sync(agent, plan.at(k))
    )
