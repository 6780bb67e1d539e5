"""Disturbance envelopes and disturbance events."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True)
class Envelope:
    """Which disturbances may happen.

    ``agents`` may be disturbed at steps ``first..last`` (inclusive); a disturbed state lies
    within ``radius`` hops of the intended node (along the agent's own nodes) and has energy
    lower by at most ``energy_loss``; at most ``max_events`` events in a run, one per agent
    and step.
    """

    agents: tuple[str, ...]
    first: int
    last: int
    radius: int = 1
    energy_loss: int = 0
    max_events: int = 1

    def __post_init__(self) -> None:
        if self.first > self.last:
            raise ModelError("disturbance envelope: steps must be [first, last] with first <= last")
        if self.radius < 0 or self.energy_loss < 0 or self.max_events < 0:
            raise ModelError("disturbance envelope: radius, energy_loss, max_events must be >= 0")

    def covers(self, agent: str, step: int) -> bool:
        return agent in self.agents and self.first <= step <= self.last


@dataclass(frozen=True, order=True)
class DisturbanceEvent:
    """At ``step``, agent ``agent`` ends at ``to`` (``None``: its intended node), ``energy_loss``
    quanta lower than intended."""

    step: int
    agent: str
    to: str | None = None
    energy_loss: int = 0

    def __post_init__(self) -> None:
        if self.energy_loss < 0:
            raise ModelError("a disturbance's energy_loss must be >= 0")
