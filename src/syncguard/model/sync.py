"""Synchronization states ``X^i_sync`` as a disjunction of ``at: REGION`` and ``with: AGENT``."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class AtRegion:
    """Agent ``i``'s node is in the region."""

    region: str
    nodes: frozenset[str]


@dataclass(frozen=True)
class WithAgent:
    """Agent ``i`` shares a node with ``agent``."""

    agent: str


SyncClause = AtRegion | WithAgent
SyncRule = tuple[SyncClause, ...]
"""A disjunction of clauses; the empty rule means "always in sync" (a permanent link)."""
