"""A mission: the multi-agent system, its sync states, tasks, planner settings and disturbances."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import ClassVar, Literal

from syncguard.model.agents import Agent
from syncguard.model.disturbance import DisturbanceEvent, Envelope, RandomModel
from syncguard.model.exceptions import ModelError
from syncguard.model.graph import Graph
from syncguard.model.state import AgentState, JointState
from syncguard.model.sync import (
    AtRegion,
    InRange,
    Ranged,
    RangeReach,
    Relay,
    SyncRule,
    WithAgent,
    relayed_from,
)
from syncguard.model.tasks import TaskSite, TaskUpdate

Algorithm = Literal["alg1", "alg3"]
Objective = Literal["makespan", "energy"]


@dataclass(frozen=True)
class PlannerConfig:
    """Which of the paper's algorithms plans, for which objective, how often, with which seed."""

    algorithm: Algorithm = "alg3"
    objective: Objective = "makespan"
    replan_every: int = 1
    seed: int = 0

    def __post_init__(self) -> None:
        if self.algorithm not in ("alg1", "alg3"):
            raise ModelError(f"planner algorithm must be alg1 or alg3, not {self.algorithm!r}")
        if self.objective not in ("makespan", "energy"):
            raise ModelError(
                f"planner objective must be makespan or energy, not {self.objective!r}"
            )
        if self.replan_every < 1:
            raise ModelError("planner replan_every must be >= 1")


@dataclass(frozen=True, eq=False)
class Mission:
    """Everything the model needs about one scenario (docs/design.md §2).

    Steps run ``0..horizon``; agents are kept in scenario order, which is also the order of
    every joint state.
    """

    name: str
    horizon: int
    graph: Graph
    agents: tuple[Agent, ...]
    sync: Mapping[str, SyncRule] = field(default_factory=dict)
    tasks: tuple[TaskSite, ...] = ()
    task_updates: tuple[TaskUpdate, ...] = ()
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    envelope: Envelope | None = None
    schedule: tuple[DisturbanceEvent, ...] = ()
    MAX_RELAYED_KEPT: ClassVar[int] = 100_000
    """Joint positions whose relayed agents :meth:`relayed_agents` keeps, per mission."""

    random_model: RandomModel | None = None
    """The random disturbance model (``disturbances.random``) for statistical estimation;
    ``verify`` never reads it (it quantifies over :attr:`envelope`)."""
    _index: Mapping[str, int] = field(init=False, repr=False)
    _added: Mapping[str, int] = field(init=False, repr=False)
    _removed: Mapping[str, int] = field(init=False, repr=False)
    _sites: Mapping[str, TaskSite] = field(init=False, repr=False)
    _ranges: RangeReach = field(init=False, repr=False)
    _grounds: dict[Relay, frozenset[str]] = field(init=False, repr=False)
    _relayed: dict[tuple[Relay, tuple[str, ...]], frozenset[int]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.horizon < 0:
            raise ModelError("horizon must be >= 0")
        index = {a.name: i for i, a in enumerate(self.agents)}
        if len(index) != len(self.agents):
            raise ModelError("duplicate agent names")
        object.__setattr__(self, "_index", MappingProxyType(index))
        for agent in self.agents:
            unknown = sorted(agent.nodes - set(self.graph.nodes))
            if unknown:
                raise ModelError(f"agent {agent.name}: unknown nodes {unknown}")
            for partner in agent.recharge_partners:
                if partner not in index or partner == agent.name:
                    raise ModelError(f"agent {agent.name}: bad recharge partner {partner!r}")
        for name, rule in self.sync.items():
            if name not in index:
                raise ModelError(f"sync: unknown agent {name!r}")
            for clause in rule:
                if isinstance(clause, WithAgent | InRange) and (
                    clause.agent not in index or clause.agent == name
                ):
                    raise ModelError(f"sync of {name}: bad partner {clause.agent!r}")
                if isinstance(clause, Relay) and clause.ground is not None:
                    unknown = sorted(n for n in clause.ground if n not in self.graph)
                    if unknown:
                        raise ModelError(
                            f"sync of {name}: relay ground has unknown nodes {unknown}"
                        )
                if isinstance(clause, InRange | Relay) and clause.metres is not None:
                    missing = [n for n in self.graph.nodes if n not in self.graph.coords]
                    if missing:
                        raise ModelError(
                            f"sync of {name}: {clause.describe()} needs coordinates on every "
                            f"node ({missing[0]!r} has none)"
                        )
        object.__setattr__(self, "_ranges", RangeReach(self.graph))
        object.__setattr__(self, "_grounds", {})
        object.__setattr__(self, "_relayed", {})
        object.__setattr__(self, "sync", MappingProxyType(dict(self.sync)))
        self._check_random_model()
        added: dict[str, int] = {}
        removed: dict[str, int] = {}
        sites: dict[str, TaskSite] = {}
        for site in self.tasks:
            self._add_site(site, 0, added, sites)
        for update in sorted(self.task_updates, key=lambda u: u.step):
            if not 1 <= update.step <= self.horizon:
                raise ModelError(f"task update at step {update.step} is outside 1..{self.horizon}")
            for site in update.add:
                self._add_site(site, update.step, added, sites)
            for site_id in update.remove:
                if site_id not in added or added[site_id] > update.step or site_id in removed:
                    raise ModelError(
                        f"task update at step {update.step}: cannot remove {site_id!r}"
                    )
                removed[site_id] = update.step
        object.__setattr__(self, "_added", MappingProxyType(added))
        object.__setattr__(self, "_removed", MappingProxyType(removed))
        object.__setattr__(self, "_sites", MappingProxyType(sites))

    def _check_random_model(self) -> None:
        if self.random_model is None:
            return
        kinds = {a.kind for a in self.agents}
        for entry in self.random_model.kinds:
            if entry.kind not in kinds:
                raise ModelError(f"random disturbances: no agent has kind {entry.kind!r}")
            if entry.last > self.horizon:
                raise ModelError(
                    f"random disturbances of {entry.kind}: steps [{entry.first}, {entry.last}] "
                    f"go past the horizon {self.horizon}"
                )

    def _add_site(
        self, site: TaskSite, step: int, added: dict[str, int], sites: dict[str, TaskSite]
    ) -> None:
        if site.id in added:
            raise ModelError(f"task site id {site.id!r} is used twice")
        unknown = sorted(n for n in site.nodes if n not in self.graph)  # O(sites), not O(nodes)
        if unknown:
            raise ModelError(f"task site {site.id}: unknown nodes {unknown}")
        added[site.id] = step
        sites[site.id] = site

    # -- agents ---------------------------------------------------------------------------
    @property
    def agent_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.agents)

    def index(self, agent: str) -> int:
        """Position of ``agent`` in the scenario's agent order."""
        try:
            return self._index[agent]
        except KeyError:
            raise ModelError(f"unknown agent {agent!r}") from None

    def agent(self, name: str) -> Agent:
        return self.agents[self.index(name)]

    def initial_state(self) -> JointState:
        """The joint start state."""
        return tuple(
            AgentState(a.start, None if a.energy is None else a.energy.initial) for a in self.agents
        )

    # -- sync -----------------------------------------------------------------------------
    def sync_rule(self, agent: str) -> SyncRule:
        return self.sync.get(agent, ())

    def always_in_sync(self, agent: str) -> bool:
        """An agent with no sync rule is permanently linked (the paper's UGVs and bases)."""
        return not self.sync_rule(agent)

    def in_sync(self, agent: str, joint: JointState) -> bool:
        """Whether ``joint`` lies in ``X^agent_sync``."""
        rule = self.sync_rule(agent)
        if not rule:
            return True
        node = joint[self.index(agent)].node
        for clause in rule:
            if isinstance(clause, AtRegion):
                if node in clause.nodes:
                    return True
            elif isinstance(clause, InRange):
                if self.in_range(clause, node, joint[self.index(clause.agent)].node):
                    return True
            elif isinstance(clause, Relay):
                if self.relayed(clause, agent, joint):
                    return True
            elif joint[self.index(clause.agent)].node == node:
                return True
        return False

    def grounded(self, clause: Relay, agent: str, node: str) -> bool:
        """Whether ``agent`` on ``node`` is grounded for ``clause`` (docs/semantics.md,
        "Relays"): it is always in sync, or ``node`` is within range of the ground region."""
        return self.always_in_sync(agent) or node in self.ground_reach(clause)

    def ground_reach(self, clause: Relay) -> frozenset[str]:
        """The nodes within ``clause``'s range of some node of its ground region (none without
        a ground region; kept once computed)."""
        found = self._grounds.get(clause)
        if found is None:
            nodes: set[str] = set()
            for g in sorted(clause.ground or ()):
                nodes |= self.reach(clause, g)
            found = self._grounds[clause] = frozenset(nodes)
        return found

    def relayed(self, clause: Relay, agent: str, joint: JointState) -> bool:
        """Whether the communication graph of ``joint`` (an edge between two agents whose
        nodes are within ``clause``'s range) joins ``agent`` to a grounded agent by a chain of
        at most :meth:`Relay.layers` links."""
        return self.index(agent) in self.relayed_agents(clause, tuple(s.node for s in joint))

    def relayed_agents(self, clause: Relay, nodes: tuple[str, ...]) -> frozenset[int]:
        """The indices of the agents that ``clause`` relays when the agents stand on ``nodes``
        (one node per agent, in the scenario's order): computed with networkx once per joint
        position and kept, since every agent of a step asks about the same graph."""
        key = (clause, nodes)
        found = self._relayed.get(key)
        if found is None:
            names = self.agent_names
            grounded = [k for k, v in enumerate(nodes) if self.grounded(clause, names[k], v)]
            links = [
                (a, b)
                for a in range(len(nodes))
                for b in range(a + 1, len(nodes))
                if self.in_range(clause, nodes[a], nodes[b])
            ]
            found = relayed_from(len(nodes), links, grounded, clause.layers(len(names)))
            if len(self._relayed) >= self.MAX_RELAYED_KEPT:
                self._relayed.clear()  # a bound on memory; the values are recomputed at need
            self._relayed[key] = found
        return found

    def in_range(self, clause: Ranged, node: str, other: str) -> bool:
        """Whether ``other`` is within ``clause``'s range of ``node`` (docs/semantics.md,
        "Range links")."""
        return self._ranges.within(clause, node, other)

    def reach(self, clause: Ranged, node: str) -> frozenset[str]:
        """The nodes within ``clause``'s range of ``node`` (``node`` itself included), on the
        whole graph (kept once computed)."""
        return self._ranges.reach(clause, node)

    # -- tasks ----------------------------------------------------------------------------
    def site(self, site_id: str) -> TaskSite:
        try:
            return self._sites[site_id]
        except KeyError:
            raise ModelError(f"unknown task site {site_id!r}") from None

    @property
    def all_sites(self) -> tuple[TaskSite, ...]:
        """Every site that is ever part of the assignment, in order of appearance."""
        return tuple(self._sites.values())

    def site_active(self, site_id: str, step: int) -> bool:
        """Whether the site is in the assignment at ``step`` (updates of ``step`` applied)."""
        removed = self._removed.get(site_id)
        return self._added[site_id] <= step and (removed is None or step < removed)

    def sites_at(self, step: int) -> tuple[TaskSite, ...]:
        """``Ξ`` at ``step``, before confirmed sites are taken out."""
        return tuple(s for s in self._sites.values() if self.site_active(s.id, step))

    def required_sites(self) -> tuple[TaskSite, ...]:
        """Sites ever required and never removed: what task time waits for."""
        return tuple(s for s in self._sites.values() if s.id not in self._removed)

    def site_added_at(self, site_id: str) -> int:
        return self._added[site_id]

    def updates_after(self, step: int) -> bool:
        """Whether any task update happens at a step after ``step``."""
        return any(u.step > step and (u.add or u.remove) for u in self.task_updates)

    def additions_after(self, step: int) -> bool:
        """Whether any site is added at a step after ``step`` (Theorem 2, condition 1)."""
        return any(u.step > step and u.add for u in self.task_updates)
