"""``shortest_recoveries``: every shortest recovery path Algorithm 2 could pick, against a
brute force over the agent's own transition system.

The brute force enumerates every sequence of ``own_successors`` steps of length n = 1, 2, ...
(up to the plan's end) and keeps, for the least n with any, those ending dominating the eigen
plan; nothing here uses the thresholds of ``syncguard.model.recovery``.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import event as note
from hypothesis import strategies as hs

from support.builders import graph, line_graph, make_agent, st
from syncguard.model import (
    Agent,
    AgentPlan,
    AgentState,
    BudgetExceeded,
    Graph,
    least_recovery_steps,
    own_successors,
    recover,
    shortest_recoveries,
)
from test_properties_model import agents, graphs, states_of

Path = tuple[AgentState, ...]


def own_paths(agent: Agent, g: Graph, start: AgentState, n: int) -> Iterator[Path]:
    """Every sequence of ``n`` own-system transitions from ``start``."""
    if n == 0:
        yield (start,)
        return
    for s in own_successors(agent, g, start):
        for rest in own_paths(agent, g, s, n - 1):
            yield (start, *rest)


def brute_force(
    agent: Agent, g: Graph, state: AgentState, eigen: AgentPlan, step: int
) -> tuple[int, set[Path]] | None:
    """The least n and every n-step path ending dominating ``eigen.at(step + n)``."""
    for n in range(1, eigen.end - step + 1):
        target = eigen.at(step + n)
        ok = {p for p in own_paths(agent, g, state, n) if p[-1].dominates(target)}
        if ok:
            return n, ok
    return None


def lex_key(g: Graph, p: Path) -> list[tuple[int, int]]:
    return [(g.index(s.node), -1 if s.energy is None else s.energy) for s in p]


def check(agent: Agent, g: Graph, state: AgentState, eigen: AgentPlan, step: int) -> int:
    """Compare with the brute force; return how many shortest paths there are."""
    expect = brute_force(agent, g, state, eigen, step)
    got = shortest_recoveries(agent, g, state, eigen, step)
    rec = recover(agent, g, state, eigen, step)
    if expect is None:
        assert got is None and rec is None
        return 0
    n, paths = expect
    assert got is not None and rec is not None
    assert least_recovery_steps(agent, g, state, eigen, step) == n
    assert got[0] == rec
    assert {r.path for r in got} == paths
    assert len(got) == len(paths)  # distinct
    assert all((r.agent, r.step, r.n_star) == (agent.name, step, n) for r in got)
    assert [r.path for r in got] == sorted(paths, key=lambda p: lex_key(g, p))
    return len(got)


def note_count(count: int) -> None:
    note("none" if count == 0 else "one" if count == 1 else "several")


def plan(start: int, *states: tuple[str, int] | str) -> AgentPlan:
    return AgentPlan(start, tuple(st(s) if isinstance(s, str) else st(s[0], s[1]) for s in states))


# -- hand-made ---------------------------------------------------------------------------------


def test_diamond_gives_both_paths_in_node_order() -> None:
    # Node order s, y, x, t: s–y–t sorts before s–x–t although "x" < "y".
    g = graph(["s", "y", "x", "t"], [("s", "x"), ("s", "y"), ("x", "t"), ("y", "t")])
    a = make_agent(g, "G", "s")
    eigen = plan(3, "t", "t", "t")
    got = shortest_recoveries(a, g, st("s"), eigen, 3)
    assert got is not None
    assert [r.path for r in got] == [(st("s"), st("y"), st("t")), (st("s"), st("x"), st("t"))]
    assert got[0] == recover(a, g, st("s"), eigen, 3)
    assert all(r.n_star == 2 and r.step == 3 and r.agent == "G" for r in got)
    check(a, g, st("s"), eigen, 3)


def test_energy_prunes_paths_that_cannot_rejoin() -> None:
    # Line n0..n2, depot n0; C=3, move 1, wait 1, +2 at n0. From (n0, 1) at 0: (n2, 0) at 1 is
    # 2 hops away; (n1, 1) at 2: n0 n0 n1 (1 → 3 → 2) and n0 n1 n1 (1 → 0 → -1: no);
    # n0 n1 n0 / n0 n1 n2 end elsewhere.
    g = line_graph(3, {"depot": ["n0"]})
    a = make_agent(g, "U", "n0", capacity=3, move_cost=1, wait_cost=1, rate=2, at="depot")
    eigen = plan(0, ("n0", 1), ("n2", 0), ("n1", 1))
    got = shortest_recoveries(a, g, st("n0", 1), eigen, 0)
    assert got is not None
    assert [r.path for r in got] == [(st("n0", 1), st("n0", 3), st("n1", 2))]
    check(a, g, st("n0", 1), eigen, 0)


def test_unrecoverable_is_none() -> None:
    g = line_graph(3)
    a = make_agent(g, "G", "n0")
    eigen = plan(0, "n0", "n1", "n2")
    assert shortest_recoveries(a, g, st("n0"), eigen, 1) is None
    assert shortest_recoveries(a, g, st("n0"), eigen, 2) is None  # the plan's last step


def test_limit() -> None:
    # Line n0..n4, no energy, from n0 at 0: n4 at 1 and 2 is too far; n1 at 3: n0 n0 n0 n1,
    # n0 n0 n1 n1, n0 n1 n0 n1, n0 n1 n1 n1, n0 n1 n2 n1.
    g = line_graph(5)
    a = make_agent(g, "G", "n0")
    eigen = plan(0, "n0", "n4", "n4", "n1")
    got = shortest_recoveries(a, g, st("n0"), eigen, 0)
    assert got is not None and len(got) == 5
    assert shortest_recoveries(a, g, st("n0"), eigen, 0, limit=5) == got
    with pytest.raises(BudgetExceeded, match="more than 4 shortest recovery paths"):
        shortest_recoveries(a, g, st("n0"), eigen, 0, limit=4)
    with pytest.raises(BudgetExceeded):
        shortest_recoveries(a, g, st("n0"), eigen, 0, limit=1)
    with pytest.raises(ValueError):
        shortest_recoveries(a, g, st("n0"), eigen, 0, limit=0)
    # Unrecoverable or a single path never exceeds a limit of 1.
    assert shortest_recoveries(a, g, st("n0"), eigen, 3, limit=1) is None
    one = shortest_recoveries(a, g, st("n1"), plan(0, "n1", "n2"), 0, limit=1)
    assert one is not None and len(one) == 1


# -- random ------------------------------------------------------------------------------------


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=hs.data())
def test_shortest_recoveries_match_brute_force(data) -> None:
    g = data.draw(graphs(max_nodes=6))
    a = data.draw(agents(g))
    note("energy" if a.energy is not None else "no energy")
    if a.energy is not None and a.energy.recharge is not None and a.energy.recharge.at:
        note("recharge nodes")
    horizon = data.draw(hs.integers(1, 5))
    k = data.draw(hs.integers(0, horizon))
    start = data.draw(hs.integers(0, k))
    size = horizon - start + 1
    pool = states_of(a)
    if data.draw(hs.booleans()):  # few distinct planned states: more slack, more ties
        pool = hs.sampled_from(data.draw(hs.lists(states_of(a), min_size=1, max_size=2)))
    eigen = AgentPlan(start, tuple(data.draw(hs.lists(pool, min_size=size, max_size=size))))
    state = data.draw(states_of(a))
    note_count(check(a, g, state, eigen, k))


def every_state(agent: Agent, g: Graph) -> list[AgentState]:
    """Every state at every node of the graph (outside the agent's nodes too)."""
    if agent.energy is None:
        return [AgentState(v) for v in g.nodes]
    cap = agent.energy.capacity
    return [AgentState(v, e) for v in g.nodes for e in range(cap + 1)]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=hs.data())
def test_shortest_recoveries_with_slack(data) -> None:
    # Plans built to be out of reach until step k + m and reachable then: the rejoin has
    # slack, so ties are common.
    g = data.draw(graphs(max_nodes=5))
    a = data.draw(agents(g))
    state = data.draw(states_of(a))
    k = data.draw(hs.integers(0, 2))
    m = data.draw(hs.integers(2, 4))
    states = [data.draw(states_of(a)) for _ in range(k + 1)]
    for j in range(1, m + 1):
        ends = {p[-1] for p in own_paths(a, g, state, j)}
        if j < m:
            pool = [s for s in every_state(a, g) if not any(e.dominates(s) for e in ends)]
        else:
            pool = sorted(ends)
        states.append(data.draw(hs.sampled_from(pool)) if pool else data.draw(states_of(a)))
    states.extend(data.draw(hs.lists(states_of(a), max_size=2)))
    note_count(check(a, g, state, AgentPlan(0, tuple(states)), k))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=hs.data())
def test_shortest_recoveries_from_a_disturbed_plan_state(data) -> None:
    # Eigen plans that are own-system paths, disturbed at one step: the usual Algorithm 2 case.
    g = data.draw(graphs(max_nodes=6))
    a = data.draw(agents(g))
    first = data.draw(states_of(a))
    states = [first]
    for _ in range(data.draw(hs.integers(1, 5))):
        options = own_successors(a, g, states[-1])
        if not options:
            break
        states.append(data.draw(hs.sampled_from(options)))
    eigen = AgentPlan(0, tuple(states))
    k = data.draw(hs.integers(0, eigen.end))
    planned = eigen.at(k)
    node = data.draw(hs.sampled_from([planned.node, *sorted(a.nodes)]))
    level = None
    if a.energy is not None:
        assert planned.energy is not None
        level = max(0, planned.energy - data.draw(hs.integers(0, 2)))
    note_count(check(a, g, AgentState(node, level), eigen, k))
