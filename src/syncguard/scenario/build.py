"""Building the model :class:`~syncguard.model.Mission` from a validated scenario document."""

from __future__ import annotations

from typing import Any

from syncguard.model.agents import Agent, Energy, Recharge
from syncguard.model.disturbance import (
    Distribution,
    DisturbanceEvent,
    Envelope,
    RandomKind,
    RandomModel,
)
from syncguard.model.estimation import Question
from syncguard.model.graph import Graph
from syncguard.model.mission import Mission, PlannerConfig
from syncguard.model.properties import PropertySpec
from syncguard.model.sync import AtRegion, InRange, Relay, SyncClause, WithAgent
from syncguard.model.tasks import TaskSite, TaskUpdate
from syncguard.scenario.document import CheckEntry, EstimateEntry, Location
from syncguard.scenario.schema import (
    AgentSpec,
    GraphSpec,
    LossDistributionSpec,
    RadiusDistributionSpec,
    RandomKindSpec,
    ScenarioSpec,
    TaskSpec,
    ThresholdSpec,
)
from syncguard.scenario.yaml_nodes import LocatedDocument


def build_graph(spec: GraphSpec) -> Graph:
    """The model graph of a validated ``graph:`` section.

    Parameters
    ----------
    spec
        The validated section (exactly one of ``grid`` and ``nodes`` given).

    Returns
    -------
    Graph
        Grid nodes are named ``"x,y"`` in row-major order; named nodes keep the file order.
    """
    regions = {name: frozenset(members) for name, members in spec.regions.items()}
    if spec.grid is not None:
        return Graph.grid(spec.grid.width, spec.grid.height, regions)
    nodes = spec.nodes or {}
    coords = {name: (float(xy[0]), float(xy[1])) for name, xy in nodes.items()}
    edges = tuple((edge[0], edge[1]) for edge in spec.edges or ())
    return Graph(tuple(nodes), edges, coords, regions)


def build_agent(name: str, spec: AgentSpec, graph: Graph) -> Agent:
    """The model agent of a validated ``agents.NAME`` entry (defaults applied)."""
    nodes = graph.region(spec.nodes) if spec.nodes is not None else frozenset(graph.nodes)
    energy = None
    if spec.energy is not None:
        e = spec.energy
        recharge = None
        if e.recharge is not None:
            r = e.recharge
            recharge = Recharge(
                rate=r.rate,
                at=graph.region(r.at) if r.at is not None else frozenset(),
                at_region=r.at,
                with_agents=tuple(r.with_ or ()),
            )
        energy = Energy(
            capacity=e.capacity,
            initial=e.capacity if e.initial is None else e.initial,
            move_cost=e.move_cost,
            wait_cost=e.wait_cost,
            recharge=recharge,
        )
    return Agent(name=name, kind=spec.kind, start=spec.start, nodes=nodes, energy=energy)


def _site(spec: TaskSpec) -> TaskSite:
    kinds = frozenset(spec.kinds) if spec.kinds is not None else None
    return TaskSite(spec.id, frozenset(spec.at), kinds, spec.count)


def build_distribution(spec: RadiusDistributionSpec | LossDistributionSpec) -> Distribution:
    """The model distribution of a validated ``radius:`` or ``energy_loss:`` of a random
    disturbance model. The whole-number form ``N`` arrives as ``uniform: [N, N]`` (the same
    distribution) and is built as the fixed one."""
    if spec.weights is not None:
        return Distribution.weighted(spec.weights)
    low, high = spec.uniform if spec.uniform is not None else (0, 0)
    return Distribution.fixed(low) if low == high else Distribution.uniform(low, high)


def build_random_model(spec: dict[str, RandomKindSpec], horizon: int) -> RandomModel:
    """The model of a validated ``disturbances.random:`` section (defaults applied: the window
    ``[1, horizon]``, radius 1, energy loss 0); kinds in file order, probabilities as given."""
    kinds = []
    for kind, entry in spec.items():
        first, last = entry.steps if entry.steps is not None else (1, horizon)
        kinds.append(
            RandomKind(
                kind=kind,
                probability=float(entry.probability),
                first=first,
                last=last,
                radius=build_distribution(entry.radius),
                energy_loss=build_distribution(entry.energy_loss),
            )
        )
    return RandomModel(tuple(kinds))


def build_mission(spec: ScenarioSpec) -> Mission:
    """The model mission of a validated scenario.

    Parameters
    ----------
    spec
        A scenario that passed shape and semantic validation.

    Returns
    -------
    Mission

    Raises
    ------
    syncguard.model.ModelError
        If the model finds an inconsistency the semantic checks missed (the loader turns it
        into a located problem).
    """
    graph = build_graph(spec.graph)
    agents = tuple(build_agent(name, a, graph) for name, a in spec.agents.items())
    sync: dict[str, tuple[SyncClause, ...]] = {}
    for name, clauses in spec.sync.items():
        rule: list[SyncClause] = []
        for clause in clauses:
            if clause.at is not None:
                rule.append(AtRegion(clause.at, graph.region(clause.at)))
            elif clause.with_ is not None:
                rule.append(WithAgent(clause.with_))
            elif clause.of is not None and clause.within is not None:
                rule.append(InRange(clause.of, metres=float(clause.within)))
            elif clause.of is not None and clause.within_hops is not None:
                rule.append(InRange(clause.of, hops=clause.within_hops))
            elif clause.relay is not None:
                r = clause.relay
                rule.append(
                    Relay(
                        metres=None if r.within is None else float(r.within),
                        hops=r.within_hops,
                        ground_name=clause.ground,
                        ground=None if clause.ground is None else graph.region(clause.ground),
                        max_relays=clause.max_relays,
                    )
                )
        sync[name] = tuple(rule)
    updates = tuple(
        TaskUpdate(u.step, tuple(_site(s) for s in u.add), tuple(u.remove))
        for u in spec.task_updates
    )
    p = spec.planner
    planner = PlannerConfig(p.algorithm, p.objective, p.replan_every, p.seed)
    envelope = None
    d = spec.disturbances
    if d.envelope is not None:
        env = d.envelope
        envelope = Envelope(
            tuple(env.agents),
            env.steps[0],
            env.steps[1],
            env.radius,
            env.energy_loss,
            env.max_events,
        )
    schedule = tuple(
        DisturbanceEvent(ev.step, ev.agent, ev.to, ev.energy_loss) for ev in d.schedule
    )
    return Mission(
        name=spec.name,
        horizon=spec.horizon,
        graph=graph,
        agents=agents,
        sync=sync,
        tasks=tuple(_site(s) for s in spec.tasks),
        task_updates=updates,
        planner=planner,
        envelope=envelope,
        schedule=schedule,
        random_model=None if d.random is None else build_random_model(d.random, spec.horizon),
    )


def build_checks(spec: ScenarioSpec, doc: LocatedDocument) -> tuple[CheckEntry, ...]:
    """The ``check:`` entries ``verify`` checks (all but ``property: estimate``) with their
    positions in the file."""
    out = []
    for i, c in enumerate(spec.check):
        if c.property == "estimate" or isinstance(c.expect, ThresholdSpec):
            continue
        line, column = doc.value_position(("check", i))
        out.append(
            CheckEntry(
                PropertySpec(
                    name=c.property,
                    agent=c.agent,
                    from_step=c.from_,
                    assume=c.assume,
                    max_steps=c.max_steps,
                    until_sync=c.until_sync,
                    plans=c.plans,
                ),
                expect=c.expect,
                location=Location(line, column),
            )
        )
    return tuple(out)


def build_estimates(spec: ScenarioSpec, doc: LocatedDocument) -> tuple[EstimateEntry, ...]:
    """The ``property: estimate`` entries as questions, with their positions in the file; a
    field not given takes :class:`~syncguard.model.estimation.Question`'s default."""
    out = []
    for i, c in enumerate(spec.check):
        if c.property != "estimate":
            continue
        given: dict[str, Any] = {
            "runs": c.runs,
            "width": c.width,
            "confidence": c.confidence,
            "method": c.interval,
            "indifference": c.indifference,
            "alpha": c.alpha,
            "beta": c.beta,
            "seed": c.seed,
        }
        if isinstance(c.expect, ThresholdSpec):
            if c.expect.at_most is not None:
                given.update(threshold=c.expect.at_most, direction="at_most")
            else:
                given.update(threshold=c.expect.at_least, direction="at_least")
        question = Question(
            event=c.of or "task",
            agent=c.agent,
            max_steps=c.max_steps,
            **{k: v for k, v in given.items() if v is not None},
        )
        line, column = doc.value_position(("check", i))
        out.append(EstimateEntry(question, i, Location(line, column)))
    return tuple(out)
