"""Task sites ``X̂_j`` and task updates (the paper's Ξ̄⁺, Ξ̄⁻)."""

from __future__ import annotations

from dataclasses import dataclass

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True)
class TaskSite:
    """A node set to be visited once, optionally only by agents of the given kinds."""

    id: str
    nodes: frozenset[str]
    kinds: frozenset[str] | None = None

    def __post_init__(self) -> None:
        if not self.nodes:
            raise ModelError(f"task site {self.id}: needs at least one node")

    def satisfied_by(self, kind: str, node: str) -> bool:
        """Whether an agent of ``kind`` standing at ``node`` satisfies this site."""
        return node in self.nodes and (self.kinds is None or kind in self.kinds)


@dataclass(frozen=True)
class TaskUpdate:
    """At ``step``, sites ``add`` join the assignment and the sites named in ``remove`` leave."""

    step: int
    add: tuple[TaskSite, ...] = ()
    remove: tuple[str, ...] = ()
