"""The verifier against the independent explicit checker (tests/explicit_checker.py) on random
tiny scenarios: ≤ 3 agents, ≤ 7 nodes, H ≤ 5, envelopes with max_events ≤ 2.

Every generated scenario is checked for all six properties (random agent, ``from``,
``assume`` and recoverability bound); the two statuses must be equal and every ``violated``
verdict's trace must replay: 500 scenarios, 3000 property checks.
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from explicit_checker import Spec, System, check_explicit
from syncguard.model import (
    Agent,
    AtRegion,
    Energy,
    Envelope,
    Graph,
    InRange,
    Mission,
    PlannerConfig,
    Recharge,
    Relay,
    SyncClause,
    TaskSite,
    TaskUpdate,
    WithAgent,
)
from syncguard.scenario import Scenario
from syncguard.verifier import PropertySpec, check, replay

NAMES = ("A", "B", "C")


@dataclass(frozen=True)
class Drawn:
    """A generated scenario and the checks to run on it."""

    scenario: Scenario
    specs: tuple[Spec, ...]


def _connected_subset(data: st.DataObject, adjacent: dict[str, set[str]], start: str, size: int):
    reached = [start]
    while len(reached) < size:
        frontier = sorted({u for v in reached for u in adjacent[v]} - set(reached))
        if not frontier:
            break
        reached.append(data.draw(st.sampled_from(frontier)))
    return frozenset(reached)


METRES = (0.0, 1.0, 1.0, 1.5, math.sqrt(2), 2.0, math.sqrt(5), 3.0)
"""Range of metre links and relays drawn with ``range_sync`` (the coordinates are small
integers: a range equal to a distance between two nodes tests the inclusive boundary)."""


def _ranged_clause(
    data: st.DataObject,
    name: str,
    j: int,
    others: list[str],
    regions: dict[str, frozenset[str]],
    node_set: Callable[[int, int], frozenset[str]],
) -> SyncClause:
    """A range link to another agent (metres or hops) or a relay (metres or hops; a ground
    region or none; ``max_relays`` 0, 1 or unbounded)."""
    by_metres = data.draw(st.booleans())
    metres = data.draw(st.sampled_from(METRES)) if by_metres else None
    hops = None if by_metres else data.draw(st.sampled_from((0, 1, 1, 2)))
    if bool(others) and data.draw(st.booleans()):
        return InRange(data.draw(st.sampled_from(others)), metres, hops)
    ground_name = ground = None
    if data.draw(st.integers(0, 2)) > 0:
        ground_name = f"ground_{name}_{j}"
        ground = regions[ground_name] = node_set(1, 2)
    max_relays = data.draw(st.sampled_from((None, 0, 0, 1)))
    return Relay(metres, hops, ground_name, ground, max_relays)


def draw_scenario(
    data: st.DataObject,
    *,
    envelope_prob: bool = True,
    horizons: tuple[int, ...] = (2, 3, 4, 4, 5, 5),
    max_agents: int = 3,
    range_sync: bool = False,
) -> Drawn:
    """A random tiny scenario and its checks; ``horizons`` (sampled) and ``max_agents`` bound
    its size (tests/test_verifier_every_optimal.py draws smaller ones). With ``range_sync``
    every sync rule's first clause (and half of its second) is a range link or a relay
    (:func:`_ranged_clause`) and every node has coordinates; without it the draws are those
    of before range links (the same scenarios for a given seed)."""
    n = data.draw(st.integers(3, 7), label="nodes")
    nodes = tuple(f"n{i}" for i in range(n))
    edges = set()
    for j in range(1, n):
        edges.add((nodes[data.draw(st.integers(0, j - 1))], nodes[j]))
    for _ in range(data.draw(st.integers(0, 2))):
        a, b = data.draw(st.sampled_from(nodes)), data.draw(st.sampled_from(nodes))
        if a != b and (a, b) not in edges and (b, a) not in edges:
            edges.add((a, b))
    adjacent: dict[str, set[str]] = {v: set() for v in nodes}
    for a, b in edges:
        adjacent[a].add(b)
        adjacent[b].add(a)
    horizon = data.draw(st.sampled_from(horizons), label="H")
    if range_sync:  # mostly 3 agents: relays through a third agent
        count = data.draw(
            st.sampled_from([c for c in (1, 2, 3, 3, 3) if c <= max_agents]), label="agents"
        )
    else:
        count = data.draw(st.integers(1, max_agents), label="agents")
    names = NAMES[:count]
    regions: dict[str, frozenset[str]] = {}

    def node_set(lo: int, hi: int) -> frozenset[str]:
        return frozenset(data.draw(st.lists(st.sampled_from(nodes), min_size=lo, max_size=hi)))

    agents = []
    for name in names:
        kind = data.draw(st.sampled_from(("uav", "ugv")))
        start = data.draw(st.sampled_from(nodes))
        allowed = frozenset(nodes)
        if data.draw(st.integers(0, 3)) == 0:
            allowed = _connected_subset(data, adjacent, start, data.draw(st.integers(2, n)))
            regions[f"nodes_{name}"] = allowed
        energy = None
        if data.draw(st.booleans()):
            capacity = data.draw(st.integers(1, 5))
            recharge = None
            if data.draw(st.booleans()):
                at = node_set(0, 2)
                others = [a for a in names if a != name]
                with_ = (
                    tuple(data.draw(st.lists(st.sampled_from(others), max_size=1, unique=True)))
                    if others
                    else ()
                )
                if at:
                    regions[f"charge_{name}"] = at
                recharge = Recharge(
                    data.draw(st.integers(1, 2)), at, f"charge_{name}" if at else None, with_
                )
            energy = Energy(
                capacity,
                data.draw(st.sampled_from((capacity, capacity, max(1, capacity - 1)))),
                1,
                data.draw(st.sampled_from((0, 0, 1))),
                recharge,
            )
        agents.append(Agent(name, kind, start, allowed, energy))
    sync: dict[str, tuple[SyncClause, ...]] = {}
    for name in names:
        if data.draw(st.integers(0, 4)) < 3:
            clauses: list[SyncClause] = []
            for j in range(data.draw(st.integers(1, 2))):
                others = [a for a in names if a != name]
                if range_sync and (j == 0 or data.draw(st.booleans())):
                    clauses.append(_ranged_clause(data, name, j, others, regions, node_set))
                elif others and data.draw(st.booleans()):
                    clauses.append(WithAgent(data.draw(st.sampled_from(others))))
                else:
                    region = f"sync_{name}_{j}"
                    regions[region] = node_set(1, 2)
                    clauses.append(AtRegion(region, regions[region]))
            sync[name] = tuple(clauses)
    coords: dict[str, tuple[float, float]] = {}
    if range_sync:  # every node gets coordinates (metre links need them)
        for v in nodes:
            coords[v] = (float(data.draw(st.integers(0, 3))), float(data.draw(st.integers(0, 2))))
    kinds_choice = st.sampled_from((None, None, None, frozenset({"uav"})))
    starts = {a.start for a in agents}
    away = [v for v in nodes if v not in starts]

    def site_nodes() -> frozenset[str]:
        if away and data.draw(st.integers(0, 5)) > 0:  # mostly not satisfied at step 0
            return frozenset(data.draw(st.lists(st.sampled_from(away), min_size=1, max_size=2)))
        return node_set(1, 2)

    tasks = tuple(
        TaskSite(f"s{j}", site_nodes(), data.draw(kinds_choice))
        for j in range(data.draw(st.integers(1, 3)))
    )
    updates: tuple[TaskUpdate, ...] = ()
    if data.draw(st.integers(0, 3)) == 0:
        step = data.draw(st.integers(1, horizon))
        add = (TaskSite("t0", site_nodes(), None),) if data.draw(st.booleans()) else ()
        remove = (
            (data.draw(st.sampled_from([s.id for s in tasks])),) if data.draw(st.booleans()) else ()
        )
        if add or remove:
            updates = (TaskUpdate(step, add, remove),)
    planner = PlannerConfig(
        data.draw(st.sampled_from(("alg1", "alg3"))),
        data.draw(st.sampled_from(("makespan", "makespan", "makespan", "energy"))),
        data.draw(st.sampled_from((1, 1, 1, 1, 2))),
        0,
    )
    envelope = None
    if data.draw(st.integers(0, 6)) > 0:
        chosen = set(data.draw(st.lists(st.sampled_from(names), min_size=1, max_size=2)))
        env_agents = tuple(a for a in names if a in chosen)
        first = data.draw(st.integers(1, horizon))
        last = data.draw(st.integers(first, min(horizon, first + 2)))
        max_events = data.draw(st.sampled_from((0, 1, 1, 1, 2, 2)))
        if max_events == 2 and (last - first + 1) * len(env_agents) > 4:
            last = first + max(0, 4 // len(env_agents) - 1)
        loss = data.draw(st.integers(0, 1))
        radius = data.draw(st.sampled_from((1, 1, 1, 0))) if loss else 1
        envelope = Envelope(env_agents, first, last, radius, loss, max_events)
    mission = Mission(
        name="generated",
        horizon=horizon,
        graph=Graph(nodes, tuple(sorted(edges)), coords, regions),
        agents=tuple(agents),
        sync=sync,
        tasks=tasks,
        task_updates=updates,
        planner=planner,
        envelope=envelope,
    )
    text = repr(mission)
    scenario = Scenario(mission, (), "<generated>", hashlib.sha256(text.encode()).hexdigest(), text)
    frm = st.one_of(st.just(0), st.integers(0, horizon))
    assume = st.sampled_from((None, "none"))
    if data.draw(st.booleans()):
        rec = Spec("recoverability", max_steps=data.draw(st.integers(0, 3)))
    else:
        rec = Spec("recoverability", until_sync=True)
    if envelope is not None and data.draw(st.integers(0, 3)) == 0:
        who = data.draw(st.sampled_from(envelope.agents))
        rec = Spec(rec.name, who, 0, None, rec.max_steps, rec.until_sync)
    specs = (
        Spec("plan"),
        Spec("theorem1", from_step=data.draw(frm), assume=data.draw(assume)),
        Spec("sync", data.draw(st.sampled_from(names)), data.draw(frm), data.draw(assume)),
        Spec("satisfaction", data.draw(st.sampled_from(names)), data.draw(frm), data.draw(assume)),
        Spec("theorem2", from_step=data.draw(frm), assume=data.draw(assume)),
        rec,
    )
    return Drawn(scenario, specs)


def compare(
    drawn: Drawn, tally: Counter[str] | None = None, systems: dict[str, System] | None = None
) -> list[str]:
    """Disagreements between the verifier and the explicit checker (empty: they agree); also
    asserts every violated verdict's trace replays. ``tally`` (if given) counts the verdicts
    by property and status; ``systems`` (if given, empty) receives the checker's systems."""
    mission = drawn.scenario.mission
    systems = {} if systems is None else systems
    problems = []
    for spec in drawn.specs:
        verdict = check(
            drawn.scenario,
            PropertySpec(
                spec.name, spec.agent, spec.from_step, spec.assume, spec.max_steps, spec.until_sync
            ),
        )
        mine = check_explicit(mission, spec, systems)
        if tally is not None:
            tally[f"{spec.name} {verdict.status}"] += 1
        if verdict.status == "violated":
            assert verdict.trace is not None
            confirmed = replay(verdict.trace, mission)
            assert confirmed.confirmed, confirmed.problems
        if verdict.status != mine.status:
            problems.append(
                f"{spec}: verifier {verdict.status} ({verdict.reason}); explicit {mine.status} "
                f"{dict(mine.kinds)} {mine.reasons} {mine.violating_events}"
            )
    return problems


SETTINGS = settings(
    max_examples=500,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@SETTINGS
@given(st.data())
def test_random_scenarios_agree(data: st.DataObject) -> None:
    drawn = draw_scenario(data)
    assert compare(drawn) == []
