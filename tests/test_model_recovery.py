"""n-step backward reachability and Algorithm 2 (recovery), on hand-worked examples.

Everything here is on the agent's own transition system (static recharge only).
"""

from __future__ import annotations

import pytest

from support.builders import graph, line_graph, make_agent, st
from syncguard.model import (
    AgentPlan,
    AgentState,
    backward_thresholds,
    deviates,
    least_recovery_steps,
    reach_n,
    recover,
    recoverable_within,
)

# Line n0 - n1 - n2 - n3 - n4, depot {n0}.
LINE = line_graph(5, {"depot": ["n0"]})
# C=4, move 1, wait 1, +2 when waiting at the depot.
U = make_agent(LINE, "U", "n0", capacity=4, move_cost=1, wait_cost=1, rate=2, at="depot")
# C=4, move 1, wait 0, +3 when waiting at the depot.
W = make_agent(LINE, "W", "n0", capacity=4, move_cost=1, wait_cost=0, rate=3, at="depot")


def plan(start: int, *states: tuple[str, int] | str) -> AgentPlan:
    return AgentPlan(start, tuple(st(s) if isinstance(s, str) else st(s[0], s[1]) for s in states))


def test_reach_0_is_the_target() -> None:
    assert reach_n(U, LINE, st("n2", 1), 0) == {st("n2", 1)}
    with pytest.raises(ValueError):
        reach_n(U, LINE, st("n2", 1), -1)


def test_reach_n_exact() -> None:
    # Into (n2, 1) in 1 step: move from n1 or n3 with 2 (2-1), wait at n2 with 2 (2-1).
    assert reach_n(U, LINE, st("n2", 1), 1) == {st("n1", 2), st("n2", 2), st("n3", 2)}
    # In 2 steps: one more quantum, from any node within 2 hops: n0..n4 with 3. (No
    # recharge helps: waiting at n0 stays at n0, which is 2 hops from n2 with 2 moves left.)
    assert reach_n(U, LINE, st("n2", 1), 2) == {st(f"n{i}", 3) for i in range(5)}
    # Into (n0, 4) in 1: waiting at the depot gives min(4, e+2) = 4 for e ∈ {2, 3, 4};
    # moving from n1 would need 5 > C.
    assert reach_n(U, LINE, st("n0", 4), 1) == {st("n0", 2), st("n0", 3), st("n0", 4)}
    # Into exactly (n0, 3) in 1: wait from 1 (1+2), or move from (n1, 4).
    assert reach_n(U, LINE, st("n0", 3), 1) == {st("n0", 1), st("n1", 4)}


def test_reach_n_dominating() -> None:
    # Into (n0, >=3) in 1: wait at n0 from e >= 1 (min(4, e+2) >= 3), or move from (n1, 4).
    assert reach_n(U, LINE, st("n0", 3), 1, dominating=True) == {
        st("n0", 1),
        st("n0", 2),
        st("n0", 3),
        st("n0", 4),
        st("n1", 4),
    }
    # Into (n1, >=2) in 2 steps. One step before: n0, n1, n2 with >= 3 (B1 below).
    # Two steps before: at n0 wait-recharge needs max(0, 3-2) = 1; n1, n2, n3 need 4; n4 can
    # not get there.
    expect = {st("n0", e) for e in range(1, 5)} | {st("n1", 4), st("n2", 4), st("n3", 4)}
    assert reach_n(U, LINE, st("n1", 2), 2, dominating=True) == expect
    assert backward_thresholds(U, LINE, st("n1", 2), 2) == [
        {"n1": 2},
        {"n0": 3, "n1": 3, "n2": 3},
        {"n0": 1, "n1": 4, "n2": 4, "n3": 4},
    ]


def test_reach_n_without_energy() -> None:
    g = line_graph(4)
    a = make_agent(g, "G", "n0", nodes=["n0", "n1", "n2"])
    # Within 2 hops of n2 along its own nodes (n3 is not among them).
    assert reach_n(a, g, st("n2"), 2) == {st("n0"), st("n1"), st("n2")}
    assert reach_n(a, g, st("n2"), 1) == {st("n1"), st("n2")}


def test_deviates_is_not_dominating() -> None:
    assert not deviates(st("n1", 3), st("n1", 2))  # more energy at the planned node: on plan
    assert not deviates(st("n1", 2), st("n1", 2))
    assert deviates(st("n1", 1), st("n1", 2))
    assert deviates(st("n2", 4), st("n1", 2))
    assert not deviates(st("n1"), st("n1"))


def test_recover_energy_dominating_rejoin() -> None:
    # W (wait 0, +3 at n0). Eigen from step 1: (n1,3) (n2,2) (n1,1) (n0,0) (n0,3) (n1,2).
    # Realized at 1: (n1, 2), one quantum short.
    # n=1: (n2, 2)? moving gives (n2, 1) < 2. No.
    # n=2: (n1, 1)? n1→n0→n1: 1, 0 (<1); n1→n1→n1: 2, 2 (>= 1, rejoin with more);
    #      n1→n2→n1: 1, 0. The only rejoin waits twice. n* = 2.
    eigen = plan(1, ("n1", 3), ("n2", 2), ("n1", 1), ("n0", 0), ("n0", 3), ("n1", 2))
    assert least_recovery_steps(W, LINE, st("n1", 2), eigen, 1) == 2
    rec = recover(W, LINE, st("n1", 2), eigen, 1)
    assert rec is not None
    assert (rec.agent, rec.step, rec.n_star) == ("W", 1, 2)
    assert rec.path == (st("n1", 2), st("n1", 2), st("n1", 2))
    # Splicing keeps the rest of the plan from step 4 on.
    assert eigen.splice(rec.path, 1) == plan(
        1, ("n1", 2), ("n1", 2), ("n1", 2), ("n0", 0), ("n0", 3), ("n1", 2)
    )
    assert recoverable_within(W, LINE, st("n1", 2), eigen, 1, 2)
    assert not recoverable_within(W, LINE, st("n1", 2), eigen, 1, 1)


def test_recover_through_a_recharge() -> None:
    # W. Eigen from 2: (n1,3) (n2,2) (n2,2) (n3,1) (n3,1) (n4,0) (steps 2..7).
    # Realized at 2: (n0, 1).
    # n=1 → (n2,2): 2 hops. n=2 → (n2,2): 2 moves from 1 quantum: no. n=3 → (n3,1): 3 moves
    # from 1: no. n=4 → (n3,1): 3 moves + 1 wait; waiting at n0 first gives min(4, 1+3) = 4,
    # then 3, 2, 1 >= 1: yes. (Waiting elsewhere costs 0 but recharges nothing: 1 - 3 < 0.)
    eigen = plan(2, ("n1", 3), ("n2", 2), ("n2", 2), ("n3", 1), ("n3", 1), ("n4", 0))
    rec = recover(W, LINE, st("n0", 1), eigen, 2)
    assert rec is not None and rec.n_star == 4
    assert rec.path == (st("n0", 1), st("n0", 4), st("n1", 3), st("n2", 2), st("n3", 1))


def test_recover_lexicographic_tie_break_in_node_order() -> None:
    # Diamond s–x–t, s–y–t with node order s, y, x, t (y before x although "x" < "y").
    g = graph(["s", "y", "x", "t"], [("s", "x"), ("s", "y"), ("x", "t"), ("y", "t")])
    a = make_agent(g, "G", "s")
    # Eigen from 3: t t t. From s: n=1 no (2 hops); n=2: s→x→t and s→y→t.
    # Least node sequence in node order: s, y, t.
    eigen = plan(3, "t", "t", "t")
    rec = recover(a, g, st("s"), eigen, 3)
    assert rec is not None and rec.n_star == 2
    assert rec.path == (st("s"), st("y"), st("t"))


def test_recover_prefers_waiting_when_it_sorts_first() -> None:
    # Line n0..n2, no energy. Eigen from 1: n2 n2 n1. From n0 at 1: n=1 → n2 is 2 hops;
    # n=2 → n1: paths n0 n0 n1 / n0 n1 n1 / n0 n1 ... ; candidates after n0: n0 (idx 0)
    # then n1: n0, n0, n1 is the least.
    g = line_graph(3)
    a = make_agent(g, "G", "n0")
    rec = recover(a, g, st("n0"), plan(1, "n2", "n2", "n1"), 1)
    assert rec is not None and rec.path == (st("n0"), st("n0"), st("n1"))


def test_unrecoverable() -> None:
    # U (wait 1, +2 at n0). Eigen from 2: (n2,2) (n1,1) (n0,0) (n0,2) (n0,4), to step 6.
    # From (n3, 1): reaching n1 or n0 needs >= 2 or 3 moves with 1 quantum: never, and the
    # depot (the only recharge) is 3 hops away. No n in 1..4 works.
    eigen = plan(2, ("n2", 2), ("n1", 1), ("n0", 0), ("n0", 2), ("n0", 4))
    assert least_recovery_steps(U, LINE, st("n3", 1), eigen, 2) is None
    assert recover(U, LINE, st("n3", 1), eigen, 2) is None
    assert not recoverable_within(U, LINE, st("n3", 1), eigen, 2, 10)
    # From (n1, 3): n=1 → (n1, 1): wait gives (n1, 2) >= 1. n* = 1.
    assert least_recovery_steps(U, LINE, st("n1", 3), eigen, 2) == 1
    rec = recover(U, LINE, st("n1", 3), eigen, 2)
    assert rec is not None and rec.path == (st("n1", 3), st("n1", 2))


def test_recovery_horizon_is_the_plan_end() -> None:
    # n ranges over 1..end-step: at the last step of the plan nothing can be recovered.
    g = line_graph(3)
    a = make_agent(g, "G", "n0")
    eigen = plan(0, "n0", "n1", "n2")
    assert least_recovery_steps(a, g, st("n0"), eigen, 2) is None
    # At step 1 from n0: n=1 → n2 is 2 hops away: none within the plan (ends at 2).
    assert recover(a, g, st("n0"), eigen, 1) is None
    # From n1 at step 1 (where the plan is anyway), n=1 reaches n2.
    assert least_recovery_steps(a, g, AgentState("n1"), eigen, 1) == 1
