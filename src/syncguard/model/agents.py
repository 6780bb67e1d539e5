"""Agents: kind, allowed nodes, start, and the optional energy dimension with recharge rules."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True)
class Recharge:
    """Where an agent recharges, and by how much per wait step.

    ``at`` is the set of static recharge nodes (a region, resolved); ``with_agents`` names the
    agents whose company recharges it (co-location at both ends of a wait step).
    """

    rate: int
    at: frozenset[str] = frozenset()
    at_region: str | None = None
    with_agents: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.rate < 0:
            raise ModelError("recharge rate must be >= 0")


@dataclass(frozen=True)
class Energy:
    """Integer battery: capacity ``C``, start level, per-step move and wait costs, recharge."""

    capacity: int
    initial: int
    move_cost: int = 1
    wait_cost: int = 0
    recharge: Recharge | None = None

    def __post_init__(self) -> None:
        if self.capacity < 0:
            raise ModelError("energy capacity must be >= 0")
        if not 0 <= self.initial <= self.capacity:
            raise ModelError("energy initial must be between 0 and capacity")
        if self.move_cost < 0 or self.wait_cost < 0:
            raise ModelError("energy costs must be >= 0")


@dataclass(frozen=True)
class Agent:
    """One agent of the team.

    Parameters
    ----------
    name
        Unique name.
    kind
        Free label (``uav``, ``ugv``); task sites may be restricted to kinds.
    start
        Start node.
    nodes
        Nodes the agent may occupy.
    energy
        ``None`` for an agent without an energy dimension.
    """

    name: str
    kind: str
    start: str
    nodes: frozenset[str]
    energy: Energy | None = None

    def __post_init__(self) -> None:
        if self.start not in self.nodes:
            raise ModelError(f"agent {self.name}: start {self.start} is not among its nodes")

    def static_recharge_at(self, node: str) -> bool:
        """Whether waiting at ``node`` recharges the agent without anyone's company."""
        return (
            self.energy is not None
            and self.energy.recharge is not None
            and node in self.energy.recharge.at
        )

    @property
    def recharge_partners(self) -> tuple[str, ...]:
        """Agents whose company recharges this agent."""
        if self.energy is None or self.energy.recharge is None:
            return ()
        return self.energy.recharge.with_agents
