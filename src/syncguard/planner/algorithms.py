"""Algorithms 1 and 3: the frozen prefixes Φ and sync requirements Ψ of a replanning step."""

from __future__ import annotations

from syncguard.model import JointPlan, PlanRequest, next_sync_step, sync_steps
from syncguard.model.constraints import FrozenPrefix, PlanningProblem, SyncRequirement


def planning_problem(request: PlanRequest) -> PlanningProblem:
    """The call of 𝒪 that Algorithm 1 or 3 (as the mission says) makes for ``request``.

    For every agent not in sync at ``k``: with ``τ^{k-1}_plan`` the previous plan,
    Alg. 1 takes ``k*_i``, the first step after ``k`` at which the previous plan is in
    ``X^i_sync``, freezes the agent's believed states on ``[k, k*_i]`` and requires sync at
    ``k*_i``; Alg. 3 requires sync at *every* such later step and freezes up to the first.
    With no such step the agent's states are frozen to the horizon.
    """
    m = request.mission
    k = request.step
    frozen: list[FrozenPrefix] = []
    sync: list[SyncRequirement] = []
    previous = request.previous
    if previous is not None:
        for agent in m.agent_names:
            if agent in request.in_sync:
                continue
            belief = request.beliefs[agent]
            if m.planner.algorithm == "alg1":
                first = next_sync_step(m, previous, agent, k)
                steps: tuple[int, ...] = () if first is None else (first,)
            else:
                steps = sync_steps(m, previous, agent, k)
            last = steps[0] if steps else m.horizon
            frozen.append(FrozenPrefix(agent, k, tuple(belief.at(t) for t in range(k, last + 1))))
            sync.extend(SyncRequirement(agent, s) for s in steps)
    hint = None
    if previous is not None and previous.start <= k <= previous.end:
        hint = JointPlan.from_states(
            k, previous.agents, [previous.at(t) for t in range(k, previous.end + 1)]
        )
    return PlanningProblem(
        mission=m,
        step=k,
        start=request.estimate,
        sites=request.working_set,
        frozen=tuple(frozen),
        sync=tuple(sync),
        objective=m.planner.objective,
        hint=hint,
    )
