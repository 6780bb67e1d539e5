"""Semantic checks of a scenario document: names that must exist, context-dependent ranges.

The checks run on the plain data of the located document after pydantic validated its shape.
A part of the document that failed shape validation is skipped (its problem is already
reported), so every remaining problem of a file is found in one pass.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, TypeGuard

from syncguard.model.estimation import EVENTS_WITH_AGENT, Question, sprt_problems
from syncguard.model.exceptions import Problem
from syncguard.model.properties import (
    IMPLEMENTED_QUANTIFIERS,
    NEEDS_AGENT,
    TAKES_NO_AGENT,
    UNIMPLEMENTED_QUANTIFIER,
)
from syncguard.scenario.schema import MAX_ENERGY_STEPS, MAX_GRID_NODES, MAX_POSITION_STEPS
from syncguard.scenario.suggest import Budget, Suggester
from syncguard.scenario.yaml_nodes import LocatedDocument, Path, format_path

__all__ = [
    "GRID_NAME",
    "MAX_ENERGY_STEPS",
    "MAX_GRID_NODES",
    "MAX_POSITION_STEPS",
    "SemanticChecker",
    "is_int",
]

GRID_NAME = re.compile(r"(-?\d+),(-?\d+)")
"""A node name of the grid shorthand's form, ``"x,y"``."""

_MISSING = object()


ESTIMATE_ONLY = (
    "of",
    "runs",
    "width",
    "confidence",
    "interval",
    "indifference",
    "alpha",
    "beta",
    "seed",
)
"""The fields of a ``property: estimate`` entry that no other property takes."""
DEFAULT_INDIFFERENCE = Question.indifference
DEFAULT_ERROR = Question.alpha


def is_int(value: object) -> TypeGuard[int]:
    """Whether ``value`` is an integer and not a boolean."""
    return isinstance(value, int) and not isinstance(value, bool)


def _can_exceed_zero(value: Any) -> bool:
    """Whether a (shape-valid) distribution, as written, can give a value above 0."""
    if is_int(value):
        return value > 0
    if not isinstance(value, dict):
        return False  # absent: the default, 0
    uniform, weights = value.get("uniform"), value.get("weights")
    if isinstance(uniform, list):
        return any(is_int(v) and v > 0 for v in uniform[1:])
    if isinstance(weights, list):
        return any(w > 0 for w in weights[1:] if isinstance(w, int | float))
    return False


def _grid_order(width: int) -> Any:
    def order(name: str) -> int:
        x, y = name.split(",")
        return int(y) * width + int(x)

    return order


@dataclass(frozen=True)
class _Envelope:
    """The bounds of ``disturbances.envelope`` that schedule events are checked against
    (``None``: no bound, or one that is broken and already reported)."""

    agents: list[str] | None = None
    agent_set: set[str] | None = None
    window: tuple[int, int] | None = None  # the envelope's [first, last] steps
    energy_loss: int | None = None
    max_events: int | None = None


class SemanticChecker:
    """Collects located semantic problems of one document.

    Parameters
    ----------
    doc
        The located document (its top level is a mapping).
    filename
        Used in problems.
    bad
        Paths where shape validation failed.
    """

    def __init__(self, doc: LocatedDocument, filename: str, bad: set[Path]) -> None:
        self.doc = doc
        self.filename = filename
        self.bad = bad
        # every prefix of a bad path, so that ok() needs no scan of `bad`
        self._bad_prefixes = {b[:n] for b in bad for n in range(len(b) + 1)}
        self.problems: list[Problem] = []
        self.horizon: int | None = None
        self.node_names: set[str] | None = None
        self.grid: tuple[int, int] | None = None
        self.regions: dict[str, set[str]] = {}
        self.region_names: set[str] | None = None
        self.region_order: list[str] = []
        self.agent_names: list[str] = []
        self.agent_set: set[str] = set()
        self.agent_nodes: dict[str, set[str] | None] = {}
        self.agent_energy: dict[str, bool] = {}
        self.kinds: list[str] = []  # the agents' kinds, in scenario order, once each
        self.kind_energy: dict[str, bool] = {}  # whether some agent of the kind may have energy
        self.kind_agents: dict[str, int] = {}  # how many agents have the kind
        self.kinds_complete = False  # every agent's kind is known (so others are unknown)
        self.budget = Budget()
        self._suggesters: dict[str, Suggester] = {}

    # -- helpers --------------------------------------------------------------------------
    def get(self, path: Path) -> Any:
        value: Any = self.doc.data
        for elem in path:
            if isinstance(value, list):
                if not (isinstance(elem, int) and 0 <= elem < len(value)):
                    return _MISSING
                value = value[elem]
            elif isinstance(value, dict) and elem in value:
                value = value[elem]
            else:
                return _MISSING
        return value

    def ok(self, path: Path) -> bool:
        """Whether shape validation found nothing wrong at, above or below ``path``."""
        if path in self._bad_prefixes:
            return False
        return not any(path[:n] in self.bad for n in range(len(path)))

    def suggester(self, what: str) -> Suggester:
        """The (cached) suggester for node, region, agent or site names."""
        found = self._suggesters.get(what)
        if found is not None:
            return found
        if what == "node" and self.grid is not None:
            width, height = self.grid
            names = [f"{x},{y}" for y in range(height) for x in range(width)]
            found = Suggester(
                names,
                contains=(self.node_names or set()).__contains__,
                order=_grid_order(width),
                alphabet="0123456789,",
                budget=self.budget,
            )
        elif what == "node":
            names = [k for k in self.get(("graph", "nodes")) if isinstance(k, str)]
            found = Suggester(names, budget=self.budget)
        elif what == "region":
            found = Suggester(self.region_order, budget=self.budget)
        elif what == "kind":
            found = Suggester(self.kinds, budget=self.budget)
        else:
            found = Suggester(self.agent_names, budget=self.budget)
        self._suggesters[what] = found
        return found

    def error(self, path: Path, message: str, *, at_key: bool = False) -> None:
        line, col = self.doc.key_position(path) if at_key else self.doc.value_position(path)
        self.problems.append(Problem(self.filename, line, col, format_path(path), message))

    def node_ref(self, path: Path, name: Any) -> bool:
        """Report an unknown node; return whether the name is known (or cannot be checked)."""
        if self.node_names is None or not isinstance(name, str) or name in self.node_names:
            return True
        close = self.suggester("node").nearest(name)
        if self.grid is not None:
            width, height = self.grid
            coordinates = GRID_NAME.fullmatch(name)
            if coordinates is not None:
                # a well-formed "x,y" outside the grid: not whichever name is one character
                # away; with one coordinate off the grid, the node at the edge beside it
                x, y = int(coordinates[1]), int(coordinates[2])
                inside = (0 <= x < width, 0 <= y < height)
                close = None
                if inside.count(False) == 1:
                    close = f"{min(max(x, 0), width - 1)},{min(max(y, 0), height - 1)}"
        hints = [f"did you mean {close!r}?"] if close is not None else []
        if self.grid is not None:
            hints.append(f"the grid has x in 0..{width - 1} and y in 0..{height - 1}")
        hint = f" ({' '.join(hints)})" if hints else ""
        self.error(path, f"unknown node {name!r}{hint}")
        return False

    def region_ref(self, path: Path, name: Any) -> bool:
        if self.region_names is None or not isinstance(name, str) or name in self.region_names:
            return True
        known = self.region_order
        shown = ", ".join(known[:20]) + (f", ... ({len(known)} in all)" if len(known) > 20 else "")
        hint = self.suggester("region").did_you_mean(name) or (
            f" (regions: {shown})" if known else " (graph.regions defines none)"
        )
        self.error(path, f"unknown region {name!r}{hint}")
        return False

    def agent_ref(self, path: Path, name: Any, *, at_key: bool = False) -> bool:
        if not isinstance(name, str) or not self.agent_names or name in self.agent_set:
            return True
        hint = self.suggester("agent").did_you_mean(name)
        self.error(path, f"unknown agent {name!r}{hint}", at_key=at_key)
        return False

    def step_in(self, path: Path, step: Any, low: int, note: str = "") -> bool:
        """Report a step outside ``low..horizon``."""
        if not is_int(step) or self.horizon is None:
            return True
        if low <= step <= self.horizon:
            return True
        note = note or f"the horizon is {self.horizon}"
        self.error(path, f"step {step} is outside {low}..{self.horizon} ({note})")
        return False

    # -- the checks -----------------------------------------------------------------------
    def run(self) -> list[Problem]:
        """Run every check and return the problems found."""
        horizon = self.get(("horizon",))
        if is_int(horizon) and self.ok(("horizon",)):
            self.horizon = horizon
        self.check_graph()
        self.check_agents()
        self.check_sync()
        self.check_tasks()
        self.check_disturbances()
        self.check_checks()
        return self.problems

    def check_graph(self) -> None:
        graph = self.get(("graph",))
        if not isinstance(graph, dict):
            return
        grid = graph.get("grid")
        nodes = graph.get("nodes")
        if grid is not None and nodes is not None:
            self.error(("graph", "nodes"), "give either grid or nodes, not both", at_key=True)
        elif grid is None and nodes is None:
            self.error(
                ("graph",),
                "needs either grid: {width, height} or nodes: {NAME: [x, y], ...}",
                at_key=True,
            )
        elif grid is not None:
            self._check_grid(graph, grid)
        elif isinstance(nodes, dict):
            self.node_names = {k for k in nodes if isinstance(k, str)}
            if not nodes:
                self.error(("graph", "nodes"), "needs at least one node")
        edges = graph.get("edges")
        if isinstance(edges, list) and grid is None:
            self._check_edges(edges)
        self._check_regions(graph.get("regions"))

    def _check_grid(self, graph: dict[Any, Any], grid: Any) -> None:
        """The grid shorthand: no edges of its own, a size within bounds; sets the node names."""
        if graph.get("edges") is not None:
            self.error(
                ("graph", "edges"),
                "a grid has its own 4-neighbour edges; use nodes: to list edges yourself",
                at_key=True,
            )
        if not (self.ok(("graph", "grid")) and isinstance(grid, dict)):
            return
        width, height = grid.get("width"), grid.get("height")
        if not (is_int(width) and is_int(height)):
            return
        if width * height > MAX_GRID_NODES:
            self.error(
                ("graph", "grid"),
                f"a {width}x{height} grid is too large (at most {MAX_GRID_NODES} nodes)",
            )
        else:
            self.node_names = {f"{x},{y}" for y in range(height) for x in range(width)}
            self.grid = (width, height)

    def _check_edges(self, edges: list[Any]) -> None:
        """Both ends of every edge are known nodes, and no edge is a self-loop."""
        for i, edge in enumerate(edges):
            if not isinstance(edge, list):
                continue
            for j, end in enumerate(edge):
                self.node_ref(("graph", "edges", i, j), end)
            if len(edge) == 2 and isinstance(edge[0], str) and edge[0] == edge[1]:
                self.error(
                    ("graph", "edges", i), f"self-loop on {edge[0]!r} (waiting needs no edge)"
                )

    def _check_regions(self, regions: Any) -> None:
        """Every region member is a known node; records the regions for later references."""
        if isinstance(regions, dict):
            self.region_order = [k for k in regions if isinstance(k, str)]
            self.region_names = set(self.region_order)
            for name, members in regions.items():
                if not isinstance(name, str) or not isinstance(members, list):
                    continue
                for j, member in enumerate(members):
                    self.node_ref(("graph", "regions", name, j), member)
                self.regions[name] = {m for m in members if isinstance(m, str)}
        elif self.ok(("graph", "regions")):
            # no regions at all: every region reference is unknown (a broken one: unchecked)
            self.region_names = set()

    def check_agents(self) -> None:
        agents = self.get(("agents",))
        if not isinstance(agents, dict):
            return
        self.agent_names = [k for k in agents if isinstance(k, str)]
        self.agent_set = set(self.agent_names)
        self.kinds_complete = True
        for name, spec in agents.items():
            if not isinstance(name, str) or not isinstance(spec, dict):
                self.kinds_complete = False
                continue
            path: Path = ("agents", name)
            self._note_kind(path, spec)
            allowed = self.node_names  # shared, never modified
            region = spec.get("nodes")
            if isinstance(region, str) and self.region_ref((*path, "nodes"), region):
                allowed = self.regions.get(region)
            self.agent_nodes[name] = allowed
            start = spec.get("start")
            if (
                isinstance(start, str)
                and self.node_ref((*path, "start"), start)
                and allowed is not None
                and start not in allowed
            ):
                self.error(
                    (*path, "start"),
                    f"start node {start!r} is not among the agent's nodes (region {region!r})",
                )
            energy = spec.get("energy")
            self.agent_energy[name] = isinstance(energy, dict)
            if isinstance(energy, dict):
                self.check_energy((*path, "energy"), name, energy)
        self._check_energy_steps(agents)
        self._check_position_steps(agents)

    def _note_kind(self, path: Path, spec: dict[Any, Any]) -> None:
        """Record the agent's kind, and whether it may have energy (a broken ``energy`` counts
        as energy: it is reported already, and no second problem should follow from it)."""
        kind = spec.get("kind")
        if not (isinstance(kind, str) and self.ok((*path, "kind"))):
            self.kinds_complete = False
            return
        if kind not in self.kind_energy:
            self.kinds.append(kind)
            self.kind_energy[kind] = False
        self.kind_agents[kind] = self.kind_agents.get(kind, 0) + 1
        if spec.get("energy") is not None:
            self.kind_energy[kind] = True

    def _check_position_steps(self, agents: dict[Any, Any]) -> None:
        """The positions the planner unrolls, ``(nodes the agent may enter) × (horizon + 1)``
        summed over the agents, are at most :data:`MAX_POSITION_STEPS`; reported once, at the
        agent that passes the limit."""
        if self.horizon is None:
            return
        steps = self.horizon + 1
        total = 0
        for name in agents:
            allowed = self.agent_nodes.get(name) if isinstance(name, str) else None
            if allowed is None:
                continue
            own = len(allowed) * steps
            total += own
            if total > MAX_POSITION_STEPS:
                others = f", {total} with the agents before it" if total > own else ""
                self.error(
                    ("agents", name),
                    f"{len(allowed)} nodes × (horizon {self.horizon} + 1) = {own} positions "
                    f"to plan over{others}, more than the limit of {MAX_POSITION_STEPS} "
                    "(lower the horizon, or restrict the agent with nodes: REGION)",
                )
                return

    def _check_energy_steps(self, agents: dict[Any, Any]) -> None:
        """The energy levels the planner unrolls, ``capacity × (horizon + 1)`` summed over the
        agents, are at most :data:`MAX_ENERGY_STEPS`; reported once, at the capacity that
        passes the limit (an agent whose capacity is broken, and so reported, counts 0)."""
        if self.horizon is None:
            return
        steps = self.horizon + 1
        total = 0
        for name, spec in agents.items():
            energy = spec.get("energy") if isinstance(spec, dict) else None
            path: Path = ("agents", name, "energy", "capacity")
            capacity = energy.get("capacity") if isinstance(energy, dict) else None
            if not (is_int(capacity) and self.ok(path)):
                continue
            total += capacity * steps
            if total > MAX_ENERGY_STEPS:
                own = capacity * steps
                others = f", {total} with the agents before it" if total > own else ""
                self.error(
                    path,
                    f"capacity {capacity} × (horizon {self.horizon} + 1) = {own} energy levels "
                    f"to plan over{others}, more than the limit of {MAX_ENERGY_STEPS} "
                    "(lower the capacity or the horizon)",
                )
                return

    def check_energy(self, path: Path, agent: str, energy: dict[Any, Any]) -> None:
        capacity, initial = energy.get("capacity"), energy.get("initial")
        if (
            is_int(capacity)
            and is_int(initial)
            and initial > capacity
            and self.ok((*path, "capacity"))
            and self.ok((*path, "initial"))
        ):
            self.error((*path, "initial"), f"initial {initial} is above the capacity {capacity}")
        recharge = energy.get("recharge")
        if not isinstance(recharge, dict):
            return
        rpath: Path = (*path, "recharge")
        at = recharge.get("at")
        self.region_ref((*rpath, "at"), at)
        partners = recharge.get("with")
        if isinstance(partners, list):
            seen: set[str] = set()
            for j, partner in enumerate(partners):
                if not isinstance(partner, str):
                    continue
                if partner == agent:
                    self.error((*rpath, "with", j), "an agent cannot recharge with itself")
                elif partner in seen:
                    self.error((*rpath, "with", j), f"agent {partner!r} is listed twice")
                else:
                    self.agent_ref((*rpath, "with", j), partner)
                seen.add(partner)
        if at is None and not partners and self.ok(rpath):
            self.error(rpath, "needs at: REGION and/or with: [AGENTS]", at_key=True)

    def check_sync(self) -> None:
        sync = self.get(("sync",))
        if not isinstance(sync, dict):
            return
        for name, clauses in sync.items():
            path: Path = ("sync", name)
            self.agent_ref(path, name, at_key=True)
            if not isinstance(clauses, list):
                continue
            for i, clause in enumerate(clauses):
                if isinstance(clause, dict):
                    self._check_sync_clause(name, (*path, i), clause)

    def _check_sync_clause(self, name: Any, cpath: Path, clause: dict[Any, Any]) -> None:
        if self._check_relay_clause(cpath, clause):
            return
        at, partner = clause.get("at"), clause.get("with")
        metres, hops, of = clause.get("within"), clause.get("within_hops"), clause.get("of")
        ranged = metres is not None or hops is not None
        if at is not None and partner is not None and not ranged:
            self.error(cpath, "a clause has exactly one of at or with (write two clauses)")
        elif metres is not None and hops is not None:
            self.error(cpath, "a range link has one of within (metres) or within_hops, not both")
        elif ranged and (at is not None or partner is not None):
            given = "at" if at is not None else "with"
            self.error(
                cpath,
                f"a clause has exactly one of at, with or a range link (within/within_hops "
                f"with of), not {given} and {'within' if metres is not None else 'within_hops'} "
                "(write two clauses)",
            )
        elif not ranged and of is not None:
            if at is None and partner is None:
                self.error(
                    cpath,
                    "of: names the partner of a range link: add within: X (metres) "
                    "or within_hops: N",
                )
            else:
                self.error(
                    (*cpath, "of"),
                    "belongs to a range link (within or within_hops); at and with take no of",
                )
        elif ranged and of is None:
            if self.ok(cpath):
                self.error(cpath, "a range link needs of: AGENT (the agent to be in range of)")
        elif at is None and partner is None and not ranged and self.ok(cpath):
            self.error(
                cpath,
                "a clause needs at: REGION, with: AGENT or a range link "
                "(within: X or within_hops: N, with of: AGENT), or relay: {within: X} "
                "(or {within_hops: N})",
            )
        self.region_ref((*cpath, "at"), at)
        for key, other in (("with", partner), ("of", of)):
            if isinstance(other, str) and other == name:
                what = "always with itself" if key == "with" else "always in range of itself"
                self.error((*cpath, key), f"an agent is {what}")
            else:
                self.agent_ref((*cpath, key), other)

    def _check_relay_clause(self, cpath: Path, clause: dict[Any, Any]) -> bool:
        """The checks of a relay clause (``relay``, ``ground``, ``max_relays``); whether the
        clause's other checks are to be left out (it is a relay, or nothing but relay keys)."""
        relay, ground, most = clause.get("relay"), clause.get("ground"), clause.get("max_relays")
        others = [
            k for k in ("at", "with", "within", "within_hops", "of") if clause.get(k) is not None
        ]
        if relay is None:
            extra = [k for k, v in (("ground", ground), ("max_relays", most)) if v is not None]
            if not extra:
                return False
            if not others:
                self.error(
                    cpath,
                    f"{extra[0]}: belongs to a relay: add relay: {{within: X}} (metres) "
                    "or relay: {within_hops: N}",
                )
                return True
            for key in extra:
                self.error(
                    (*cpath, key), "belongs to a relay clause; at, with and range links take none"
                )
            return False
        if others:
            self.error(
                cpath,
                "a clause has exactly one of at, with, a range link or a relay, not relay and "
                f"{others[0]} (write two clauses)",
            )
        rpath: Path = (*cpath, "relay")
        if isinstance(relay, dict):
            metres, hops = relay.get("within"), relay.get("within_hops")
            if metres is not None and hops is not None:
                self.error(rpath, "a relay has one of within (metres) or within_hops, not both")
            elif metres is None and hops is None and self.ok(rpath):
                self.error(rpath, "a relay needs within: X (metres) or within_hops: N")
        self.region_ref((*cpath, "ground"), ground)
        return True

    def _site(self, path: Path, site: Any, step: int, ids: dict[str, tuple[int, Path]]) -> None:
        if not isinstance(site, dict):
            return
        site_id = site.get("id")
        if isinstance(site_id, str):
            if site_id in ids:
                line, _ = self.doc.value_position(ids[site_id][1])
                self.error((*path, "id"), f"site id {site_id!r} is already used (line {line})")
            else:
                ids[site_id] = (step, (*path, "id"))
        at = site.get("at")
        if isinstance(at, list):
            for j, node in enumerate(at):
                self.node_ref((*path, "at", j), node)
        self._site_count(path, site)

    def _site_count(self, path: Path, site: dict[Any, Any]) -> None:
        """A collaborative site's ``count`` is at most the number of agents that may satisfy
        it (the agents of its kinds, or every agent)."""
        count = site.get("count")
        if not (is_int(count) and count > 1 and self.ok((*path, "count"))):
            return
        kinds = site.get("kinds")
        if kinds is None:
            available = len(self.agent_names)
            who = "agent" if available == 1 else "agents"
            where = f"the team has {available} {who}"
        elif isinstance(kinds, list) and self.ok((*path, "kinds")) and self.kinds_complete:
            names = sorted({k for k in kinds if isinstance(k, str)})
            available = sum(self.kind_agents.get(k, 0) for k in names)
            shown = ", ".join(repr(k) for k in names)
            who = "agent" if available == 1 else "agents"
            kind = "kind" if len(names) == 1 else "kinds"
            where = f"the team has {available} {who} of {kind} {shown}"
        else:
            return
        if count > available:
            self.error(
                (*path, "count"),
                f"count {count} needs {count} distinct agents on the site at one step, but {where}",
            )

    def check_tasks(self) -> None:
        ids: dict[str, tuple[int, Path]] = {}
        tasks = self.get(("tasks",))
        if isinstance(tasks, list):
            for i, site in enumerate(tasks):
                self._site(("tasks", i), site, 0, ids)
        updates = self.get(("task_updates",))
        if not isinstance(updates, list):
            return
        big = (self.horizon or 0) + 1
        order = sorted(
            (u.get("step") if is_int(u.get("step")) else big, i)
            for i, u in enumerate(updates)
            if isinstance(u, dict)
        )
        for _, i in order:
            update = updates[i]
            path: Path = ("task_updates", i)
            self.step_in(
                (*path, "step"),
                update.get("step"),
                1,
                "updates happen at steps 1..horizon; use tasks: for step 0",
            )
            add = update.get("add")
            if isinstance(add, list):
                step = update.get("step") if is_int(update.get("step")) else big
                for j, site in enumerate(add):
                    self._site((*path, "add", j), site, step, ids)
        removed: dict[str, int] = {}
        for _, i in order:
            update = updates[i]
            step = update.get("step") if is_int(update.get("step")) else big
            remove = update.get("remove")
            if not isinstance(remove, list):
                continue
            for j, site_id in enumerate(remove):
                rpath: Path = ("task_updates", i, "remove", j)
                if not isinstance(site_id, str):
                    continue
                if site_id not in ids:
                    sites = self._suggesters.get("site")
                    if sites is None:
                        sites = self._suggesters["site"] = Suggester(list(ids), budget=self.budget)
                    self.error(rpath, f"unknown site id {site_id!r}{sites.did_you_mean(site_id)}")
                elif ids[site_id][0] > step:
                    self.error(rpath, f"site {site_id!r} is only added at step {ids[site_id][0]}")
                elif site_id in removed:
                    self.error(
                        rpath, f"site {site_id!r} is already removed at step {removed[site_id]}"
                    )
                else:
                    removed[site_id] = step

    def check_disturbances(self) -> None:
        dist = self.get(("disturbances",))
        if not isinstance(dist, dict):
            return
        env = dist.get("envelope")
        envelope = self._check_envelope(env) if isinstance(env, dict) else _Envelope()
        random = dist.get("random")
        if isinstance(random, dict):
            self._check_random(random)
        schedule = dist.get("schedule")
        if not isinstance(schedule, list) or not schedule:
            return
        if env is None:
            self.error(
                ("disturbances", "schedule"),
                "a schedule needs disturbances.envelope (events must lie inside it)",
                at_key=True,
            )
            return
        seen: set[tuple[str, int]] = set()
        for i, event in enumerate(schedule):
            if isinstance(event, dict):
                self._check_event(i, event, envelope, seen)
        max_events = envelope.max_events
        if max_events is not None and len(schedule) > max_events:
            self.error(
                ("disturbances", "schedule", max_events),
                f"more events ({len(schedule)}) than the envelope's max_events ({max_events})",
            )

    def _check_envelope(self, env: dict[Any, Any]) -> _Envelope:
        """Check ``disturbances.envelope`` and return the bounds its schedule is held to (a
        bound that is broken, and so already reported, is ``None``: not held against events)."""
        epath: Path = ("disturbances", "envelope")
        agents = env.get("agents")
        env_agents: list[str] | None = None
        if isinstance(agents, list) and self.ok((*epath, "agents")):
            env_agents = [a for a in agents if isinstance(a, str)]
            self._check_envelope_agents(env_agents)
        steps = env.get("steps")
        window: tuple[int, int] | None = None
        if isinstance(steps, list) and self.ok((*epath, "steps")) and len(steps) == 2:
            window = self._window((*epath, "steps"), steps)
        most = env.get("energy_loss", 0)
        events = env.get("max_events", 1)
        return _Envelope(
            agents=env_agents,
            agent_set=set(env_agents) if env_agents is not None else None,
            window=window,
            energy_loss=most if is_int(most) and self.ok((*epath, "energy_loss")) else None,
            max_events=events if is_int(events) and self.ok((*epath, "max_events")) else None,
        )

    def _check_envelope_agents(self, agents: list[str]) -> None:
        seen: set[str] = set()
        for j, name in enumerate(agents):
            path: Path = ("disturbances", "envelope", "agents", j)
            if name in seen:
                self.error(path, f"agent {name!r} is listed twice")
            self.agent_ref(path, name)
            seen.add(name)

    def _window(self, spath: Path, steps: list[Any]) -> tuple[int, int] | None:
        """The ``[first, last]`` steps at ``spath`` (the envelope's, or a random model's), if
        both are in range and in order."""
        first, last = steps
        # all() stops at the first step out of range: one problem, not two
        in_range = all(
            self.step_in((*spath, j), s, 1, "disturbances happen at steps 1..horizon")
            for j, s in enumerate(steps)
        )
        if first > last:
            self.error(spath, f"first step {first} is after last step {last}")
        elif in_range:
            return (first, last)
        return None

    def _check_random(self, random: dict[Any, Any]) -> None:
        """``disturbances.random``: known kinds, windows within the horizon, distributions in
        one form each, with ``lo <= hi`` and positive weights, and energy losses only for kinds
        with energy."""
        for kind, entry in random.items():
            if not isinstance(kind, str):
                continue
            path: Path = ("disturbances", "random", kind)
            known = self._kind_ref(path, kind)
            if not isinstance(entry, dict):
                continue
            steps = entry.get("steps")
            if isinstance(steps, list) and self.ok((*path, "steps")) and len(steps) == 2:
                self._window((*path, "steps"), steps)
            for key in ("radius", "energy_loss"):
                value = entry.get(key)
                if isinstance(value, dict) and self.ok((*path, key)):
                    self._check_distribution((*path, key), value)
            loss = entry.get("energy_loss")
            if (
                known
                and self.kinds_complete
                and not self.kind_energy.get(kind, True)
                and self.ok((*path, "energy_loss"))
                and _can_exceed_zero(loss)
            ):
                self.error(
                    (*path, "energy_loss"),
                    f"energy_loss needs agents with energy: no agent of kind {kind!r} has energy",
                )

    def _kind_ref(self, path: Path, kind: str) -> bool:
        """Report an unknown agent kind (at its key); return whether it is known (or cannot
        be checked: some agent's kind is broken, and so reported)."""
        if not self.kinds_complete or kind in self.kind_energy:
            return True
        shown = ", ".join(self.kinds[:20]) + (
            f", ... ({len(self.kinds)} in all)" if len(self.kinds) > 20 else ""
        )
        hint = self.suggester("kind").did_you_mean(kind) or f" (the agents' kinds: {shown})"
        self.error(path, f"unknown kind {kind!r}: no agent has it{hint}", at_key=True)
        return False

    def _check_distribution(self, path: Path, value: dict[Any, Any]) -> None:
        """A distribution's mapping form: exactly one of ``uniform`` and ``weights``;
        ``lo <= hi``; weights with a positive sum (each weight is >= 0 and finite by shape)."""
        uniform, weights = value.get("uniform"), value.get("weights")
        if uniform is not None and weights is not None:
            self.error((*path, "weights"), "give either uniform or weights, not both", at_key=True)
        elif uniform is None and weights is None:
            self.error(path, "needs uniform: [lo, hi] or weights: [w0, w1, ...]", at_key=True)
        elif isinstance(uniform, list) and len(uniform) == 2:
            lo, hi = uniform
            if is_int(lo) and is_int(hi) and lo > hi:
                self.error((*path, "uniform"), f"lo {lo} is above hi {hi} (write [lo, hi])")
        elif isinstance(weights, list) and weights and all(w == 0 for w in weights):
            self.error((*path, "weights"), "the weights are all 0 (at least one must be > 0)")

    def _check_event(
        self, i: int, event: dict[Any, Any], envelope: _Envelope, seen: set[tuple[str, int]]
    ) -> None:
        """One event of the schedule: known names, inside the envelope, changes something, and
        the only one for its agent and step (``seen`` holds the earlier ones)."""
        path: Path = ("disturbances", "schedule", i)
        agent: Any = event.get("agent")
        step: Any = event.get("step")
        to: Any = event.get("to")
        loss: Any = event.get("energy_loss", 0)
        known_agent = isinstance(agent, str) and self.agent_ref((*path, "agent"), agent)
        if known_agent and envelope.agent_set is not None and agent not in envelope.agent_set:
            self.error(
                (*path, "agent"),
                f"agent {agent!r} is not among the envelope's agents {envelope.agents}",
            )
        self._check_event_step(path, step, envelope.window)
        if isinstance(to, str) and self.node_ref((*path, "to"), to) and known_agent:
            allowed = self.agent_nodes.get(agent) if isinstance(agent, str) else None
            if allowed is not None and to not in allowed:
                self.error((*path, "to"), f"node {to!r} is not among {agent}'s nodes")
        if is_int(loss) and self.ok((*path, "energy_loss")):
            self._check_event_loss(path, agent, to, loss, envelope.energy_loss)
        if isinstance(agent, str) and is_int(step):
            if (agent, step) in seen:
                self.error(
                    path,
                    f"a second event for {agent!r} at step {step} (at most one per agent and step)",
                )
            seen.add((agent, step))

    def _check_event_step(self, path: Path, step: Any, window: tuple[int, int] | None) -> None:
        if self.step_in((*path, "step"), step, 1, "disturbances happen at steps 1..horizon") and (
            window is not None and is_int(step) and not window[0] <= step <= window[1]
        ):
            self.error(
                (*path, "step"),
                f"step {step} is outside the envelope's steps [{window[0]}, {window[1]}]",
            )

    def _check_event_loss(
        self, path: Path, agent: Any, to: Any, loss: int, most: int | None
    ) -> None:
        if most is not None and loss > most:
            self.error(
                (*path, "energy_loss"),
                f"energy_loss {loss} is above the envelope's energy_loss {most}",
            )
        if loss > 0 and isinstance(agent, str) and not self.agent_energy.get(agent, True):
            self.error((*path, "energy_loss"), f"agent {agent!r} has no energy")
        if loss == 0 and to is None and self.ok(path):
            self.error(path, "the event changes nothing: give to: NODE or energy_loss")

    def _check_estimate_entry(self, path: Path, entry: dict[Any, Any]) -> None:
        """A ``property: estimate`` entry (docs/estimate.md): a random model to draw from, an
        agent exactly where the event needs one, no field of ``verify``'s properties, and an
        ``expect`` that is one threshold the SPRT can decide."""
        dist = self.get(("disturbances",))
        if not (isinstance(dist, dict) and dist.get("random") is not None):
            self.error(
                (*path, "property"),
                "property estimate needs a random disturbance model (disturbances.random:)",
            )
        of = entry.get("of", "task")
        agent = entry.get("agent")
        if isinstance(of, str) and self.ok((*path, "of")):
            if of in EVENTS_WITH_AGENT and agent is None:
                self.error(path, f"estimate of {of} needs agent: NAME")
            if of in ("task", "conditions") and agent is not None:
                self.error((*path, "agent"), f"estimate of {of} takes no agent", at_key=True)
            if of != "recoverable" and entry.get("max_steps") is not None:
                self.error(
                    (*path, "max_steps"),
                    "max_steps only applies to an estimate of recoverable",
                    at_key=True,
                )
        for key, default in (("from", 0), ("assume", None), ("until_sync", False)):
            if entry.get(key, default) != default:
                self.error((*path, key), f"{key} does not apply to property: estimate", at_key=True)
        if entry.get("plans") is not None:
            self.error(
                (*path, "plans"),
                "plans does not apply to property: estimate (its runs use the own planner)",
                at_key=True,
            )
        expect = entry.get("expect")
        if expect is None or not self.ok((*path, "expect")):
            return
        if not isinstance(expect, dict):
            self.error(
                (*path, "expect"),
                "an estimate expects {at_least: p} or {at_most: p}, not a verdict",
            )
            return
        given = [k for k in ("at_least", "at_most") if expect.get(k) is not None]
        if len(given) != 1:
            self.error((*path, "expect"), "give at_least: p or at_most: p (one of them)")
            return
        if entry.get("width") is not None:
            self.error(
                (*path, "width"),
                f"width and expect {given[0]} exclude each other (a threshold is decided by "
                "the SPRT, a width asks for an interval)",
                at_key=True,
            )
        if not all(self.ok((*path, k)) for k in ("indifference", "alpha", "beta")):
            return
        # the region around θ lies inside (0, 1) iff the one around 1 − θ does (at_most)
        for message in sprt_problems(
            float(expect[given[0]]),
            entry.get("indifference", DEFAULT_INDIFFERENCE),
            entry.get("alpha", DEFAULT_ERROR),
            entry.get("beta", DEFAULT_ERROR),
        ):
            self.error((*path, "expect"), message)

    def check_checks(self) -> None:
        checks = self.get(("check",))
        if not isinstance(checks, list):
            return
        for i, entry in enumerate(checks):
            if not isinstance(entry, dict):
                continue
            path: Path = ("check", i)
            prop = entry.get("property")
            agent = entry.get("agent")
            if agent is not None:
                self.agent_ref((*path, "agent"), agent)
            if not isinstance(prop, str) or not self.ok((*path, "property")):
                continue
            if prop == "estimate":
                self._check_estimate_entry(path, entry)
                continue
            for key in ESTIMATE_ONLY:
                if entry.get(key) is not None:
                    self.error(
                        (*path, key), f"{key} only applies to property: estimate", at_key=True
                    )
            if isinstance(entry.get("expect"), dict):
                self.error(
                    (*path, "expect"),
                    "expect {at_least: p} or {at_most: p} only applies to property: estimate; "
                    f"property {prop} expects a verdict",
                )
            if prop in NEEDS_AGENT and agent is None:
                self.error(path, f"property {prop} needs agent: NAME")
            if prop in TAKES_NO_AGENT and agent is not None:
                self.error((*path, "agent"), f"property {prop} takes no agent", at_key=True)
            max_steps = entry.get("max_steps")
            until_sync = entry.get("until_sync") is True
            if prop == "recoverability":
                if max_steps is not None and until_sync:
                    self.error(path, "give max_steps or until_sync: true, not both")
                elif max_steps is None and not until_sync and self.ok(path):
                    self.error(path, "recoverability needs max_steps: N or until_sync: true")
            else:
                for key, given in (
                    ("max_steps", max_steps is not None),
                    ("until_sync", until_sync),
                ):
                    if given:
                        self.error(
                            (*path, key), f"{key} only applies to recoverability", at_key=True
                        )
            if entry.get("assume") is not None and prop in ("plan", "recoverability"):
                self.error(
                    (*path, "assume"), f"property {prop} has no hypothesis to drop", at_key=True
                )
            plans = entry.get("plans")
            if (
                isinstance(plans, str)
                and plans not in IMPLEMENTED_QUANTIFIERS
                and self.ok((*path, "plans"))
            ):
                self.error((*path, "plans"), UNIMPLEMENTED_QUANTIFIER.format(plans=plans))
            start = entry.get("from")
            if is_int(start) and self.horizon is not None and start > self.horizon:
                self.error((*path, "from"), f"from {start} is outside 0..{self.horizon}")
