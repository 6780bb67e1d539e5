"""The agent transition relation ``T_i`` and the co-location coupling of the joint system.

docs/design.md §2: ``(v, e) → (v', e')`` with ``v'`` equal to ``v`` or a neighbour of ``v`` among
the
agent's nodes; a move costs ``move_cost``, a wait ``wait_cost``; a wait at a recharge location
sets ``e' = min(C, e + rate)``; a transition that would take energy below 0 does not exist.
A co-location recharge needs the charging agent at the same node at both ends of the step.
"""

from __future__ import annotations

from syncguard.model.agents import Agent
from syncguard.model.graph import Graph
from syncguard.model.mission import Mission
from syncguard.model.state import AgentState, JointState


def next_nodes(agent: Agent, graph: Graph, node: str) -> tuple[str, ...]:
    """Nodes the agent can be at one step after ``node``, in node order (waiting included)."""
    options = [u for u in graph.neighbours(node) if u in agent.nodes]
    options.append(node)
    return tuple(sorted(options, key=graph.index))


def successor(
    agent: Agent, state: AgentState, node: str, *, partner_present: bool = False
) -> AgentState | None:
    """The state after moving (or waiting) from ``state`` to ``node``, or ``None`` if that
    transition does not exist for lack of energy.

    Adjacency is not checked here (see :func:`next_nodes`). ``partner_present`` says a
    recharge partner shares the node at both ends of a wait step (joint system only).
    """
    if node not in agent.nodes:
        return None
    energy = agent.energy
    if energy is None or state.energy is None:
        return AgentState(node, None)
    if node != state.node:
        level = state.energy - energy.move_cost
    elif energy.recharge is not None and (partner_present or node in energy.recharge.at):
        level = min(energy.capacity, state.energy + energy.recharge.rate)
    else:
        level = state.energy - energy.wait_cost
    if level < 0:
        return None
    return AgentState(node, level)


def own_successors(agent: Agent, graph: Graph, state: AgentState) -> tuple[AgentState, ...]:
    """Successors in the agent's own transition system ``S_i`` (static recharge only: an
    agent does not know where the others are), in node order."""
    out = []
    for node in next_nodes(agent, graph, state.node):
        nxt = successor(agent, state, node)
        if nxt is not None:
            out.append(nxt)
    return tuple(out)


def is_own_transition(agent: Agent, graph: Graph, a: AgentState, b: AgentState) -> bool:
    """Whether ``(a, b) ∈ T_i`` in the agent's own system."""
    return b in own_successors(agent, graph, a)


def partner_present(mission: Mission, agent: Agent, before: JointState, after: JointState) -> bool:
    """Whether a recharge partner of ``agent`` shares its node at both ends of a wait step."""
    i = mission.index(agent.name)
    node = before[i].node
    if after[i].node != node:
        return False
    for partner in agent.recharge_partners:
        j = mission.index(partner)
        if before[j].node == node and after[j].node == node:
            return True
    return False


def joint_successor(
    mission: Mission, before: JointState, nodes: tuple[str, ...]
) -> JointState | None:
    """The joint state after every agent moves to ``nodes``, or ``None`` if some agent's move
    is not a transition (not adjacent, outside its nodes, or out of energy)."""
    positions = tuple(
        AgentState(node, None) for node in nodes
    )  # nodes only: partner presence needs no energies
    out = []
    for agent, state, node in zip(mission.agents, before, nodes, strict=True):
        if node not in next_nodes(agent, mission.graph, state.node):
            return None
        present = partner_present(mission, agent, before, positions)
        nxt = successor(agent, state, node, partner_present=present)
        if nxt is None:
            return None
        out.append(nxt)
    return tuple(out)


def is_joint_transition(mission: Mission, before: JointState, after: JointState) -> bool:
    """Whether ``(before, after) ∈ T`` of the coupled multi-agent system."""
    return joint_successor(mission, before, tuple(s.node for s in after)) == after
