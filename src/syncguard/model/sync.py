"""Synchronization states ``X^i_sync`` as a disjunction of ``at: REGION``, ``with: AGENT``,
range links ``within: X, of: AGENT`` / ``within_hops: N, of: AGENT`` and relays
``relay: {within: X} | {within_hops: N}, ground: REGION, max_relays: K``."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from syncguard.model.exceptions import ModelError
from syncguard.model.graph import Graph

if TYPE_CHECKING:
    import networkx as nx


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


@dataclass(frozen=True)
class Relay:
    """Agent ``i`` reaches a grounded agent through a chain of radio links (docs/semantics.md,
    "Relays"). Every link of the chain has the same range: exactly one of ``metres`` and
    ``hops``, read as by :class:`InRange`. An agent is grounded when it is always in sync (it
    has no sync rule), or, with ``ground`` given (the nodes of region ``ground_name``), when its
    node is within range of one of them. At most ``max_relays`` agents stand between ``i`` and
    the grounded agent (``None``: any number); ``i`` grounded itself needs none."""

    metres: float | None = None
    hops: int | None = None
    ground_name: str | None = None
    ground: frozenset[str] | None = None
    max_relays: int | None = None

    def __post_init__(self) -> None:
        if (self.metres is None) == (self.hops is None):
            raise ModelError("relay: give exactly one of metres and hops")
        if self.metres is not None and not (math.isfinite(self.metres) and self.metres >= 0):
            raise ModelError("relay: metres must be finite and >= 0")
        if self.hops is not None and self.hops < 0:
            raise ModelError("relay: hops must be >= 0")
        if (self.ground is None) != (self.ground_name is None):
            raise ModelError("relay: give both the ground region's name and its nodes, or neither")
        if self.max_relays is not None and self.max_relays < 0:
            raise ModelError("relay: max_relays must be >= 0")

    def describe(self) -> str:
        """``relayed within 2 m (ground base, at most 1 relay)``."""
        if self.metres is not None:
            m = self.metres
            shown = str(int(m)) if m.is_integer() and abs(m) < 1e16 else repr(m)
            link = f"within {shown} m"
        else:
            link = f"within {self.hops} {'hop' if self.hops == 1 else 'hops'}"
        extra = []
        if self.ground_name is not None:
            extra.append(f"ground {self.ground_name}")
        if self.max_relays is not None:
            extra.append(
                f"at most {self.max_relays} {'relay' if self.max_relays == 1 else 'relays'}"
            )
        tail = f" ({', '.join(extra)})" if extra else ""
        return f"relayed {link}{tail}"

    def layers(self, agents: int) -> int:
        """How many links a chain may have among ``agents`` agents: ``max_relays + 1``, and at
        most ``agents - 1`` (a shortest chain visits no agent twice)."""
        most = max(agents - 1, 0)
        return most if self.max_relays is None else min(self.max_relays + 1, most)


Ranged = InRange | Relay
"""A clause with a range (``metres`` or ``hops``): what :class:`RangeReach` reads."""


class RangeReach:
    """The nodes in range of each node, per range link, on one graph: computed when first asked
    and kept (up to :attr:`MAX_KEPT` node names over all the sets, then forgotten at once)."""

    MAX_KEPT = 4_000_000

    def __init__(self, graph: Graph) -> None:
        self.graph = graph
        self._everywhere = frozenset(graph.nodes)
        self._sets: dict[tuple[float | None, int | None, str], frozenset[str]] = {}
        self._kept = 0
        self._cells: dict[float, dict[tuple[int, int], list[str]]] = {}

    def within(self, clause: Ranged, node: str, other: str) -> bool:
        """Whether ``other`` is in ``clause``'s range of ``node``."""
        if clause.metres is not None:
            coords = self.graph.coords
            return math.dist(coords[node], coords[other]) <= clause.metres
        return other in self.reach(clause, node)

    def reach(self, clause: Ranged, node: str) -> frozenset[str]:
        """Every node in ``clause``'s range of ``node`` (``node`` itself included)."""
        key = (clause.metres, clause.hops, node)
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


def relayed_from(
    agents: int, links: Iterable[tuple[int, int]], grounded: Iterable[int], layers: int
) -> frozenset[int]:
    """The agents (numbered ``0..agents-1``) joined to a grounded agent by a chain of at most
    ``layers`` ``links`` (undirected), grounded agents included: one breadth-first search of
    the communication graph from all grounded agents at once, as networkx computes it."""
    import networkx as nx  # here, not at the top: only relay missions need it (0.15 s to import)

    talk: nx.Graph[int] = nx.Graph()
    talk.add_nodes_from(range(agents))
    talk.add_edges_from(links)
    sources = set(grounded)
    if not sources:
        return frozenset()
    reached = nx.multi_source_dijkstra_path_length(talk, sources, cutoff=layers)
    return frozenset(reached)


SyncClause = AtRegion | WithAgent | InRange | Relay
SyncRule = tuple[SyncClause, ...]
"""A disjunction of clauses; the empty rule means "always in sync" (a permanent link)."""
