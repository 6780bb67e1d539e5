"""Synchronization states ``X^i_sync`` as a disjunction of ``at: REGION``, ``with: AGENT`` and
range links ``within: X, of: AGENT`` / ``within_hops: N, of: AGENT``."""

from __future__ import annotations

import math
from dataclasses import dataclass

from syncguard.model.exceptions import ModelError
from syncguard.model.graph import Graph


@dataclass(frozen=True)
class AtRegion:
    """Agent ``i``'s node is in the region."""

    region: str
    nodes: frozenset[str]


@dataclass(frozen=True)
class WithAgent:
    """Agent ``i`` shares a node with ``agent``."""

    agent: str


@dataclass(frozen=True)
class InRange:
    """Agent ``i`` is within range of ``agent`` (docs/semantics.md, "Range links"): exactly one
    of ``metres`` (the Euclidean distance between the two nodes' coordinates is at most this)
    and ``hops`` (the shortest path between the two nodes on the whole graph has at most this
    many edges). ``hops=0`` is the same as :class:`WithAgent`."""

    agent: str
    metres: float | None = None
    hops: int | None = None

    def __post_init__(self) -> None:
        if (self.metres is None) == (self.hops is None):
            raise ModelError(f"range link to {self.agent}: give exactly one of metres and hops")
        if self.metres is not None and not (math.isfinite(self.metres) and self.metres >= 0):
            raise ModelError(f"range link to {self.agent}: metres must be finite and >= 0")
        if self.hops is not None and self.hops < 0:
            raise ModelError(f"range link to {self.agent}: hops must be >= 0")

    def describe(self) -> str:
        """``within 2.5 m of B`` or ``within 2 hops of B``."""
        if self.metres is not None:
            m = self.metres
            shown = str(int(m)) if m.is_integer() and abs(m) < 1e16 else repr(m)
            return f"within {shown} m of {self.agent}"
        unit = "hop" if self.hops == 1 else "hops"
        return f"within {self.hops} {unit} of {self.agent}"


class RangeReach:
    """The nodes in range of each node, per range link, on one graph: computed when first asked
    and kept (up to :attr:`MAX_KEPT` node names over all the sets, then forgotten at once)."""

    MAX_KEPT = 4_000_000

    def __init__(self, graph: Graph) -> None:
        self.graph = graph
        self._everywhere = frozenset(graph.nodes)
        self._sets: dict[tuple[InRange, str], frozenset[str]] = {}
        self._kept = 0
        self._cells: dict[float, dict[tuple[int, int], list[str]]] = {}

    def within(self, clause: InRange, node: str, other: str) -> bool:
        """Whether ``other`` is in ``clause``'s range of ``node``."""
        if clause.metres is not None:
            coords = self.graph.coords
            return math.dist(coords[node], coords[other]) <= clause.metres
        return other in self.reach(clause, node)

    def reach(self, clause: InRange, node: str) -> frozenset[str]:
        """Every node in ``clause``'s range of ``node`` (``node`` itself included)."""
        key = (clause, node)
        found = self._sets.get(key)
        if found is not None:
            return found
        if clause.metres is not None:
            found = self._near(node, clause.metres)
        else:
            assert clause.hops is not None
            found = frozenset(self.graph.within_hops(node, clause.hops, self._everywhere))
        if self._kept + len(found) > self.MAX_KEPT:
            self._sets.clear()
            self._kept = 0
        self._sets[key] = found
        self._kept += len(found)
        return found

    def _near(self, node: str, metres: float) -> frozenset[str]:
        """The nodes at most ``metres`` from ``node``: a scan of the square cells (side at
        least ``metres``) around it; two cells either way, so that the rounding of the cell
        numbers never leaves a node out."""
        side = max(metres, 1e-3)  # coordinates are at most 1e9: cell numbers stay exact ints
        cells = self._cells.get(side)
        coords = self.graph.coords
        if cells is None:
            cells = {}
            for v in self.graph.nodes:
                x, y = coords[v]
                cells.setdefault((math.floor(x / side), math.floor(y / side)), []).append(v)
            self._cells[side] = cells
        here = coords[node]
        cx, cy = math.floor(here[0] / side), math.floor(here[1] / side)
        out: set[str] = set()
        for dx in range(-2, 3):
            for dy in range(-2, 3):
                for v in cells.get((cx + dx, cy + dy), ()):
                    if math.dist(here, coords[v]) <= metres:
                        out.add(v)
        return frozenset(out)


SyncClause = AtRegion | WithAgent | InRange
SyncRule = tuple[SyncClause, ...]
"""A disjunction of clauses; the empty rule means "always in sync" (a permanent link)."""
