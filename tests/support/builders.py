"""Small builders to write missions, states and plans in a line of test code."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from syncguard.model import (
    Agent,
    AgentPlan,
    AgentState,
    AtRegion,
    DisturbanceEvent,
    Energy,
    Envelope,
    Graph,
    JointPlan,
    JointState,
    Mission,
    PlannerConfig,
    Recharge,
    SyncClause,
    TaskSite,
    TaskUpdate,
    WithAgent,
    joint_successor,
)

StateSpec = AgentState | str | tuple[str, int | None]
"""``"n0"`` (no energy), ``("n0", 3)`` or an :class:`AgentState`."""


def st(node: str, energy: int | None = None) -> AgentState:
    """Shorthand for ``AgentState(node, energy)``."""
    return AgentState(node, energy)


def as_state(spec: StateSpec) -> AgentState:
    if isinstance(spec, AgentState):
        return spec
    if isinstance(spec, str):
        return AgentState(spec, None)
    node, energy = spec
    return AgentState(node, energy)


def line_graph(
    n: int, regions: Mapping[str, Iterable[str]] | None = None, prefix: str = "n"
) -> Graph:
    """``n0 - n1 - ... - n{n-1}`` in that node order."""
    nodes = tuple(f"{prefix}{i}" for i in range(n))
    edges = tuple((nodes[i], nodes[i + 1]) for i in range(n - 1))
    return Graph(nodes, edges, {}, {k: frozenset(v) for k, v in (regions or {}).items()})


def graph(
    nodes: Sequence[str],
    edges: Sequence[tuple[str, str]],
    regions: Mapping[str, Iterable[str]] | None = None,
) -> Graph:
    """An explicit graph; node order is the order given."""
    return Graph(
        tuple(nodes), tuple(edges), {}, {k: frozenset(v) for k, v in (regions or {}).items()}
    )


def grid(width: int, height: int, regions: Mapping[str, Iterable[str]] | None = None) -> Graph:
    return Graph.grid(width, height, regions)


def make_agent(
    g: Graph,
    name: str,
    start: str,
    *,
    kind: str = "uav",
    nodes: Iterable[str] | str | None = None,
    capacity: int | None = None,
    initial: int | None = None,
    move_cost: int = 1,
    wait_cost: int = 0,
    rate: int | None = None,
    at: str | Iterable[str] | None = None,
    with_: Sequence[str] = (),
) -> Agent:
    """An agent; ``capacity=None`` means no energy dimension.

    ``nodes`` is a region name, a node list or ``None`` (every node). ``rate`` switches on
    recharge: at region/nodes ``at`` and/or co-located with the agents ``with_``.
    """
    if nodes is None:
        allowed = frozenset(g.nodes)
    elif isinstance(nodes, str):
        allowed = g.region(nodes)
    else:
        allowed = frozenset(nodes)
    energy = None
    if capacity is not None:
        recharge = None
        if rate is not None:
            if at is None:
                at_nodes: frozenset[str] = frozenset()
                region = None
            elif isinstance(at, str):
                at_nodes, region = g.region(at), at
            else:
                at_nodes, region = frozenset(at), None
            recharge = Recharge(rate, at_nodes, region, tuple(with_))
        energy = Energy(
            capacity,
            capacity if initial is None else initial,
            move_cost,
            wait_cost,
            recharge,
        )
    return Agent(name, kind, start, allowed, energy)


def sync_rule(g: Graph, specs: Sequence[str]) -> tuple[SyncClause, ...]:
    """``["at:depot", "with:G"]`` → the disjunction of those clauses."""
    out: list[SyncClause] = []
    for spec in specs:
        what, _, arg = spec.partition(":")
        if what == "at":
            out.append(AtRegion(arg, g.region(arg)))
        elif what == "with":
            out.append(WithAgent(arg))
        else:  # pragma: no cover - test typo
            raise ValueError(spec)
    return tuple(out)


def site(site_id: str, *nodes: str, kinds: Iterable[str] | None = None) -> TaskSite:
    return TaskSite(site_id, frozenset(nodes), None if kinds is None else frozenset(kinds))


def update(step: int, add: Sequence[TaskSite] = (), remove: Sequence[str] = ()) -> TaskUpdate:
    return TaskUpdate(step, tuple(add), tuple(remove))


def envelope(
    agents: Sequence[str],
    first: int,
    last: int,
    *,
    radius: int = 1,
    energy_loss: int = 0,
    max_events: int = 1,
) -> Envelope:
    return Envelope(tuple(agents), first, last, radius, energy_loss, max_events)


def event(step: int, agent: str, to: str | None = None, energy_loss: int = 0) -> DisturbanceEvent:
    return DisturbanceEvent(step, agent, to, energy_loss)


def make_mission(
    g: Graph,
    agents: Sequence[Agent],
    horizon: int,
    *,
    sync: Mapping[str, Sequence[str]] | None = None,
    tasks: Sequence[TaskSite] = (),
    updates: Sequence[TaskUpdate] = (),
    replan_every: int = 1,
    algorithm: str = "alg3",
    envelope: Envelope | None = None,
    schedule: Sequence[DisturbanceEvent] = (),
    name: str = "test",
) -> Mission:
    """A mission; ``sync`` maps an agent to specs as in :func:`sync_rule`."""
    rules = {a: sync_rule(g, specs) for a, specs in (sync or {}).items()}
    return Mission(
        name=name,
        horizon=horizon,
        graph=g,
        agents=tuple(agents),
        sync=rules,
        tasks=tuple(tasks),
        task_updates=tuple(updates),
        planner=PlannerConfig(algorithm=algorithm, replan_every=replan_every),  # type: ignore[arg-type]
        envelope=envelope,
        schedule=tuple(schedule),
    )


def joint_plan(
    mission: Mission, start: int, per_agent: Mapping[str, Sequence[StateSpec]]
) -> JointPlan:
    """A joint plan from explicit states (written out by hand; not checked here)."""
    names = mission.agent_names
    plans = tuple(AgentPlan(start, tuple(as_state(s) for s in per_agent[a])) for a in names)
    return JointPlan(start, names, plans)


def follow_nodes(
    mission: Mission,
    start: int,
    state: JointState,
    per_agent: Mapping[str, Sequence[str]],
) -> JointPlan:
    """The joint plan that walks the given node sequences (first node = current node) from
    ``state`` at step ``start``, energies as the coupled system computes them."""
    names = mission.agent_names
    length = len(per_agent[names[0]])
    states = [state]
    for j in range(1, length):
        nodes = tuple(per_agent[a][j] for a in names)
        nxt = joint_successor(mission, states[-1], nodes)
        if nxt is None:
            raise ValueError(f"no joint transition to {nodes} at step {start + j}")
        states.append(nxt)
    return JointPlan.from_states(start, names, states)
