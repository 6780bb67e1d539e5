"""The map: named nodes with optional coordinates, undirected edges and named regions."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from syncguard.model.exceptions import ModelError


@dataclass(frozen=True, eq=False)
class Graph:
    """An undirected graph with an order on its nodes.

    The node order is the order given (or row-major ``y`` then ``x`` for a grid). It decides
    every deterministic tie-break in syncguard (recovery paths, enumeration order).

    Parameters
    ----------
    nodes
        Node names in order.
    edges
        Pairs of node names; self-loops are not allowed (waiting is always possible).
    coords
        Optional coordinates per node, for drawing.
    regions
        Named node sets.
    """

    nodes: tuple[str, ...]
    edges: tuple[tuple[str, str], ...]
    coords: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    regions: Mapping[str, frozenset[str]] = field(default_factory=dict)
    _index: Mapping[str, int] = field(init=False, repr=False)
    _adjacent: Mapping[str, tuple[str, ...]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        index = {name: i for i, name in enumerate(self.nodes)}
        if len(index) != len(self.nodes):
            raise ModelError("graph: duplicate node names")
        neighbours: dict[str, set[str]] = {name: set() for name in self.nodes}
        for a, b in self.edges:
            if a not in index or b not in index:
                raise ModelError(f"graph: edge [{a}, {b}] names an unknown node")
            if a == b:
                raise ModelError(f"graph: self-loop on {a} (waiting needs no edge)")
            neighbours[a].add(b)
            neighbours[b].add(a)
        for region, members in self.regions.items():
            unknown = sorted(set(members) - index.keys())
            if unknown:
                raise ModelError(f"graph: region {region} names unknown nodes {unknown}")
        object.__setattr__(self, "_index", MappingProxyType(index))
        adjacent = {v: tuple(sorted(ns, key=index.__getitem__)) for v, ns in neighbours.items()}
        object.__setattr__(self, "_adjacent", MappingProxyType(adjacent))
        object.__setattr__(self, "coords", MappingProxyType(dict(self.coords)))
        regions = {k: frozenset(v) for k, v in self.regions.items()}
        object.__setattr__(self, "regions", MappingProxyType(regions))

    @classmethod
    def grid(
        cls, width: int, height: int, regions: Mapping[str, Iterable[str]] | None = None
    ) -> Graph:
        """The ``width × height`` grid: nodes ``"x,y"`` with 4-neighbour edges, row-major order."""
        if width < 1 or height < 1:
            raise ModelError("graph: a grid needs width and height of at least 1")
        nodes = tuple(f"{x},{y}" for y in range(height) for x in range(width))
        edges: list[tuple[str, str]] = []
        for y in range(height):
            for x in range(width):
                if x + 1 < width:
                    edges.append((f"{x},{y}", f"{x + 1},{y}"))
                if y + 1 < height:
                    edges.append((f"{x},{y}", f"{x},{y + 1}"))
        coords = {f"{x},{y}": (float(x), float(y)) for y in range(height) for x in range(width)}
        return cls(
            nodes,
            tuple(edges),
            coords,
            {k: frozenset(v) for k, v in (regions or {}).items()},
        )

    def __contains__(self, node: object) -> bool:
        return node in self._index

    def index(self, node: str) -> int:
        """Position of ``node`` in the node order."""
        try:
            return self._index[node]
        except KeyError:
            raise ModelError(f"unknown node {node!r}") from None

    def neighbours(self, node: str) -> tuple[str, ...]:
        """Neighbours of ``node`` in node order."""
        try:
            return self._adjacent[node]
        except KeyError:
            raise ModelError(f"unknown node {node!r}") from None

    def region(self, name: str) -> frozenset[str]:
        """The node set of region ``name``."""
        try:
            return self.regions[name]
        except KeyError:
            raise ModelError(f"unknown region {name!r}") from None

    def within_hops(self, source: str, radius: int, allowed: frozenset[str]) -> tuple[str, ...]:
        """Nodes at most ``radius`` hops from ``source`` along paths inside ``allowed``.

        ``source`` itself is included (distance 0). The result is in node order.
        """
        if source not in allowed:
            return ()
        seen = {source: 0}
        queue = deque([source])
        while queue:
            v = queue.popleft()
            if seen[v] == radius:
                continue
            for u in self._adjacent[v]:
                if u in allowed and u not in seen:
                    seen[u] = seen[v] + 1
                    queue.append(u)
        return tuple(sorted(seen, key=self._index.__getitem__))
