"""Reading a model back into plain plan values (never z3 objects)."""

from __future__ import annotations

from syncguard.encodings.unrolling import Unrolling
from syncguard.model import AgentState, JointPlan, JointState


def decode_plan(unrolling: Unrolling, true_vars: frozenset[str]) -> JointPlan:
    """The joint plan the true variables describe.

    Raises
    ------
    ValueError
        If an agent has no (or more than one) position at a step: the model is not a plan.
    """
    p = unrolling.problem
    m = p.mission
    names = m.graph.nodes
    states: list[JointState] = []
    for t in range(unrolling.first, unrolling.horizon + 1):
        joint = []
        for i, agent in enumerate(m.agents):
            at = [
                v for v in unrolling.domains[i][t - unrolling.first] if f"p{i}_{t}_{v}" in true_vars
            ]
            if len(at) != 1:
                raise ValueError(f"model gives agent {agent.name} {len(at)} positions at step {t}")
            energy = None
            if agent.energy is not None:
                energy = sum(
                    1 for j in range(1, agent.energy.capacity + 1) if f"e{i}_{t}_{j}" in true_vars
                )
            joint.append(AgentState(names[at[0]], energy))
        states.append(tuple(joint))
    return JointPlan.from_states(unrolling.first, m.agent_names, states)
