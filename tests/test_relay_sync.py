"""Relay clauses: ``{relay: {within: X} | {within_hops: N}, ground: REGION, max_relays: K}``
(docs/scenario-format.md, docs/semantics.md "Relays").

- the format: every bad form is located, and the shipped JSON Schema accepts and refuses the
  same shapes as ``syncguard validate``;
- the executor's sync test against a connectivity check written here (Floyd–Warshall over the
  agents) on the distances by hand of tests/support/sync_format.py (exact distances with
  fractions, breadth-first search over the edge list);
- the planner (both back ends) against the exhaustive planner of ``tests/bruteforce_planner.py``
  on tiny missions with relays;
- ``validate``, ``plan`` and ``verify`` on a tiny scenario with verdicts justified by hand.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import random
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bruteforce_planner import Joint, brute_force, to_joint
from support.sync_format import (
    SCHEMA,
    ClauseFormat,
    assert_all_validate,
    assert_backends_agree,
    assert_in_sync_by_hand,
    assert_psi_by_hand,
    check_against_brute_force,
    exact_within,
    hand_in_sync,
    hops_between,
    initial_problem,
    verify_u_sync_and_replay,
)
from syncguard.cli.main import run as cli_run
from syncguard.model import (
    Agent,
    AgentState,
    AtRegion,
    Energy,
    Graph,
    InRange,
    Mission,
    ModelError,
    PlannerConfig,
    SyncClause,
    TaskSite,
)
from syncguard.model.constraints import PlanningProblem, SyncRequirement
from syncguard.model.sync import Relay
from syncguard.planner import Infeasible, Solution, solve
from syncguard.planner.cache import free_tail_agents
from syncguard.planner.explain import explanation
from syncguard.planner.store import problem_text
from syncguard.scenario import scenario_json_schema
from syncguard.views.scenario_map import scenario_dot
from syncguard.views.viewer import map_data
from test_planner_bruteforce import SEEDS, SETTINGS, random_problem

DATA = Path(__file__).parent / "data" / "relay"

INF = 10**9


# -- connectivity by hand ----------------------------------------------------------------------


def _linked(mission: Mission, clause: Relay, u: str, v: str) -> bool:
    g = mission.graph
    if clause.metres is not None:
        return exact_within(g.coords[u], g.coords[v], clause.metres)
    assert clause.hops is not None
    d = hops_between(g.nodes, g.edges, u, v)
    return 0 <= d <= clause.hops


def hand_relayed(mission: Mission, agent: str, joint: Joint, clause: Relay) -> bool:
    """The relay clause by Floyd–Warshall over the agents (no model code): the least number of
    links from ``agent`` to each other agent, then a grounded agent within ``max_relays + 1``
    links (any number without a limit)."""
    names = [a.name for a in mission.agents]
    n = len(names)
    nodes = [joint[k][0] for k in range(n)]
    dist = [[0 if a == b else INF for b in range(n)] for a in range(n)]
    for a in range(n):
        for b in range(n):
            if a != b and _linked(mission, clause, nodes[a], nodes[b]):
                dist[a][b] = 1
    for m in range(n):
        for a in range(n):
            for b in range(n):
                if dist[a][m] + dist[m][b] < dist[a][b]:
                    dist[a][b] = dist[a][m] + dist[m][b]
    i = names.index(agent)
    limit = INF - 1 if clause.max_relays is None else clause.max_relays + 1
    for j in range(n):
        grounded = not mission.sync.get(names[j]) or (
            clause.ground is not None
            and any(_linked(mission, clause, nodes[j], v) for v in clause.ground)
        )
        if grounded and dist[i][j] <= limit:
            return True
    return False


def hand_sync(mission: Mission, agent: str, joint: Joint) -> bool:
    """``X^agent_sync`` by hand: relays here, the other clauses by support.sync_format's hand
    check."""
    rule = mission.sync.get(agent, ())
    if not rule:
        return True
    for clause in rule:
        if isinstance(clause, Relay):
            if hand_relayed(mission, agent, joint, clause):
                return True
        else:
            one = SimpleNamespace(
                agents=mission.agents, graph=mission.graph, sync={agent: (clause,)}
            )
            if hand_in_sync(one, agent, joint):  # type: ignore[arg-type]
                return True
    return False


# -- random tiny missions with relays ----------------------------------------------------------

METRES = (0.0, 0.5, 1.0, math.sqrt(2), 1.5, 2.0, 2.5)


def _random_relay(rng: random.Random, regions: dict[str, frozenset[str]]) -> Relay:
    ground = rng.choice([None, None, *sorted(regions)])
    metres = rng.choice(METRES) if rng.random() < 0.5 else None
    return Relay(
        metres=metres,
        hops=None if metres is not None else rng.choice([0, 1, 1, 2]),
        ground_name=ground,
        ground=None if ground is None else regions[ground],
        max_relays=rng.choice([None, None, 0, 1, 2]),
    )


def with_relays(problem: PlanningProblem, seed: int) -> PlanningProblem:
    """``problem`` (of :func:`test_planner_bruteforce.random_problem`) with coordinates on
    every node, sync rules that mostly have relays, and a new Ψ."""
    rng = random.Random(seed ^ 0x3C3C3C3C)
    m = problem.mission
    g = m.graph
    coords = dict(g.coords)
    if not coords:
        coords = {v: (rng.randint(0, 6) / 2, rng.randint(0, 6) / 2) for v in g.nodes}
    graph = Graph(g.nodes, g.edges, coords, g.regions)
    names = m.agent_names
    sync: dict[str, tuple[SyncClause, ...]] = {}
    for name in names:
        others = [o for o in names if o != name]
        if rng.random() < 0.3:
            if name in m.sync:
                sync[name] = m.sync[name]
            continue
        clauses: list[SyncClause] = [_random_relay(rng, dict(g.regions))]
        if rng.random() < 0.15:
            clauses.append(_random_relay(rng, dict(g.regions)))
        if rng.random() < 0.2:
            clauses.append(AtRegion("R", g.regions["R"]))
        if others and rng.random() < 0.15:
            clauses.append(InRange(rng.choice(others), hops=1))
        rng.shuffle(clauses)
        sync[name] = tuple(clauses)
    mission = Mission("random-relay", m.horizon, graph, m.agents, sync, m.tasks, planner=m.planner)
    ruled = [n for n in names if n in sync]
    psi = []
    for _ in range(rng.choice([1, 1, 2, 3]) if ruled else 0):
        psi.append(SyncRequirement(rng.choice(ruled), rng.randint(problem.step, m.horizon)))
    return dataclasses.replace(problem, mission=mission, sync=tuple(psi))


def relay_problem(seed: int, objective: str = "makespan") -> PlanningProblem:
    return with_relays(random_problem(seed, objective), seed)


def chain_problem(seed: int, objective: str = "makespan") -> PlanningProblem:
    """A tiny mission where relay chains matter: a line of 4–6 nodes (x = 0, 1, ...; sometimes
    a chord), a base on n0 with no rule (or a ground region {n0} instead), two or three agents
    relayed within 1 m / 1 hop / 1.5 m, sites towards the far end, Ψ at random steps."""
    rng = random.Random(seed)
    n = rng.randint(4, 6)
    nodes = tuple(f"n{k}" for k in range(n))
    edges = list(itertools.pairwise(nodes))
    if rng.random() < 0.3:
        a, b = sorted(rng.sample(range(n), 2))
        if b > a + 1:
            edges.append((nodes[a], nodes[b]))
    coords = {v: (float(k), 0.0) for k, v in enumerate(nodes)}
    regions = {"G": frozenset({"n0"}), "R": frozenset({nodes[-1]})}
    g = Graph(nodes, tuple(edges), coords, regions)
    n_agents = rng.choice([2, 3, 3, 4, 4])
    horizon = rng.randint(2, 4) if n_agents < 4 else rng.randint(2, 3)
    base = rng.random() < 0.6
    agents = []
    if base:
        agents.append(Agent("B", "base", "n0", frozenset({"n0"})))
    for k in range(n_agents - len(agents)):
        # mostly confined to a stretch of the line (so that it cannot come near the base)
        lo = rng.randrange(n)
        hi = min(n, lo + rng.randint(1, 3)) if rng.random() < 0.7 else n
        lo = lo if hi < n or rng.random() < 0.7 else 0
        own = nodes[lo:hi]
        start = rng.choice(own)
        energy = None
        if rng.random() < 0.3:
            energy = Energy(capacity=3, initial=rng.randint(1, 3), move_cost=1, wait_cost=0)
        agents.append(Agent(f"A{k}", "uav", start, frozenset(own), energy))
    sync: dict[str, tuple[SyncClause, ...]] = {}
    for agent in agents:
        if agent.name == "B":
            continue
        metres = rng.choice([1.0, 1.0, 1.5, None])
        ground = rng.random() < (0.3 if base else 1.0)
        relay = Relay(
            metres=metres,
            hops=1 if metres is None else None,
            ground_name="G" if ground else None,
            ground=regions["G"] if ground else None,
            max_relays=rng.choice([None, None, None, 0, 1, 2]),
        )
        sync[agent.name] = (relay,) if rng.random() < 0.85 else (relay, AtRegion("R", regions["R"]))
    sites = tuple(
        TaskSite(f"s{k}", frozenset({rng.choice(sorted(agents[-1].nodes))}), None)
        for k in range(rng.choice([0, 1, 1]))
    )
    mission = Mission(
        "chain",
        horizon,
        g,
        tuple(agents),
        sync,
        sites,
        planner=PlannerConfig(objective=objective),  # type: ignore[arg-type]
    )
    ruled = sorted(sync)
    psi = tuple(
        SyncRequirement(rng.choice(ruled), rng.randint(0, horizon))
        for _ in range(rng.choice([1, 1, 2]))
    )
    return PlanningProblem(
        mission,
        0,
        mission.initial_state(),
        sites,
        (),
        psi,
        objective=objective,  # type: ignore[arg-type]
    )


def _direct(problem: PlanningProblem) -> PlanningProblem:
    """``problem`` with every relay limited to 0 relays (a direct link only)."""
    m = problem.mission
    sync = {
        name: tuple(
            dataclasses.replace(c, max_relays=0) if isinstance(c, Relay) else c for c in rule
        )
        for name, rule in m.sync.items()
    }
    return dataclasses.replace(problem, mission=dataclasses.replace(m, sync=sync))


# -- the model ---------------------------------------------------------------------------------


def test_relay_needs_exactly_one_range() -> None:
    with pytest.raises(ModelError, match="exactly one"):
        Relay()
    with pytest.raises(ModelError, match="exactly one"):
        Relay(metres=1.0, hops=1)
    with pytest.raises(ModelError, match="finite"):
        Relay(metres=math.nan)
    with pytest.raises(ModelError, match=">= 0"):
        Relay(hops=-1)
    with pytest.raises(ModelError, match="max_relays"):
        Relay(hops=1, max_relays=-1)
    with pytest.raises(ModelError, match="both"):
        Relay(hops=1, ground_name="base")
    assert Relay(metres=2.0).describe() == "relayed within 2 m"
    assert (
        Relay(hops=1, ground_name="base", ground=frozenset({"a"}), max_relays=1).describe()
        == "relayed within 1 hop (ground base, at most 1 relay)"
    )
    assert Relay(metres=2.5, max_relays=3).describe() == "relayed within 2.5 m (at most 3 relays)"


def test_layers() -> None:
    assert Relay(hops=1).layers(5) == 4
    assert Relay(hops=1, max_relays=0).layers(5) == 1
    assert Relay(hops=1, max_relays=2).layers(5) == 3
    assert Relay(hops=1, max_relays=9).layers(5) == 4
    assert Relay(hops=1).layers(1) == 0


CHAIN = ("n0", "n1", "n2", "n3", "n4", "n5", "n6")
CHAIN_EDGES = tuple(itertools.pairwise(CHAIN))


def _chain(sync: dict[str, tuple[SyncClause, ...]], n_agents: int = 4) -> Mission:
    coords = {v: (float(i), 0.0) for i, v in enumerate(CHAIN)}
    g = Graph(CHAIN, CHAIN_EDGES, coords, {"base": frozenset({"n0"}), "far": frozenset({"n6"})})
    agents = tuple(Agent(f"A{k}", "uav", "n0", frozenset(CHAIN)) for k in range(n_agents))
    return Mission("chain", 3, g, agents, sync)


def _at(*nodes: str) -> tuple[AgentState, ...]:
    return tuple(AgentState(v) for v in nodes)


def test_chain_of_relays() -> None:
    # A0 has no rule (grounded); A1..A3 are relayed within 1 m. A3 on n3, A2 on n2, A1 on n1,
    # A0 on n0: A3 needs 2 relays (A2, A1).
    relay = Relay(metres=1.0)
    rules: dict[str, tuple[SyncClause, ...]] = {f"A{k}": (relay,) for k in (1, 2, 3)}
    m = _chain(rules)
    joint = _at("n0", "n1", "n2", "n3")
    assert all(m.in_sync(f"A{k}", joint) for k in range(4))
    for most, expected in ((0, False), (1, False), (2, True), (3, True)):
        limited = dataclasses.replace(relay, max_relays=most)
        m2 = _chain({**rules, "A3": (limited,)})
        assert m2.in_sync("A3", joint) == expected, most
    # a gap breaks the chain, whatever relays are allowed
    gap = _at("n0", "n1", "n3", "n4")
    assert m.in_sync("A1", gap) and not m.in_sync("A2", gap) and not m.in_sync("A3", gap)
    # the relays' own sync status does not matter: A1 relays although A1's rule is only at: far
    m3 = _chain({**rules, "A1": (AtRegion("far", frozenset({"n6"})),)})
    assert not m3.in_sync("A1", joint)
    assert m3.in_sync("A3", joint)


def test_ground_region() -> None:
    # every agent has a rule, so only the ground region grounds
    relay = Relay(hops=1, ground_name="base", ground=frozenset({"n0"}))
    rules: dict[str, tuple[SyncClause, ...]] = {f"A{k}": (relay,) for k in range(3)}
    m = _chain(rules, 3)
    assert m.in_sync("A0", _at("n1", "n5", "n6"))  # 1 hop from n0: grounded itself
    assert not m.in_sync("A0", _at("n2", "n5", "n6"))
    assert m.in_sync("A0", _at("n3", "n2", "n1"))  # A0 - A1 - A2, grounded
    no_ground = Relay(hops=1)
    m2 = _chain({f"A{k}": (no_ground,) for k in range(3)}, 3)
    assert not m2.in_sync("A0", _at("n0", "n0", "n0"))  # nobody grounded, no ground


def test_mission_refuses_metres_without_coordinates() -> None:
    g = Graph(("a", "b"), (("a", "b"),))
    agents = (Agent("A", "uav", "a", frozenset({"a", "b"})),)
    with pytest.raises(ModelError, match="needs coordinates"):
        Mission("m", 1, g, agents, {"A": (Relay(metres=1.0),)})
    with pytest.raises(ModelError, match="unknown nodes"):
        Mission(
            "m", 1, g, agents, {"A": (Relay(hops=1, ground_name="x", ground=frozenset({"z"})),)}
        )
    Mission("m", 1, g, agents, {"A": (Relay(hops=1),)})


def _random_connectivity_mission(seed: int) -> Mission:
    rng = random.Random(seed)
    n_nodes = rng.randint(1, 7)
    nodes = tuple(f"v{k}" for k in range(n_nodes))
    edges = tuple(
        (a, b) for x, a in enumerate(nodes) for b in nodes[x + 1 :] if rng.random() < 0.35
    )
    coords = {v: (rng.randint(0, 8) / 2, rng.randint(0, 8) / 2) for v in nodes}
    regions = {"G": frozenset(rng.sample(nodes, rng.randint(1, n_nodes)))}
    g = Graph(nodes, edges, coords, regions)
    agents = tuple(
        Agent(f"A{k}", "uav", rng.choice(nodes), frozenset(nodes)) for k in range(rng.randint(1, 6))
    )
    sync: dict[str, tuple[SyncClause, ...]] = {}
    for a in agents:
        if rng.random() < 0.7:
            sync[a.name] = (_random_relay(rng, regions),)
    return Mission("conn", 1, g, agents, sync)


@settings(SETTINGS, max_examples=400)
@given(SEEDS, st.randoms(use_true_random=False))
def test_in_sync_agrees_with_floyd_warshall(seed: int, rng: random.Random) -> None:
    assert_in_sync_by_hand(_random_connectivity_mission(seed), rng, hand_sync)


def test_random_connectivity_missions_are_not_trivial() -> None:
    # the property test above sees both verdicts, and chains of more than one link
    outcomes = set()
    chains = 0
    rng = random.Random(7)
    for seed in range(150):
        m = _random_connectivity_mission(seed)
        for _ in range(10):
            joint = tuple(AgentState(rng.choice(m.graph.nodes)) for _ in m.agents)
            for name, rule in m.sync.items():
                relay = rule[0]
                assert isinstance(relay, Relay)
                got = m.in_sync(name, joint)
                outcomes.add(got)
                direct = dataclasses.replace(relay, max_relays=0)
                if got and not hand_relayed(m, name, to_joint(joint), direct):
                    chains += 1
    assert outcomes == {True, False}
    assert chains >= 10


# -- the planner against the exhaustive search -------------------------------------------------


def _against_brute_force(problem: PlanningProblem, backend: str) -> None:
    result = check_against_brute_force(problem, backend)
    if isinstance(result, Infeasible):
        explanation(problem, result.conflict)  # explaining a relay conflict does not fail
    else:
        assert_psi_by_hand(problem, result, hand_sync)  # Ψ by hand too


@settings(SETTINGS, max_examples=500)
@given(SEEDS)
def test_makespan_with_relays_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(relay_problem(seed, "makespan"), "z3")


@settings(SETTINGS, max_examples=200)
@given(SEEDS)
def test_energy_with_relays_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(relay_problem(seed, "energy"), "z3")


@settings(SETTINGS, max_examples=400)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_chains_agree_with_brute_force(seed: int, objective: str) -> None:
    _against_brute_force(chain_problem(seed, objective), "z3")


@settings(SETTINGS, max_examples=200)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_cadical_chains_agree_with_brute_force(seed: int, objective: str) -> None:
    problem = chain_problem(seed, objective)
    _against_brute_force(problem, "cadical")
    assert_backends_agree(problem)


@settings(SETTINGS, max_examples=200)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_cadical_with_relays_agrees_with_brute_force(seed: int, objective: str) -> None:
    problem = relay_problem(seed, objective)
    _against_brute_force(problem, "cadical")
    assert_backends_agree(problem)


def test_chain_problems_are_decided_by_relays() -> None:
    # the chain problems are not all trivial: some are infeasible, and in some the relays
    # (chains of two links or more) change the answer of the brute force: feasibility or
    # optimal makespan differ from the same problem with direct links only
    infeasible = 0
    decided = 0
    for seed in range(150):
        problem = chain_problem(seed)
        result = brute_force(problem)
        direct = brute_force(_direct(problem))
        infeasible += not result.feasible
        decided += (result.feasible, result.makespan) != (direct.feasible, direct.makespan)
    assert infeasible >= 5
    assert decided >= 5


# -- a hand-made mission: the planner, the explanation, the cache, the key, the views ---------


def _station(relay: Relay, horizon: int = 4) -> Mission:
    """Line n0..n6 at x = 0..6; base B fixed on n0 (no rule: grounded); relay R fixed on n2,
    in sync within 2 m of B; U (free, from n3) relayed; a uav site on n6."""
    coords = {v: (float(i), 0.0) for i, v in enumerate(CHAIN)}
    g = Graph(CHAIN, CHAIN_EDGES, coords, {"base": frozenset({"n0"}), "mid": frozenset({"n2"})})
    agents = (
        Agent("B", "base", "n0", frozenset({"n0"})),
        Agent("R", "uav", "n2", frozenset({"n2"})),
        Agent("U", "uav", "n3", frozenset(CHAIN)),
    )
    sites = (TaskSite("east", frozenset({"n6"}), frozenset({"uav"})),)
    sync: dict[str, tuple[SyncClause, ...]] = {
        "R": (InRange("B", metres=2.0),),
        "U": (relay,),
    }
    return Mission("station", horizon, g, agents, sync, sites)


def test_relay_requirement_shapes_the_plan() -> None:
    # U must be on n6 by the end; in sync within 2 m of R (n2) on n0..n4 (4 m from B: only
    # through R). Ψ at step 1 is met by n3 n4 n5 n6 (makespan 3, U on n4 at 1); Ψ at step 2
    # forces U to stay within n4 at step 2, so n6 comes at step 4 (makespan 4); with no
    # relay allowed (max_relays: 0) U is in sync on n0..n2 only: Ψ at 1 is infeasible.
    m = _station(Relay(metres=2.0))
    p1 = PlanningProblem(m, 0, m.initial_state(), m.tasks, (), (SyncRequirement("U", 1),))
    r1 = solve(p1)
    assert isinstance(r1, Solution) and r1.value == 3
    assert r1.plan.project("U").at(1).node == "n4"
    p2 = dataclasses.replace(p1, sync=(SyncRequirement("U", 2),))
    r2 = solve(p2)
    assert isinstance(r2, Solution) and r2.value == 4
    direct = dataclasses.replace(p1, mission=_station(Relay(metres=2.0, max_relays=0)))
    r3 = solve(direct)
    assert isinstance(r3, Infeasible)
    assert set(r3.conflict) == {"site east", "sync of U at step 1"}
    for p in (p1, p2, direct):
        assert brute_force(p).feasible == (p is not direct)
    # Ψ at step 0 (U on n3: 1 m from R, 3 m from B): met through R, not directly
    at0 = dataclasses.replace(p1, sync=(SyncRequirement("U", 0),))
    assert isinstance(solve(at0), Solution)
    at0_direct = dataclasses.replace(direct, sync=(SyncRequirement("U", 0),))
    r4 = solve(at0_direct)
    assert isinstance(r4, Infeasible)
    text = explanation(at0_direct, r4.conflict)
    assert (
        "U at n3 cannot be relayed within 2 m (at most 0 relays) to a grounded agent by step 0"
        in text
    ), text


def test_free_tails_see_relays() -> None:
    m = _station(Relay(metres=2.0))
    assert free_tail_agents(m) == frozenset()
    plain = dataclasses.replace(m, sync={"R": m.sync["R"]})
    assert "U" in free_tail_agents(plain)  # U has no rule, nothing reads U
    covered = dataclasses.replace(
        m, sync={**m.sync, "U": (Relay(metres=2.0), AtRegion("all", frozenset(CHAIN)))}
    )
    # U's relay is covered by its at: clause: it reads nobody, so B and R are free again
    only_u = dataclasses.replace(covered, sync={"U": covered.sync["U"]})
    assert free_tail_agents(only_u) == {"B", "R"}
    assert free_tail_agents(dataclasses.replace(m, sync={"U": m.sync["U"]})) == frozenset()


def test_planner_store_key_reads_coordinates_of_metre_relays() -> None:
    a = dataclasses.replace(_station(Relay(metres=2.0)), sync={"U": (Relay(metres=2.0),)})
    moved = Graph(CHAIN, CHAIN_EDGES, {v: (2.0 * i, 0.0) for i, v in enumerate(CHAIN)})
    moved = dataclasses.replace(moved, regions=a.graph.regions)
    b = dataclasses.replace(a, graph=moved)
    assert problem_text(initial_problem(a)) != problem_text(initial_problem(b))
    h = dataclasses.replace(a, sync={"U": (Relay(hops=1),)})
    hb = dataclasses.replace(h, graph=moved)
    ph = initial_problem(h)
    assert problem_text(ph) == problem_text(initial_problem(hb))
    # the relay's fields are in the key
    k1 = dataclasses.replace(h, sync={"U": (Relay(hops=1, max_relays=1),)})
    assert problem_text(ph) != problem_text(initial_problem(k1))


def test_views_describe_the_relay() -> None:
    relay = Relay(hops=2, ground_name="base", ground=frozenset({"n0"}), max_relays=1)
    m = _station(relay)
    sync = map_data(m, [])["sync"]
    assert sync["U"] == {
        "nodes": [],
        "regions": [],
        "with": [],
        "relay": [
            {
                "metres": None,
                "hops": 2,
                "ground": "base",
                "max_relays": 1,
                "text": "relayed within 2 hops (ground base, at most 1 relay)",
            }
        ],
    }
    dot, _ = scenario_dot(m)
    assert "in sync through relays: U relayed within 2 hops (ground base, at most 1 relay)" in dot


# -- the format ------------------------------------------------------------------------------

FORMAT = ClauseFormat("relay")
BASE_NODES = frozenset({"n0"})

GOOD = {
    "{relay: {within: 2}}": Relay(metres=2.0),
    "{relay: {within: 0}}": Relay(metres=0.0),
    "{relay: {within: 1.5}, ground: base}": Relay(
        metres=1.5, ground_name="base", ground=BASE_NODES
    ),
    "{relay: {within: 2000000000}}": Relay(metres=2e9),
    "{relay: {within_hops: 0}}": Relay(hops=0),
    "{relay: {within_hops: 250000}, max_relays: 0}": Relay(hops=250000, max_relays=0),
    "{relay: {within_hops: 1}, ground: base, max_relays: 10000}": Relay(
        hops=1, ground_name="base", ground=BASE_NODES, max_relays=10000
    ),
    "{max_relays: 2, relay: {within_hops: 1}}": Relay(hops=1, max_relays=2),
    "{relay: {within: 1}, ground: null}": Relay(metres=1.0),
}


@pytest.mark.parametrize("clause", list(GOOD))
def test_good_relay_clauses_load(clause: str) -> None:
    mission = FORMAT.load(clause).mission
    assert mission.sync["uav1"] == (GOOD[clause],)


def test_relays_mix_with_other_clauses() -> None:
    text = FORMAT.base.replace(
        "uav1: [CLAUSE]",
        "uav1: [{at: base}, {relay: {within: 1}}, {within_hops: 2, of: ground}]",
    )
    rule = FORMAT.parse(text).mission.sync["uav1"]
    assert rule == (
        AtRegion("base", frozenset({"n0"})),
        Relay(metres=1.0),
        InRange("ground", hops=2),
    )


# (clause, column of the problem, field, message fragment); the clause starts at column 10
BAD = [
    (
        "{relay: {within: 1, within_hops: 1}}",
        18,
        "sync.uav1[0].relay",
        "a relay has one of within (metres) or within_hops, not both",
    ),
    ("{relay: {}}", 18, "sync.uav1[0].relay", "a relay needs within: X (metres) or within_hops"),
    ("{relay: 2}", 18, "sync.uav1[0].relay", "must be a mapping"),
    ("{relay: {within: -1}}", 27, "sync.uav1[0].relay.within", "must be >= 0, not -1"),
    (
        "{relay: {within: .inf}}",
        27,
        "sync.uav1[0].relay.within",
        "must be a finite number, not .inf",
    ),
    (
        "{relay: {within: 2000000001}}",
        27,
        "sync.uav1[0].relay.within",
        "must be <= 2000000000, not 2000000001",
    ),
    ("{relay: {within: '1'}}", 27, "sync.uav1[0].relay.within", "must be a number"),
    ("{relay: {within_hops: 1.5}}", 32, "sync.uav1[0].relay.within_hops", "must be an integer"),
    ("{relay: {within_hops: -1}}", 32, "sync.uav1[0].relay.within_hops", "must be >= 0"),
    (
        "{relay: {within_hops: 250001}}",
        32,
        "sync.uav1[0].relay.within_hops",
        "must be <= 250000, not 250001",
    ),
    ("{relay: {within: 1, of: ground}}", 30, "sync.uav1[0].relay.of", "unknown key 'of'"),
    (
        "{relay: {within: 1}, ground: bsae}",
        39,
        "sync.uav1[0].ground",
        "unknown region 'bsae' (did you mean 'base'?)",
    ),
    ("{relay: {within: 1}, ground: 3}", 39, "sync.uav1[0].ground", "must be a string"),
    ("{relay: {within: 1}, max_relays: -1}", 43, "sync.uav1[0].max_relays", "must be >= 0"),
    (
        "{relay: {within: 1}, max_relays: 10001}",
        43,
        "sync.uav1[0].max_relays",
        "must be <= 10000, not 10001",
    ),
    ("{relay: {within: 1}, max_relays: 1.5}", 43, "sync.uav1[0].max_relays", "must be an integer"),
    ("{relay: {within: 1}, max_relays: true}", 43, "sync.uav1[0].max_relays", "must be an integer"),
    (
        "{relay: {within: 1}, at: base}",
        10,
        "sync.uav1[0]",
        "a clause has exactly one of at, with, a range link or a relay, not relay and at",
    ),
    (
        "{relay: {within: 1}, within: 1, of: ground}",
        10,
        "sync.uav1[0]",
        "not relay and within (write two clauses)",
    ),
    ("{ground: base}", 10, "sync.uav1[0]", "ground: belongs to a relay: add relay: {within: X}"),
    ("{max_relays: 1}", 10, "sync.uav1[0]", "max_relays: belongs to a relay"),
    (
        "{at: base, ground: base}",
        29,
        "sync.uav1[0].ground",
        "belongs to a relay clause; at, with and range links take none",
    ),
    (
        "{within: 1, of: ground, max_relays: 1}",
        46,
        "sync.uav1[0].max_relays",
        "belongs to a relay clause",
    ),
    ("{relay: {within: 1}, by: 2}", 31, "sync.uav1[0].by", "unknown key 'by'"),
    ("{relay: null}", 10, "sync.uav1[0]", "or relay: {within: X}"),
]


@pytest.mark.parametrize(("clause", "column", "field", "fragment"), BAD, ids=[b[0] for b in BAD])
def test_bad_relay_clause_is_located(clause: str, column: int, field: str, fragment: str) -> None:
    FORMAT.assert_located(clause, column, field, fragment)


def test_bad_relay_clause_through_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    FORMAT.assert_validate_refuses(
        tmp_path,
        capsys,
        "{relay: {within: 1}, ground: bsae}",
        "13:39: sync.uav1[0].ground: unknown region 'bsae' (did you mean 'base'?)",
    )


# The JSON Schema cannot know names or infinities: it is compared on shapes that parse as JSON
# and name the existing region `base` and agent `ground`.
SHAPES: list[dict[str, Any]] = [
    {"relay": {"within": 2}},
    {"relay": {"within": 0}},
    {"relay": {"within": 1.5}, "ground": "base"},
    {"relay": {"within": 2_000_000_000}},
    {"relay": {"within": 2_000_000_001}},
    {"relay": {"within": -0.5}},
    {"relay": {"within": True}},
    {"relay": {"within": "1"}},
    {"relay": {"within": None}},
    {"relay": {"within_hops": 0}, "max_relays": 0},
    {"relay": {"within_hops": 250_000}, "max_relays": 10_000},
    {"relay": {"within_hops": 1}, "max_relays": 10_001},
    {"relay": {"within_hops": 1}, "max_relays": -1},
    {"relay": {"within_hops": 1}, "max_relays": 1.5},
    {"relay": {"within_hops": 1}, "max_relays": False},
    {"relay": {"within_hops": 1}, "max_relays": None, "ground": None},
    {"relay": {"within_hops": 250_001}},
    {"relay": {"within_hops": 1.5}},
    {"relay": {"within_hops": None, "within": 1}},
    {"relay": {"within": 1, "within_hops": 1}},
    {"relay": {}},
    {"relay": None},
    {"relay": 2},
    {"relay": [1]},
    {"relay": {"within": 1, "of": "ground"}},
    {"relay": {"within": 1}, "ground": ""},
    {"relay": {"within": 1}, "ground": 3},
    {"relay": {"within": 1}, "at": "base"},
    {"relay": {"within": 1}, "with": "ground"},
    {"relay": {"within": 1}, "of": "ground"},
    {"relay": {"within": 1}, "within": 1, "of": "ground"},
    {"relay": {"within": 1}, "within_hops": None},
    {"ground": "base"},
    {"max_relays": 1},
    {"at": "base", "ground": "base"},
    {"with": "ground", "max_relays": 1},
    {"within": 1, "of": "ground", "ground": "base"},
    {"within": 1, "of": "ground", "max_relays": None},
    {"at": "base", "ground": None},
    {"relay": {"within": 1}, "by": 2},
    {},
]


@pytest.mark.parametrize("clause", SHAPES, ids=[json.dumps(s) for s in SHAPES])
def test_json_schema_agrees_with_validate(clause: dict[str, Any]) -> None:
    FORMAT.assert_schema_agrees_with_validate(clause)


def test_shipped_schema_is_the_generated_one() -> None:
    assert scenario_json_schema() == SCHEMA


# -- end to end ------------------------------------------------------------------------------


def test_validate_relay_scenarios(capsys: pytest.CaptureFixture[str]) -> None:
    assert_all_validate(DATA, capsys)


def test_verify_line_relay(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """tests/data/relay/line_relay.yaml, by hand.

    Line n0..n6 at x = 0..6, H = 5. Base B fixed on n0, no sync rule: always in sync, so
    grounded. Relay R fixed on n2, in sync within 2 m of B (always: it is 2 m from n0). UAV U
    starts on n3 and is in sync by a relay within 2 m, at most 1 relay: directly (B within
    2 m: n0..n2) or through R (R within 2 m of B, U within 2 m of R: n0..n4). The site is n6,
    3 hops from n3: τ^0 is n3 n4 n5 n6 n6 n6 (makespan 3); U's sync steps are 0 (n3, 1 m from
    R, 3 m from B: through R) and 1 (n4, 2 m from R, 4 m from B: through R); on n5 and n6 U
    is 3 m and more from R.

    - plan and theorem1 hold (the plan exists; undisturbed, U reaches n6 at step 3).
    - sync of U from 0: k* = 1. The envelope (U, steps 1..3, radius 1) may disturb U inside
      [0, k*] only at κ = 1 = k*, never 0-step recoverable, so those runs fail the hypothesis;
      in the others U is on n4 at step 1, relayed by R — holds.
    - the same with assume: none: U pushed at step 1 from n4 to n5 (radius 1) is 3 m from R
      and 5 m from B: not in sync at k* = 1 — violated.
    - With max_relays: 0 (only B itself can sync U) U is on none of n0..n2 in τ^0: no sync step.
    """
    path = DATA / "line_relay.yaml"
    assert cli_run(["plan", str(path)]) == 0
    out = capsys.readouterr().out
    assert "makespan = 3" in out
    assert "U: 0, 1" in out  # the sync steps of τ^0
    u_column = [line.split()[3] for line in out.splitlines()[2:8]]
    assert u_column == ["n3*", "n4*", "n5", "n6", "n6", "n6"]
    replayed = verify_u_sync_and_replay(path, tmp_path, capsys)
    assert "U is not in sync at k* = 1 (it is at n5)" in replayed
    # no relay allowed: U is never in sync on τ^0
    direct = tmp_path / "direct.yaml"
    text = path.read_text("utf-8").replace("max_relays: 1", "max_relays: 0")
    direct.write_text(text, encoding="utf-8")
    assert cli_run(["plan", str(direct)]) == 0
    out = capsys.readouterr().out
    assert "makespan = 3" in out
    assert "U: 0, 1" not in out
    assert "n4*" not in out
