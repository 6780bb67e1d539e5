"""Task sites ``X̂_j`` and task updates (the paper's Ξ̄⁺, Ξ̄⁻)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True)
class TaskSite:
    """A node set to be visited once, optionally only by agents of the given kinds.

    A collaborative site (``count`` k > 1) is visited at a step only when at least k distinct
    agents (each of one of ``kinds``, if given) stand on its nodes at that same step."""

    id: str
    nodes: frozenset[str]
    kinds: frozenset[str] | None = None
    count: int = 1

    def __post_init__(self) -> None:
        if not self.nodes:
            raise ModelError(f"task site {self.id}: needs at least one node")
        if isinstance(self.count, bool) or not isinstance(self.count, int) or self.count < 1:
            raise ModelError(f"task site {self.id}: count must be a whole number >= 1")

    def satisfied_by(self, kind: str, node: str) -> bool:
        """Whether an agent of ``kind`` standing at ``node`` counts towards this site (for a
        site of count 1: satisfies it)."""
        return node in self.nodes and (self.kinds is None or kind in self.kinds)

    def satisfied_at(self, agents: Iterable[tuple[str, str]]) -> bool:
        """Whether the agents ``(kind, node)`` of one step (distinct agents) satisfy this
        site: at least ``count`` of them count towards it."""
        need = self.count
        for kind, node in agents:
            if self.satisfied_by(kind, node):
                need -= 1
                if need == 0:
                    return True
        return False


@dataclass(frozen=True)
class TaskUpdate:
    """At ``step``, sites ``add`` join the assignment and the sites named in ``remove`` leave."""

    step: int
    add: tuple[TaskSite, ...] = ()
    remove: tuple[str, ...] = ()
