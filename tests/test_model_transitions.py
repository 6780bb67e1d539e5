"""The transition relation, the graph, and disturbance envelopes (docs/design.md §2).

Every expected value below is worked out by hand from docs/design.md §2 and docs/semantics.md.
"""

from __future__ import annotations

import pytest

from support.builders import (
    envelope,
    event,
    graph,
    grid,
    joint_plan,
    line_graph,
    make_agent,
    make_mission,
    st,
)
from syncguard.model import (
    DisturbanceError,
    Graph,
    ModelError,
    PlanError,
    check_event,
    disturbed_state,
    envelope_events,
    is_joint_transition,
    is_own_transition,
    joint_successor,
    next_nodes,
    next_sync_step,
    own_successors,
    successor,
    sync_steps,
    validate_joint_plan,
)

# -- graph ---------------------------------------------------------------------------------


def test_grid_names_and_row_major_order() -> None:
    # 3×2 grid: nodes "x,y", row-major (y outer, x inner): 0,0 1,0 2,0 0,1 1,1 2,1.
    g = grid(3, 2)
    assert g.nodes == ("0,0", "1,0", "2,0", "0,1", "1,1", "2,1")
    assert [g.index(v) for v in ("0,0", "2,0", "0,1", "2,1")] == [0, 2, 3, 5]
    # 4-neighbour edges: 1,0 touches 0,0, 2,0 and 1,1 (listed in node order); no diagonals.
    assert g.neighbours("1,0") == ("0,0", "2,0", "1,1")
    assert g.neighbours("0,0") == ("1,0", "0,1")
    assert "1,1" not in g.neighbours("0,0")
    # 3·1 horizontal edges per row × 2 rows... (w-1)·h + w·(h-1) = 2·2 + 3·1 = 7 edges.
    assert len(g.edges) == 7


def test_explicit_graph_keeps_given_order_and_regions() -> None:
    g = graph(["b", "a", "c"], [("a", "b"), ("c", "a")], {"r": ["c", "b"]})
    assert g.nodes == ("b", "a", "c")
    assert g.neighbours("a") == ("b", "c")  # node order b < c, not name order
    assert g.region("r") == frozenset({"b", "c"})
    with pytest.raises(ModelError):
        g.region("nope")
    with pytest.raises(ModelError):
        graph(["a"], [("a", "a")])  # self-loops are refused: waiting needs no edge
    with pytest.raises(ModelError):
        graph(["a"], [("a", "z")])
    with pytest.raises(ModelError):
        graph(["a", "a"], [])


def test_within_hops_along_allowed_nodes_only() -> None:
    # 3×3 grid; allowed = the ring without the centre and without 1,0:
    #   0,0 . 2,0
    #   0,1 x 2,1      x = 1,1 removed, . = 1,0 removed
    #   0,2 1,2 2,2
    g = grid(3, 3)
    allowed = frozenset(g.nodes) - {"1,1", "1,0"}
    # From 0,0 within 2 hops: 0,0 (0), 0,1 (1), 0,2 (2). 2,0 is 2 hops in the full grid via
    # 1,0 but 1,0 is not allowed, so along allowed nodes it is 6 hops away.
    assert g.within_hops("0,0", 2, allowed) == ("0,0", "0,1", "0,2")
    assert g.within_hops("0,0", 2, frozenset(g.nodes)) == ("0,0", "1,0", "2,0", "0,1", "1,1", "0,2")
    assert g.within_hops("0,0", 0, allowed) == ("0,0",)
    # A source outside the allowed nodes reaches nothing.
    assert g.within_hops("1,1", 3, allowed) == ()


# -- agent transitions ---------------------------------------------------------------------

G5 = line_graph(5, {"depot": ["n0"], "road": ["n0", "n1", "n2"]})


def test_next_nodes_restricted_to_agent_nodes_in_node_order() -> None:
    ugv = make_agent(G5, "G", "n1", nodes="road")
    assert next_nodes(ugv, G5, "n1") == ("n0", "n1", "n2")
    assert next_nodes(ugv, G5, "n2") == ("n1", "n2")  # n3 is off the road
    with pytest.raises(ModelError):
        make_agent(G5, "X", "n4", nodes="road")  # start outside its nodes


def test_move_and_wait_costs() -> None:
    # C=5, move 2, wait 1, no recharge.
    a = make_agent(G5, "U", "n1", capacity=5, initial=4, move_cost=2, wait_cost=1)
    assert successor(a, st("n1", 4), "n2") == st("n2", 2)  # 4 - 2
    assert successor(a, st("n1", 4), "n1") == st("n1", 3)  # 4 - 1
    assert successor(a, st("n1", 2), "n0") == st("n0", 0)  # exactly 0 is fine
    assert successor(a, st("n1", 1), "n0") is None  # 1 - 2 < 0: no transition
    assert successor(a, st("n1", 0), "n1") is None  # 0 - 1 < 0
    # own successors from (n1, 1): move to n0/n2 costs 2 (no), wait → (n1, 0).
    assert own_successors(a, G5, st("n1", 1)) == (st("n1", 0),)
    assert own_successors(a, G5, st("n1", 4)) == (st("n0", 2), st("n1", 3), st("n2", 2))


def test_no_energy_agent_moves_freely() -> None:
    a = make_agent(G5, "G", "n1", nodes="road")
    assert own_successors(a, G5, st("n1")) == (st("n0"), st("n1"), st("n2"))
    assert successor(a, st("n2"), "n3") is None  # n3 is not among its nodes


def test_recharge_at_region_sets_min_capacity() -> None:
    # C=5, wait 1, rate 2 at depot {n0}: waiting at n0 gives min(5, e+2) instead of paying.
    a = make_agent(G5, "U", "n0", capacity=5, move_cost=1, wait_cost=1, rate=2, at="depot")
    assert successor(a, st("n0", 1), "n0") == st("n0", 3)  # 1 + 2
    assert successor(a, st("n0", 4), "n0") == st("n0", 5)  # min(5, 6)
    assert successor(a, st("n0", 5), "n0") == st("n0", 5)  # min(5, 7)
    assert successor(a, st("n0", 0), "n0") == st("n0", 2)  # recharging from empty works
    assert successor(a, st("n1", 3), "n1") == st("n1", 2)  # elsewhere: ordinary wait
    assert successor(a, st("n1", 3), "n0") == st("n0", 2)  # moving onto the depot: move cost
    assert successor(a, st("n0", 3), "n1") == st("n1", 2)  # leaving it: move cost


def test_co_location_recharge_needs_partner_at_both_ends() -> None:
    # A recharges rate 3 (C=6, wait 1, move 1) when G shares its node at both ends of a wait.
    g = line_graph(3)
    ugv = make_agent(g, "G", "n0")
    uav = make_agent(g, "A", "n0", capacity=6, initial=2, wait_cost=1, rate=3, with_=["G"])
    m = make_mission(g, [ugv, uav], 3)
    # G stays at n0, A waits at n0: recharge 2 + 3 = 5.
    assert joint_successor(m, (st("n0"), st("n0", 2)), ("n0", "n0")) == (st("n0"), st("n0", 5))
    # G leaves: G not there at the end → ordinary wait 2 - 1 = 1.
    assert joint_successor(m, (st("n0"), st("n0", 2)), ("n1", "n0")) == (st("n1"), st("n0", 1))
    # G arrives (not there at the start) → ordinary wait at n1: 2 - 1 = 1.
    assert joint_successor(m, (st("n0"), st("n1", 2)), ("n1", "n1")) == (st("n1"), st("n1", 1))
    # Moving together never recharges: 2 - 1 = 1.
    assert joint_successor(m, (st("n0"), st("n0", 2)), ("n1", "n1")) == (st("n1"), st("n1", 1))
    # From 0 energy an absent partner makes the wait impossible: 0 - 1 < 0.
    assert joint_successor(m, (st("n0"), st("n0", 0)), ("n1", "n0")) is None
    assert joint_successor(m, (st("n0"), st("n0", 0)), ("n0", "n0")) == (st("n0"), st("n0", 3))
    # Non-adjacent moves are no transition.
    assert joint_successor(m, (st("n0"), st("n0", 2)), ("n2", "n0")) is None
    assert is_joint_transition(m, (st("n0"), st("n0", 2)), (st("n0"), st("n0", 5)))
    assert not is_joint_transition(m, (st("n0"), st("n0", 2)), (st("n0"), st("n0", 1)))
    # The agent's own system knows no partners: the wait costs 1.
    assert is_own_transition(uav, g, st("n0", 2), st("n0", 1))
    assert not is_own_transition(uav, g, st("n0", 2), st("n0", 5))


def test_validate_joint_plan() -> None:
    g = line_graph(3)
    a = make_agent(g, "U", "n0", capacity=2, move_cost=1, wait_cost=0)
    m = make_mission(g, [a], 2)
    good = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 1), ("n2", 0)]})
    validate_joint_plan(m, good, (st("n0", 2),))
    bad_energy = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 2), ("n2", 1)]})  # move for free
    with pytest.raises(PlanError, match="0→1"):
        validate_joint_plan(m, bad_energy, (st("n0", 2),))
    jump = joint_plan(m, 0, {"U": [("n0", 2), ("n2", 1), ("n2", 1)]})
    with pytest.raises(PlanError):
        validate_joint_plan(m, jump, (st("n0", 2),))
    short = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 1)]})
    with pytest.raises(PlanError, match="horizon"):
        validate_joint_plan(m, short, (st("n0", 2),))
    with pytest.raises(PlanError, match="start"):
        validate_joint_plan(m, good, (st("n0", 1),))


def test_sync_states_and_next_sync_step() -> None:
    g = line_graph(4, {"depot": ["n3"]})
    ugv = make_agent(g, "G", "n0")
    uav = make_agent(g, "A", "n0")
    m = make_mission(g, [ugv, uav], 3, sync={"A": ["at:depot", "with:G"]})
    assert m.in_sync("A", (st("n0"), st("n0")))  # with G
    assert not m.in_sync("A", (st("n1"), st("n0")))
    assert m.in_sync("A", (st("n1"), st("n3")))  # at depot
    assert m.in_sync("G", (st("n1"), st("n3")))  # no rule: always in sync
    # A: n0 n1 n2 n3, G: n0 n0 n1 n2 → in sync at 0 (with G) and 3 (depot) only.
    p = joint_plan(m, 0, {"G": ["n0", "n0", "n1", "n2"], "A": ["n0", "n1", "n2", "n3"]})
    assert next_sync_step(m, p, "A", 0) == 3
    assert sync_steps(m, p, "A", -1) == (0, 3)
    assert next_sync_step(m, p, "A", 3) is None


# -- disturbance envelope ------------------------------------------------------------------


def _env_mission(**env: int) -> tuple[Graph, object]:
    # Line n0..n4; U may only use n0..n3 (the "road"), so n4 is never a disturbance target.
    g = line_graph(5, {"road": ["n0", "n1", "n2", "n3"]})
    u = make_agent(g, "U", "n1", nodes="road", capacity=4, move_cost=1)
    v = make_agent(g, "V", "n0")  # no energy
    params = {"radius": 1, "energy_loss": 1, "max_events": 2} | env
    m = make_mission(g, [u, v], 6, envelope=envelope(["U", "V"], 1, 4, **params))
    return g, m


def test_envelope_events_enumeration_order() -> None:
    _, m = _env_mission()
    # Intended (n1, 3), radius 1, loss ≤ 1: nodes n0, n1, n2 in node order, losses 0, 1;
    # (n1, loss 0) is no change and left out. 5 events.
    evs = envelope_events(m, "U", 2, st("n1", 3))
    assert [(e.to, e.energy_loss) for e in evs] == [
        ("n0", 0),
        ("n0", 1),
        (None, 1),
        ("n2", 0),
        ("n2", 1),
    ]
    # Outside the step window [1, 4] or for an agent not in the envelope: none.
    assert envelope_events(m, "U", 5, st("n1", 3)) == ()
    assert envelope_events(m, "U", 0, st("n1", 3)) == ()
    # Radius along the agent's own nodes: from n3 the neighbour n4 is off the road.
    assert [(e.to, e.energy_loss) for e in envelope_events(m, "U", 1, st("n3", 3))] == [
        ("n2", 0),
        ("n2", 1),
        (None, 1),
    ]
    # No energy: only displacement (no energy loss possible).
    assert [(e.to, e.energy_loss) for e in envelope_events(m, "V", 1, st("n1"))] == [
        ("n0", 0),
        ("n2", 0),
    ]


def test_check_event_radius_along_agent_nodes() -> None:
    _, m = _env_mission(radius=2)
    check_event(m, event(1, "U", "n3"), st("n1", 3))  # 2 hops n1→n2→n3
    with pytest.raises(DisturbanceError, match="hops"):
        check_event(m, event(1, "U", "n4"), st("n2", 3))  # 2 hops in the graph, off the road
    with pytest.raises(DisturbanceError, match="hops"):
        check_event(m, event(1, "U", "n0"), st("n3", 3))  # 3 hops > radius 2


def test_check_event_energy_loss_bounds_and_no_change() -> None:
    _, m = _env_mission()
    check_event(m, event(1, "U", None, 1), st("n1", 3))  # same node, loses 1: allowed
    check_event(m, event(1, "U", "n1", 1), st("n1", 3))  # `to` = intended node, loses 1
    with pytest.raises(DisturbanceError, match="energy_loss"):
        check_event(m, event(1, "U", None, 2), st("n1", 3))  # 2 > energy_loss 1
    with pytest.raises(DisturbanceError, match="unchanged"):
        check_event(m, event(1, "U", None, 0), st("n1", 3))
    with pytest.raises(DisturbanceError, match="unchanged"):
        check_event(m, event(1, "U", "n1", 0), st("n1", 3))
    with pytest.raises(DisturbanceError, match="no energy"):
        check_event(m, event(1, "V", "n1", 1), st("n0"))
    # A loss may take the energy below 0: that is allowed here (the agent is then lost).
    check_event(m, event(1, "U", None, 1), st("n1", 0))
    assert disturbed_state(st("n1", 0), event(1, "U", None, 1)) == st("n1", -1)
    assert disturbed_state(st("n1", 3), event(1, "U", "n2", 1)) == st("n2", 2)
    assert disturbed_state(st("n1"), event(1, "V", "n2")) == st("n2")


def test_check_event_counts_window_agents() -> None:
    _, m = _env_mission(max_events=2)
    e1, e2, e3 = event(1, "U", "n0"), event(2, "U", "n0"), event(3, "V", "n1")
    check_event(m, e2, st("n1", 3), [e1])  # second event: max_events 2 allows it
    with pytest.raises(DisturbanceError, match="max_events"):
        check_event(m, e3, st("n0"), [e1, e2])
    with pytest.raises(DisturbanceError, match="one event per agent"):
        check_event(m, event(1, "U", "n2"), st("n1", 3), [e1])
    check_event(m, event(1, "V", "n1"), st("n0"), [e1])  # another agent, same step: fine
    with pytest.raises(DisturbanceError, match="steps"):
        check_event(m, event(5, "U", "n0"), st("n1", 3))
    g = line_graph(2)
    other = make_mission(
        g,
        [make_agent(g, "U", "n0"), make_agent(g, "W", "n0")],
        3,
        envelope=envelope(["U"], 1, 3),
    )
    with pytest.raises(DisturbanceError, match="agents"):
        check_event(other, event(1, "W", "n1"), st("n0"))
    none = make_mission(g, [make_agent(g, "U", "n0")], 3)
    with pytest.raises(DisturbanceError, match="no disturbance envelope"):
        check_event(none, event(1, "U", "n1"), st("n0"))
