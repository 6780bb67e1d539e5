"""Property tests of the model and the executor against brute force written from docs/design.md
§2–§3.

The brute force here does not use ``syncguard.model.transitions``: adjacency comes from the
graph's edge list and energy from the rules of docs/design.md §2, by hand.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import event as note
from hypothesis import strategies as hs

from support.builders import envelope, make_agent, site
from support.planners import RandomValidPlanner
from syncguard.executor import Executor, run
from syncguard.model import (
    Agent,
    AgentPlan,
    AgentState,
    AtRegion,
    DisturbanceError,
    DisturbanceEvent,
    Graph,
    Mission,
    PlannerConfig,
    WithAgent,
    check_event,
    envelope_events,
    joint_successor,
    least_recovery_steps,
    reach_n,
    recover,
)

# -- hand-written semantics --------------------------------------------------------------------


def adjacency(g: Graph) -> dict[str, set[str]]:
    adj: dict[str, set[str]] = {v: set() for v in g.nodes}
    for a, b in g.edges:
        adj[a].add(b)
        adj[b].add(a)
    return adj


def hand_moves(agent: Agent, adj: dict[str, set[str]], v: str) -> list[str]:
    """docs/design.md §2: v' is v or a neighbour of v inside the agent's nodes."""
    return [u for u in {v} | adj[v] if u in agent.nodes]


def hand_energy(agent: Agent, e: int | None, v: str, u: str, partner: bool = False) -> int | None:
    """Energy after v → u from e; ``None`` if below 0. (Agents without energy: 0.)"""
    if agent.energy is None:
        return 0
    assert e is not None
    en = agent.energy
    rc = en.recharge
    if u != v:
        out = e - en.move_cost
    elif rc is not None and (v in rc.at or partner):
        out = min(en.capacity, e + rc.rate)
    else:
        out = e - en.wait_cost
    return out if out >= 0 else None


def mk(agent: Agent, node: str, e: int | None) -> AgentState:
    return AgentState(node, None if agent.energy is None else e)


def own_paths(agent: Agent, adj: dict[str, set[str]], start: AgentState, n: int) -> Iterator:
    """Every own-system path of n transitions from ``start`` (list of states)."""
    if n == 0:
        yield [start]
        return
    for u in hand_moves(agent, adj, start.node):
        e = hand_energy(agent, start.energy, start.node, u)
        if e is None:
            continue
        for rest in own_paths(agent, adj, mk(agent, u, e), n - 1):
            yield [start, *rest]


def all_states(agent: Agent) -> list[AgentState]:
    if agent.energy is None:
        return [AgentState(v) for v in agent.nodes]
    return [AgentState(v, e) for v in agent.nodes for e in range(agent.energy.capacity + 1)]


def dominates(a: AgentState, b: AgentState) -> bool:
    return a.node == b.node and (a.energy is None or b.energy is None or a.energy >= b.energy)


# -- strategies --------------------------------------------------------------------------------


@hs.composite
def graphs(draw, max_nodes: int = 7) -> Graph:
    n = draw(hs.integers(1, max_nodes))
    names = draw(hs.permutations([f"v{i}" for i in range(n)]))  # node order ≠ name order
    edges = set()
    for i in range(1, n):  # a random spanning tree: connected
        j = draw(hs.integers(0, i - 1))
        edges.add((names[j], names[i]))
    for a, b in draw(hs.lists(hs.tuples(hs.integers(0, n - 1), hs.integers(0, n - 1)), max_size=n)):
        if a != b and (names[b], names[a]) not in edges:
            edges.add((names[a], names[b]))
    charge = draw(hs.sets(hs.sampled_from(names)))
    base = draw(hs.sets(hs.sampled_from(names)))
    return Graph(tuple(names), tuple(sorted(edges)), {}, {"charge": charge, "base": base})


@hs.composite
def agents(draw, g: Graph, name: str = "A", partners: tuple[str, ...] = ()) -> Agent:
    start = draw(hs.sampled_from(g.nodes))
    nodes = {start} | draw(hs.sets(hs.sampled_from(g.nodes)))
    if draw(hs.booleans()):
        nodes = set(g.nodes)
    kind = draw(hs.sampled_from(["uav", "ugv"]))
    if not draw(hs.booleans()):
        return make_agent(g, name, start, kind=kind, nodes=nodes)
    cap = draw(hs.integers(0, 4))
    rate = draw(hs.one_of(hs.none(), hs.integers(0, 3)))
    with_ = tuple(p for p in partners if draw(hs.booleans())) if rate is not None else ()
    return make_agent(
        g,
        name,
        start,
        kind=kind,
        nodes=nodes,
        capacity=cap,
        initial=draw(hs.integers(0, cap)),
        move_cost=draw(hs.integers(0, 2)),
        wait_cost=draw(hs.integers(0, 2)),
        rate=rate,
        at=g.region("charge") if draw(hs.booleans()) else frozenset(),
        with_=with_,
    )


def states_of(agent: Agent):
    nodes = hs.sampled_from(sorted(agent.nodes))
    if agent.energy is None:
        return nodes.map(AgentState)
    return hs.builds(AgentState, nodes, hs.integers(0, agent.energy.capacity))


# -- reach_n -----------------------------------------------------------------------------------


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=hs.data())
def test_reach_n_matches_brute_force(data) -> None:
    g = data.draw(graphs())
    a = data.draw(agents(g))
    target = data.draw(states_of(a))
    n = data.draw(hs.integers(0, 4))
    adj = adjacency(g)
    exact, dom = set(), set()
    for s in all_states(a):
        ends = [p[-1] for p in own_paths(a, adj, s, n)]
        if target in ends:
            exact.add(s)
        if any(dominates(x, target) for x in ends):
            dom.add(s)
    assert reach_n(a, g, target, n) == exact
    assert reach_n(a, g, target, n, dominating=True) == dom


# -- recovery ----------------------------------------------------------------------------------


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=hs.data())
def test_recover_is_the_least_lexicographic_valid_rejoin(data) -> None:
    g = data.draw(graphs())
    a = data.draw(agents(g))
    horizon = data.draw(hs.integers(1, 5))
    k = data.draw(hs.integers(0, horizon))
    start = data.draw(hs.integers(0, k))
    eigen = AgentPlan(
        start,
        tuple(
            data.draw(
                hs.lists(states_of(a), min_size=horizon - start + 1, max_size=horizon - start + 1)
            )
        ),
    )
    state = data.draw(states_of(a))
    adj = adjacency(g)
    best = None
    for n in range(1, horizon - k + 1):
        ok = [p for p in own_paths(a, adj, state, n) if dominates(p[-1], eigen.at(k + n))]
        if ok:
            best = (n, min(ok, key=lambda p: [g.nodes.index(s.node) for s in p]))
            break
    rec = recover(a, g, state, eigen, k)
    assert least_recovery_steps(a, g, state, eigen, k) == (None if best is None else best[0])
    if best is None:
        assert rec is None
        return
    assert rec is not None
    assert rec.n_star == best[0] and rec.step == k and rec.agent == a.name
    # Each step is a transition of the agent's own system (hand rule) ...
    assert rec.path[0] == state and len(rec.path) == rec.n_star + 1
    for x, y in zip(rec.path, rec.path[1:], strict=False):
        assert y.node in hand_moves(a, adj, x.node)
        assert mk(a, y.node, hand_energy(a, x.energy, x.node, y.node)) == y
    # ... it rejoins dominating the eigen plan, and it is the least path in node order.
    assert dominates(rec.path[-1], eigen.at(k + rec.n_star))
    assert list(rec.path) == best[1]


# -- the executor ------------------------------------------------------------------------------


@hs.composite
def missions(draw) -> Mission:
    g = draw(graphs(max_nodes=6))
    count = draw(hs.integers(1, 3))
    names = [f"a{i}" for i in range(count)]
    team = [draw(agents(g, nm, tuple(x for x in names if x != nm))) for nm in names]
    sync = {}
    for nm in names:
        clauses = []
        if draw(hs.booleans()):
            clauses.append(AtRegion("base", g.region("base")))
        others = [x for x in names if x != nm]
        if others and draw(hs.booleans()):
            clauses.append(WithAgent(draw(hs.sampled_from(others))))
        if clauses:
            sync[nm] = tuple(clauses)
    horizon = draw(hs.integers(1, 6))
    tasks = [
        site(
            f"s{j}",
            *draw(hs.sets(hs.sampled_from(g.nodes), min_size=1, max_size=2)),
            kinds=draw(hs.sampled_from([None, ["uav"], ["ugv"]])),
        )
        for j in range(draw(hs.integers(0, 2)))
    ]
    first = draw(hs.integers(1, horizon))
    env = envelope(
        draw(hs.lists(hs.sampled_from(names), unique=True, min_size=1)),
        first,
        draw(hs.integers(first, horizon)),
        radius=draw(hs.integers(0, 2)),
        energy_loss=draw(hs.integers(0, 2)),
        max_events=draw(hs.integers(1, 3)),
    )
    return Mission(
        name="prop",
        horizon=horizon,
        graph=g,
        agents=tuple(team),
        sync=sync,
        tasks=tuple(tasks),
        planner=PlannerConfig(replan_every=draw(hs.integers(1, 3))),
        envelope=env,
    )


def hand_in_sync(m: Mission, name: str, joint) -> bool:
    rule = m.sync_rule(name)
    if not rule:
        return True
    node = joint[m.index(name)].node
    return any(
        node in c.nodes if isinstance(c, AtRegion) else joint[m.index(c.agent)].node == node
        for c in rule
    )


def check_step(m: Mission, prev, rec, lost_before: set[str], events_so_far: int) -> set[str]:
    """Check record ``rec`` (step k) against ``prev`` (step k-1); return agents lost at k
    in sub-step 1 (out of energy or drained)."""
    adj = adjacency(m.graph)
    k = rec.step
    dist = {d.event.agent: d for d in rec.disturbances}
    assert len(dist) == len(rec.disturbances)  # one event per agent and step
    assert events_so_far + len(dist) <= m.envelope.max_events
    drained: set[str] = set()
    for i, agent in enumerate(m.agents):
        before, after = prev.realized[i], rec.realized[i]
        if agent.name in lost_before:  # a lost agent stays put and takes no disturbance
            assert after == before and agent.name not in dist
            continue
        target = prev.eigen[i].at(k).node  # execution follows the eigen plan
        assert target in hand_moves(agent, adj, before.node)
        partner = target == before.node and any(
            prev.realized[m.index(p)].node == before.node
            and rec.realized[m.index(p)].node == before.node
            for p in agent.recharge_partners
        )
        e = hand_energy(agent, before.energy, before.node, target, partner)
        if e is None:  # out of energy: lost, stays with 0
            assert agent.name not in dist
            assert after == AgentState(before.node, 0)
            assert any(x.agent == agent.name for x in rec.lost)
            drained.add(agent.name)
            continue
        intended = mk(agent, target, e)
        d = dist.get(agent.name)
        if d is None:  # a transition of the coupled system
            assert after == intended
            continue
        assert d.intended == intended
        assert d.event in envelope_events(m, agent.name, k, intended)
        node = d.event.to or intended.node
        level = None if intended.energy is None else intended.energy - d.event.energy_loss
        if level is not None and level < 0:
            assert after == AgentState(node, 0)
            assert any(x.agent == agent.name for x in rec.lost)
            drained.add(agent.name)
        else:
            assert after == AgentState(node, level)
        assert d.actual == after
    # Sync on the realized joint state; lost agents never sync.
    gone = lost_before | drained
    assert rec.synced == tuple(
        a for a in m.agent_names if a not in gone and hand_in_sync(m, a, rec.realized)
    )
    # Recoveries: own-system paths from the realized state that rejoin the eigen plan.
    for r in rec.recoveries:
        i = m.index(r.agent)
        agent = m.agents[i]
        assert r.path[0] == rec.realized[i]
        for x, y in zip(r.path, r.path[1:], strict=False):
            assert y.node in hand_moves(agent, adj, x.node)
            assert mk(agent, y.node, hand_energy(agent, x.energy, x.node, y.node)) == y
        assert dominates(r.path[-1], prev.eigen[i].at(k + r.n_star))
    # Delivery only to agents in sync; others keep eigen (or their recovery) and belief.
    assert set(rec.delivered) <= set(rec.synced)
    if rec.plan_found:
        assert rec.delivered == rec.synced
    for i, a in enumerate(m.agent_names):
        if a in rec.delivered:
            assert rec.eigen[i] == rec.beliefs[i] == rec.plan.project(a)
        elif a not in rec.synced:
            assert rec.beliefs[i] == prev.beliefs[i]
        if a in rec.synced:  # an upload replaces the belief by the eigen plan
            assert rec.beliefs[i] == rec.eigen[i]
    return drained


def check_working_set(m: Mission, run_records, rec) -> None:
    """Ξ^k by hand: sites in the assignment at k, minus uploaded ones, minus sites an
    out-of-sync agent's belief visits strictly between its last sync and k."""
    k = rec.step
    confirmed = {x for r in run_records for u in r.uploads for x in u.sites}
    believed = set()
    for i, agent in enumerate(m.agents):
        if agent.name in rec.synced or rec.beliefs[i] is None:
            continue
        last = max(r.step for r in run_records if agent.name in r.synced)
        belief = rec.beliefs[i]
        for t in range(last + 1, k):
            if belief.covers(t):
                for s in m.sites_at(t):
                    if s.satisfied_by(agent.kind, belief.at(t).node):
                        believed.add(s.id)
    expect = tuple(s.id for s in m.sites_at(k) if s.id not in confirmed | believed)
    assert rec.working_set == expect


def check_request(m: Mission, planner: RandomValidPlanner, prev, rec) -> None:
    """The planner's estimate: realized for in-sync agents, believed for the others."""
    if not rec.planner_called:
        return
    req = [q for q in planner.requests if q.step == rec.step][-1]
    assert req.in_sync == frozenset(rec.synced)
    assert req.previous == prev.plan
    for i, a in enumerate(m.agent_names):
        if a in rec.synced:
            assert req.estimate[i] == rec.realized[i]
        else:
            assert req.estimate[i] == rec.beliefs[i].at(rec.step)
    assert tuple(s.id for s in req.working_set) == rec.working_set


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(m=missions(), seed=hs.integers(0, 3), fail=hs.sampled_from([None, 2, 3]), data=hs.data())
def test_executor_realizes_only_transitions_disturbances_or_lost_agents(
    m, seed, fail, data
) -> None:
    planner = RandomValidPlanner(seed, fail)
    ex = Executor(m, planner)
    state = ex.init()
    chosen = []
    lost_before: set[str] = set()
    while not state.finished:
        k = state.step + 1
        dry = ex.step(state)  # pure: the undisturbed branch gives the intended states
        rec = dry.records[-1]
        # The executor's own options agree with the envelope for every agent that can take
        # its step (agents that cannot: see the xfail in test_executor_rules.py).
        options = ex.disturbance_options(state)
        dead = {x.agent for x in rec.lost if x.reason.startswith("out of energy")}
        for i, a in enumerate(m.agent_names):
            if a in lost_before:
                assert a not in options
            elif a not in dead:
                allowed = (
                    ()
                    if len(chosen) >= m.envelope.max_events
                    else (envelope_events(m, a, k, rec.intended[i]))
                )
                assert options.get(a, ()) == allowed
        events = []
        if len(chosen) < m.envelope.max_events and data.draw(hs.booleans()):
            newly = {x.agent for x in rec.lost}
            candidates = [
                ev
                for i, a in enumerate(m.agent_names)
                if a not in lost_before and a not in newly
                for ev in envelope_events(m, a, k, rec.intended[i])
            ]
            if candidates:
                events = [data.draw(hs.sampled_from(candidates))]
        nxt = ex.step(state, events) if events else dry
        check_step(m, state.records[-1], nxt.records[-1], lost_before, len(chosen))
        check_working_set(m, nxt.records, nxt.records[-1])
        check_request(m, planner, state.records[-1], nxt.records[-1])
        lost_before |= {x.agent for x in nxt.records[-1].lost}
        chosen.extend(events)
        state = nxt
    stepped = ex.to_run(state)
    for r in stepped.records:
        for what in ("disturbances", "recoveries", "unrecoverable", "lost", "uploads"):
            if getattr(r, what):
                note(what)
        if r.planner_called and not r.plan_found:
            note("no plan")
        if r.step and r.delivered:
            note("delivered after 0")
    # Determinism: the same inputs give an equal run (fresh planner, run()).
    assert run(m, RandomValidPlanner(seed, fail), chosen) == stepped
    assert run(m, RandomValidPlanner(seed, fail), chosen) == stepped


# -- transitions and envelopes against the hand rules -------------------------------------------


def hand_within(agent: Agent, adj: dict[str, set[str]], source: str, radius: int) -> set[str]:
    reach, frontier = {source}, {source}
    for _ in range(radius):
        frontier = {u for v in frontier for u in adj[v] if u in agent.nodes} - reach
        reach |= frontier
    return reach


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(m=missions(), data=hs.data())
def test_joint_successor_matches_hand_rules(m, data) -> None:
    adj = adjacency(m.graph)
    before = tuple(data.draw(states_of(a)) for a in m.agents)
    nodes = tuple(data.draw(hs.sampled_from(m.graph.nodes)) for _ in m.agents)
    expect = []
    for i, a in enumerate(m.agents):
        if nodes[i] not in hand_moves(a, adj, before[i].node):
            expect = None
            break
        partner = nodes[i] == before[i].node and any(
            before[m.index(p)].node == nodes[i] and nodes[m.index(p)] == nodes[i]
            for p in a.recharge_partners
        )
        e = hand_energy(a, before[i].energy, before[i].node, nodes[i], partner)
        if e is None:
            expect = None
            break
        expect.append(mk(a, nodes[i], e))
    got = joint_successor(m, before, nodes)
    assert got == (None if expect is None else tuple(expect))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(m=missions(), data=hs.data())
def test_envelope_events_match_hand_enumeration(m, data) -> None:
    env = m.envelope
    agent = data.draw(hs.sampled_from(m.agents))
    k = data.draw(hs.integers(1, m.horizon))
    intended = data.draw(states_of(agent))
    adj = adjacency(m.graph)
    expect = set()
    if agent.name in env.agents and env.first <= k <= env.last:
        losses = range(env.energy_loss + 1) if agent.energy is not None else range(1)
        for node in hand_within(agent, adj, intended.node, env.radius):
            for loss in losses:
                if node != intended.node or loss:
                    expect.add((None if node == intended.node else node, loss))
    got = envelope_events(m, agent.name, k, intended)
    assert {(e.to, e.energy_loss) for e in got} == expect
    assert len(got) == len(expect)
    # check_event accepts exactly these (first event of the run), and refuses the rest.
    to = data.draw(hs.one_of(hs.none(), hs.sampled_from(m.graph.nodes)))
    loss = data.draw(hs.integers(0, 3))
    ev = DisturbanceEvent(k, agent.name, to, loss)
    key = (None if to == intended.node else to, loss)
    if key in expect:
        check_event(m, ev, intended)
    else:
        with pytest.raises(DisturbanceError):
            check_event(m, ev, intended)
