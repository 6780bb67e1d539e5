"""Enumerating and checking disturbance events against a mission's envelope."""

from __future__ import annotations

from collections.abc import Iterable

from syncguard.model.disturbance import DisturbanceEvent
from syncguard.model.exceptions import DisturbanceError
from syncguard.model.mission import Mission
from syncguard.model.state import AgentState


def disturbed_state(intended: AgentState, event: DisturbanceEvent) -> AgentState:
    """The state a disturbance leaves the agent in; energy may be negative (the agent is lost)."""
    node = intended.node if event.to is None else event.to  # `to` absent: pushed in energy only
    energy = None if intended.energy is None else intended.energy - event.energy_loss
    return AgentState(node, energy)


def envelope_events(
    mission: Mission, agent: str, step: int, intended: AgentState
) -> tuple[DisturbanceEvent, ...]:
    """Every disturbance of ``agent`` at ``step`` the envelope allows, given the intended
    next state, in a fixed order (node order, then energy loss ascending)."""
    env = mission.envelope
    if env is None or not env.covers(agent, step) or env.max_events == 0:
        return ()
    spec = mission.agent(agent)
    losses = range(env.energy_loss + 1) if intended.energy is not None else range(1)
    out = []
    for node in mission.graph.within_hops(intended.node, env.radius, spec.nodes):
        for loss in losses:
            if node == intended.node and loss == 0:
                continue  # no change is no disturbance
            out.append(DisturbanceEvent(step, agent, None if node == intended.node else node, loss))
    return tuple(out)


def check_event(
    mission: Mission,
    event: DisturbanceEvent,
    intended: AgentState,
    earlier: Iterable[DisturbanceEvent] = (),
) -> None:
    """Raise :class:`DisturbanceError` unless ``event`` is inside the envelope.

    ``earlier`` are the events already applied in this run (for ``max_events`` and the
    one-event-per-agent-and-step rule).
    """
    env = mission.envelope
    where = f"disturbance of {event.agent} at step {event.step}"
    if env is None:
        raise DisturbanceError(f"{where}: the scenario has no disturbance envelope")
    if event.agent not in env.agents:
        raise DisturbanceError(f"{where}: agent is not in the envelope's agents")
    if not env.first <= event.step <= env.last:
        raise DisturbanceError(
            f"{where}: step outside the envelope's steps [{env.first}, {env.last}]"
        )
    before = list(earlier)
    if any(e.agent == event.agent and e.step == event.step for e in before):
        raise DisturbanceError(f"{where}: at most one event per agent and step")
    if len(before) + 1 > env.max_events:
        raise DisturbanceError(f"{where}: more than max_events={env.max_events} events")
    if event.energy_loss > env.energy_loss:
        raise DisturbanceError(f"{where}: energy_loss {event.energy_loss} > {env.energy_loss}")
    if intended.energy is None and event.energy_loss:
        raise DisturbanceError(f"{where}: the agent has no energy to lose")
    same_node = event.to is None or event.to == intended.node
    normal = DisturbanceEvent(
        event.step, event.agent, None if same_node else event.to, event.energy_loss
    )
    if normal not in envelope_events(mission, event.agent, event.step, intended):
        if event.to is not None and event.to != intended.node:
            raise DisturbanceError(
                f"{where}: {event.to} is not within {env.radius} hops of the intended node "
                f"{intended.node} along the agent's nodes"
            )
        raise DisturbanceError(f"{where}: it leaves the intended state {intended} unchanged")
