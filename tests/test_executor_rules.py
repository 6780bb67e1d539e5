"""Every rule of docs/design.md §3 (as read in docs/semantics.md), one test each, run through the
reference executor with scripted planners. The expected values are worked out by hand in
each test's comment; plans are written out state by state."""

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
    site,
    st,
    update,
)
from support.planners import ScriptedPlanner
from syncguard.executor import Abort, AppliedDisturbance, Executor, Upload, run
from syncguard.model import (
    AgentPlan,
    DisturbanceError,
    PlanError,
    PlanResponse,
    Recovery,
    TransitionError,
)


def aplan(start: int, *states: tuple[str, int] | str) -> AgentPlan:
    return AgentPlan(start, tuple(st(s) if isinstance(s, str) else st(s[0], s[1]) for s in states))


# -- k = 0 and plain execution ---------------------------------------------------------------


def _two_agent_line(horizon: int = 2):
    # Line n0..n4, depot {n4}. G: ugv, no energy, no sync rule. U: uav, C=3, move 1,
    # wait 0, in sync only at the depot (which it never reaches here).
    g = line_graph(5, {"depot": ["n4"]})
    agents = [
        make_agent(g, "G", "n0", kind="ugv"),
        make_agent(g, "U", "n1", capacity=3, move_cost=1, wait_cost=0),
    ]
    m = make_mission(g, agents, horizon, sync={"U": ["at:depot"]})
    p0 = joint_plan(m, 0, {"G": ["n0", "n0", "n0"], "U": [("n1", 3), ("n2", 2), ("n2", 2)]})
    return m, p0


def test_step0_everyone_in_sync_and_gets_the_projection() -> None:
    # U is not at the depot at step 0, yet every agent is in sync at k = 0, uploads, and
    # receives Π_i(τ^0) as both eigen and belief.
    m, p0 = _two_agent_line()
    planner = ScriptedPlanner({0: p0})
    r = run(m, planner, [])
    rec0 = r.records[0]
    assert rec0.synced == ("G", "U")
    assert rec0.delivered == ("G", "U")
    assert rec0.plan == p0
    assert rec0.eigen == (p0.project("G"), p0.project("U"))
    assert rec0.beliefs == rec0.eigen
    assert rec0.uploads == (Upload("G", st("n0"), ()), Upload("U", st("n1", 3), ()))
    req = planner.request_at(0)
    assert req.estimate == (st("n0"), st("n1", 3))
    assert req.in_sync == frozenset({"G", "U"})
    assert req.previous is None
    assert dict(req.beliefs) == {}
    # U is really out of sync at step 1 (n2 is not the depot).
    assert r.records[1].synced == ("G",)


def test_execution_follows_the_eigen_plan() -> None:
    # No disturbance, planner silent after step 0: realized = eigen = τ^0 at every step.
    m, p0 = _two_agent_line()
    r = run(m, ScriptedPlanner({0: p0}), [])
    for k, rec in enumerate(r.records):
        assert rec.realized == p0.at(k)
        assert rec.intended == p0.at(k)
        assert rec.recoveries == () and rec.disturbances == ()
    assert r.outcome.aborts == ()  # no sites: task time 0
    assert r.outcome.task_time == 0


# -- disturbances and recovery ---------------------------------------------------------------


def test_colocation_recharge_without_partner_is_an_ordinary_wait() -> None:
    # Line n0..n4, depot {n1}. G: ugv, no energy, always in sync. A: C=4, start 2, move 1,
    # wait 1, +4 when waiting at the depot or with G. Planner only at step 0.
    #   step:  0      1      2      3      4      5      6
    #   G   :  n0     n0     n0     n0     n0     n0     n0
    #   A   : (n0,2) (n0,4) (n1,3) (n1,4) (n2,3) (n2,2) (n2,1)
    # step 1 is the co-location recharge min(4, 2+4) = 4; step 3 the depot recharge.
    # The disturbance pushes G to n1 at step 1: G is not at n0 at the end of A's wait, so A's
    # wait is ordinary: 2 - 1 = 1, realized (n0, 1) < planned 4 → A recovers:
    #   n=1 → (n1,3): a move leaves (n1,0). No.
    #   n=2 → (n1,4): n0→n1→n1 gives 0, then min(4, 0+4) = 4 ✓ (n0→n0→n1 dies: 0, -1).
    # G recovers in 1: n1 → n0.
    g = line_graph(5, {"depot": ["n1"]})
    agents = [
        make_agent(g, "G", "n0", kind="ugv"),
        make_agent(
            g, "A", "n0", capacity=4, initial=2, wait_cost=1, rate=4, at="depot", with_=["G"]
        ),
    ]
    m = make_mission(g, agents, 6, replan_every=100, envelope=envelope(["G"], 1, 1))
    p0 = joint_plan(
        m,
        0,
        {
            "G": ["n0"] * 7,
            "A": [("n0", 2), ("n0", 4), ("n1", 3), ("n1", 4), ("n2", 3), ("n2", 2), ("n2", 1)],
        },
    )
    ev = event(1, "G", "n1")
    r = run(m, ScriptedPlanner({0: p0}), [ev])
    rec1 = r.records[1]
    assert rec1.disturbances == (AppliedDisturbance(ev, st("n0"), st("n1")),)
    assert rec1.intended == (st("n0"), st("n0", 1))
    assert rec1.realized == (st("n1"), st("n0", 1))
    assert rec1.recoveries == (
        Recovery("G", 1, 1, (st("n1"), st("n0"))),
        Recovery("A", 1, 2, (st("n0", 1), st("n1", 0), st("n1", 4))),
    )
    assert rec1.eigen[1] == aplan(
        1, ("n0", 1), ("n1", 0), ("n1", 4), ("n2", 3), ("n2", 2), ("n2", 1)
    )
    assert r.realized(1) == (
        st("n0", 2),
        st("n0", 1),
        st("n1", 0),
        st("n1", 4),
        st("n2", 3),
        st("n2", 2),
        st("n2", 1),
    )
    # With G where it should be, the recharge happens as planned.
    r0 = run(m, ScriptedPlanner({0: p0}), [])
    assert r0.records[1].realized == (st("n0"), st("n0", 4))


def test_disturbance_replaces_the_result_inside_the_envelope() -> None:
    # Line n0..n4; U: C=4, move 1, wait 0, no sync rule; plan (n0,4) (n1,3) (n2,2) (n3,1).
    # Event at 1: to n2 (1 hop from the intended n1), 1 quantum lost: intended (n1,3) →
    # actual (n2, 3-1) = (n2, 2). Recovery n=1 → (n2,2) by waiting (cost 0): path (n2,2)².
    g = line_graph(5)
    u = make_agent(g, "U", "n0", capacity=4, move_cost=1, wait_cost=0)
    m = make_mission(g, [u], 3, replan_every=100, envelope=envelope(["U"], 1, 3, energy_loss=1))
    p0 = joint_plan(m, 0, {"U": [("n0", 4), ("n1", 3), ("n2", 2), ("n3", 1)]})
    ev = event(1, "U", "n2", 1)
    r = run(m, ScriptedPlanner({0: p0}), [ev])
    rec1 = r.records[1]
    assert rec1.disturbances == (AppliedDisturbance(ev, st("n1", 3), st("n2", 2)),)
    assert rec1.intended == (st("n1", 3),)
    assert rec1.realized == (st("n2", 2),)
    assert rec1.recoveries == (Recovery("U", 1, 1, (st("n2", 2), st("n2", 2))),)
    assert r.realized(0) == (st("n0", 4), st("n2", 2), st("n2", 2), st("n3", 1))


def test_recovery_least_n_tie_break_and_rest_of_plan_kept() -> None:
    # 3×3 grid (node order 0,0 1,0 2,0 0,1 1,1 2,1 0,2 1,2 2,2); G: no energy, always in sync.
    # Plan: 0,0 1,0 2,0 2,0 2,1 2,2 (steps 0..5). Event at 1: to 0,1 (2 hops from 1,0).
    #   n=1 → 2,0 and n=2 → 2,0: 3 hops away. n=3 → 2,1: 2 hops ✓, so n* = 3.
    #   3-step paths 0,1 → x1 → x2 → 2,1, least in node order: x1 = 0,0 leaves no x2 next to
    #   2,1; x1 = 0,1 (wait) then x2 = 1,1. Path 0,1 0,1 1,1 2,1; step 5 (2,2) is kept.
    m = make_mission(
        grid(3, 3),
        [make_agent(grid(3, 3), "G", "0,0")],
        5,
        replan_every=100,
        envelope=envelope(["G"], 1, 5, radius=2),
    )
    p0 = joint_plan(m, 0, {"G": ["0,0", "1,0", "2,0", "2,0", "2,1", "2,2"]})
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "G", "0,1")])
    assert r.records[1].recoveries == (
        Recovery("G", 1, 3, (st("0,1"), st("0,1"), st("1,1"), st("2,1"))),
    )
    assert r.records[1].eigen[0] == aplan(1, "0,1", "0,1", "1,1", "2,1", "2,2")
    assert [s.node for s in r.realized(0)] == ["0,0", "0,1", "0,1", "1,1", "2,1", "2,2"]
    assert all(rec.recoveries == () for rec in r.records[2:])


def test_recovery_rejoins_with_more_energy_and_stays_on_plan() -> None:
    # Line n0..n4, depot {n0}. W: C=4, move 1, wait 0, +3 waiting at the depot.
    #   step:  0      1      2      3      4      5      6
    #   plan: (n0,4) (n1,3) (n2,2) (n1,1) (n0,0) (n0,3) (n1,2)
    # Event at 1: lose 1 at the intended node → (n1,2).
    #   n=1 → (n2,2): the move leaves 1. n=2 → (n1,1): n1 n0 n1 ends with 0, n1 n2 n1 with 0,
    #   n1 n1 n1 with 2 >= 1 ✓. n* = 2, rejoin with 2 > 1.
    # Then the kept plan runs with spare energy: (n0, 1) >= 0, (n0, min(4,1+3)=4) >= 3,
    # (n1, 3) >= 2 — dominating, so no further recovery.
    g = line_graph(5, {"depot": ["n0"]})
    w = make_agent(g, "W", "n0", capacity=4, move_cost=1, wait_cost=0, rate=3, at="depot")
    m = make_mission(
        g, [w], 6, replan_every=100, envelope=envelope(["W"], 1, 1, radius=0, energy_loss=1)
    )
    states = [("n0", 4), ("n1", 3), ("n2", 2), ("n1", 1), ("n0", 0), ("n0", 3), ("n1", 2)]
    p0 = joint_plan(m, 0, {"W": states})
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "W", None, 1)])
    assert r.records[1].recoveries == (
        Recovery("W", 1, 2, (st("n1", 2), st("n1", 2), st("n1", 2))),
    )
    assert r.records[1].eigen[0] == aplan(
        1, ("n1", 2), ("n1", 2), ("n1", 2), ("n0", 0), ("n0", 3), ("n1", 2)
    )
    assert r.realized(0) == (
        st("n0", 4),
        st("n1", 2),
        st("n1", 2),
        st("n1", 2),
        st("n0", 1),
        st("n0", 4),
        st("n1", 3),
    )
    assert all(rec.recoveries == () for rec in r.records[2:])
    assert r.outcome.aborts == ()


# -- unrecoverable and lost agents -----------------------------------------------------------


def _unrecoverable_mission(depot: str, updates=()):
    # Line n0..n4; U: no energy, in sync at the depot only. Plan n0 n1 n2 (H = 2).
    # Event at 1: to n0 (1 hop from n1). Recovery: n ∈ {1} only (H - k = 1); n=1 → n2 is
    # 2 hops from n0: unrecoverable.
    g = line_graph(5, {"depot": [depot]})
    m = make_mission(
        g,
        [make_agent(g, "U", "n0")],
        2,
        sync={"U": ["at:depot"]},
        replan_every=100,
        updates=updates,
        envelope=envelope(["U"], 1, 2, max_events=2),
    )
    return m, joint_plan(m, 0, {"U": ["n0", "n1", "n2"]})


def test_out_of_sync_unrecoverable_is_lost() -> None:
    # Depot n4: at n0 U is out of sync → lost at step 1, waits there; the run aborts.
    # A site added at step 2 at n0 is not satisfied by the lost agent standing on it.
    m, p0 = _unrecoverable_mission("n4", [update(2, add=[site("s", "n0")])])
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "U", "n0")])
    rec1, rec2 = r.records[1], r.records[2]
    assert rec1.unrecoverable == ("U",)
    lost = Abort(1, "U", "unrecoverable disturbance out of sync at step 1")
    assert rec1.lost == (lost,)
    assert rec1.synced == () and rec1.recoveries == ()
    assert rec2.realized == (st("n0"),)
    assert rec2.satisfied == ()
    assert r.outcome.task_time is None
    assert r.outcome.aborts[0] == lost
    assert [a.agent for a in r.outcome.aborts] == ["U", None]  # then the horizon abort


def test_in_sync_unrecoverable_waits_for_and_gets_a_new_plan() -> None:
    # Depot n0: pushed onto n0, U is in sync → it waits for the planner, which is called at
    # step 1 although replan_every = 100; the request sees U's realized n0; the new plan
    # n0 → n1 is delivered and followed.
    m, p0 = _unrecoverable_mission("n0")
    new = joint_plan(m, 1, {"U": ["n0", "n1"]})
    planner = ScriptedPlanner({0: p0, 1: new})
    r = run(m, planner, [event(1, "U", "n0")])
    rec1 = r.records[1]
    assert rec1.unrecoverable == ("U",)
    assert rec1.lost == ()
    assert rec1.planner_called and rec1.plan_found
    assert rec1.delivered == ("U",)
    assert rec1.eigen == (new.project("U"),) == rec1.beliefs
    assert planner.steps == [0, 1]
    assert planner.request_at(1).estimate == (st("n0"),)
    assert planner.request_at(1).in_sync == frozenset({"U"})
    assert r.records[2].realized == (st("n1"),)
    assert r.outcome.aborts == ()


def test_in_sync_unrecoverable_without_new_plan_is_lost_after_uploading() -> None:
    # As above, but the planner has no plan at step 1: U is lost at step 1 (sub-step 6).
    # Lost only in sub-step 6, it did satisfy (site s at n0, added at step 1) and upload.
    m, p0 = _unrecoverable_mission("n0", [update(1, add=[site("s", "n0")])])
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "U", "n0")])
    rec1 = r.records[1]
    assert rec1.lost == (Abort(1, "U", "unrecoverable disturbance and no new plan at step 1"),)
    assert rec1.satisfied == (("s", "U"),)
    assert rec1.uploads == (Upload("U", st("n0"), ("s",)),)
    assert rec1.confirmed == ("s",)
    assert r.records[2].realized == (st("n0"),)
    assert r.records[2].synced == ()  # lost agents never sync again
    assert r.outcome.task_time == 1
    assert [a.agent for a in r.outcome.aborts] == ["U"]


def test_out_of_energy_is_lost_with_zero_and_still_counts_for_with_sync() -> None:
    # Line n0..n2. G: ugv, no energy. A: C=2, start 0, move 1, wait 1, +2 with G; no sync
    # rule. B: no energy, in sync only with A.
    #   step:  0      1      2
    #   G   :  n0     n0     n0
    #   A   : (n0,0) (n0,2) (n1,1)
    #   B   :  n2     n1     n0
    # G is pushed to n1 at step 1: A's wait is ordinary, 0 - 1 < 0: A is lost at n0 with 0.
    # B at n1 at step 1 (A at n0): out of sync. Step 2: B at n0 where lost A sits: in sync.
    g = line_graph(3)
    agents = [
        make_agent(g, "G", "n0", kind="ugv"),
        make_agent(g, "A", "n0", capacity=2, initial=0, wait_cost=1, rate=2, with_=["G"]),
        make_agent(g, "B", "n2"),
    ]
    m = make_mission(
        g, agents, 2, sync={"B": ["with:A"]}, replan_every=100, envelope=envelope(["G"], 1, 1)
    )
    p0 = joint_plan(
        m,
        0,
        {"G": ["n0", "n0", "n0"], "A": [("n0", 0), ("n0", 2), ("n1", 1)], "B": ["n2", "n1", "n0"]},
    )
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "G", "n1")])
    rec1, rec2 = r.records[1], r.records[2]
    assert rec1.lost == (Abort(1, "A", "out of energy at step 1"),)
    assert rec1.realized == (st("n1"), st("n0", 0), st("n1"))
    assert rec1.synced == ("G",)  # A has no rule but is lost; B is not with A
    assert rec2.realized == (st("n0"), st("n0", 0), st("n0"))
    assert rec2.synced == ("G", "B")
    assert [a.agent for a in r.outcome.aborts] == ["A"]


def test_sync_is_evaluated_on_the_realized_state() -> None:
    # Line n0..n4, depot {n2}; U: no energy, in sync at the depot. Plan n0 n1 n1 n1.
    # Pushed onto n2 at step 1, U is in sync and uploads (n2); it recovers in 1 (n2 → n1)
    # and the upload replaces the planner's belief by that eigen plan (recovery included);
    # the planner has no new plan, so eigen and belief are both the recovered plan.
    g = line_graph(5, {"depot": ["n2"]})
    m = make_mission(
        g, [make_agent(g, "U", "n0")], 3, sync={"U": ["at:depot"]}, envelope=envelope(["U"], 1, 3)
    )
    p0 = joint_plan(m, 0, {"U": ["n0", "n1", "n1", "n1"]})
    planner = ScriptedPlanner({0: p0})
    r = run(m, planner, [event(1, "U", "n2")])
    rec1 = r.records[1]
    assert rec1.synced == ("U",)
    assert rec1.uploads == (Upload("U", st("n2"), ()),)
    recovered = aplan(1, "n2", "n1", "n1")
    assert rec1.eigen == (recovered,)
    assert rec1.beliefs == (recovered,)
    assert rec1.delivered == ()
    req = planner.request_at(1)
    assert req.beliefs["U"] == recovered
    assert req.estimate == (st("n2"),) and req.in_sync == frozenset({"U"})
    # Undisturbed, U never reaches the depot after step 0.
    r0 = run(m, ScriptedPlanner({0: p0}), [])
    assert [rec.synced for rec in r0.records[1:]] == [(), (), ()]


# -- uploads, confirmations, working set -------------------------------------------------------


def test_uploads_list_sites_since_last_sync_and_confirm_them() -> None:
    # Line n0..n4, depot {n0}; U: no energy, in sync at the depot; sites s1 {n1}, s2 {n2}.
    # Plan n0 n1 n2 n1 n0 (H = 4); no plan after step 0.
    # Satisfied: s1 at 1, s2 at 2 (and s1 again at 3). U syncs again at 4 and uploads both.
    # Working set: 0,1: both (nothing believed visited before k); 2: s1 left out (belief
    # visited it at 1 < 2); 3: both left out; 4: both confirmed.
    g = line_graph(5, {"depot": ["n0"]})
    m = make_mission(
        g,
        [make_agent(g, "U", "n0")],
        4,
        sync={"U": ["at:depot"]},
        tasks=[site("s1", "n1"), site("s2", "n2")],
    )
    p0 = joint_plan(m, 0, {"U": ["n0", "n1", "n2", "n1", "n0"]})
    planner = ScriptedPlanner({0: p0})
    r = run(m, planner, [])
    recs = r.records
    assert [rec.synced for rec in recs] == [("U",), (), (), (), ("U",)]
    assert recs[4].uploads == (Upload("U", st("n0"), ("s1", "s2")),)
    assert [rec.confirmed for rec in recs] == [(), (), (), (), ("s1", "s2")]
    assert [rec.satisfied for rec in recs] == [(), (("s1", "U"),), (("s2", "U"),), (), ()]
    assert [rec.working_set for rec in recs] == [
        ("s1", "s2"),
        ("s1", "s2"),
        ("s2",),
        (),
        (),
    ]
    assert [tuple(s.id for s in q.working_set) for q in planner.requests] == [
        rec.working_set for rec in recs
    ]
    assert r.outcome.task_time == 2


def test_site_satisfied_at_step_0_is_uploaded_and_confirmed_at_0() -> None:
    g = line_graph(3)
    m = make_mission(g, [make_agent(g, "U", "n0")], 1, tasks=[site("s0", "n0"), site("s1", "n2")])
    p0 = joint_plan(m, 0, {"U": ["n0", "n1"]})
    planner = ScriptedPlanner({0: p0})
    r = run(m, planner, [])
    rec0 = r.records[0]
    assert rec0.uploads == (Upload("U", st("n0"), ("s0",)),)
    assert rec0.confirmed == ("s0",)
    assert rec0.satisfied == (("s0", "U"),)
    assert rec0.working_set == ("s1",)
    assert [s.id for s in planner.request_at(0).working_set] == ["s1"]


def test_working_set_takes_back_a_site_the_upload_shows_was_missed() -> None:
    # Cycle d–a–b–c–d (node order d a b c), depot {d}; U: no energy, in sync at d; site
    # s1 {a}. Plan d a b c d (H = 4). Event at 1: to c (2 hops from a, radius 2).
    # Recovery at 1: n=1 → b, c is next to b: path c b. Realized d c b c d: a is missed.
    # Working set: 1: s1 (belief visits a at 1, not before 1); 2, 3: s1 left out (belief
    # visited a at 1 while U is out of sync); 4: U syncs, uploads nothing → s1 is back.
    # Undisturbed, the upload at 4 confirms s1 instead.
    g = graph(
        ["d", "a", "b", "c"], [("d", "a"), ("a", "b"), ("b", "c"), ("c", "d")], {"depot": ["d"]}
    )
    m = make_mission(
        g,
        [make_agent(g, "U", "d")],
        4,
        sync={"U": ["at:depot"]},
        tasks=[site("s1", "a")],
        envelope=envelope(["U"], 1, 4, radius=2),
    )
    p0 = joint_plan(m, 0, {"U": ["d", "a", "b", "c", "d"]})
    planner = ScriptedPlanner({0: p0})
    r = run(m, planner, [event(1, "U", "c")])
    assert [s.node for s in r.realized(0)] == ["d", "c", "b", "c", "d"]
    assert [rec.working_set for rec in r.records] == [("s1",), ("s1",), (), (), ("s1",)]
    assert r.records[4].uploads == (Upload("U", st("d"), ()),)
    assert r.records[4].confirmed == ()
    assert [s.id for s in planner.request_at(4).working_set] == ["s1"]
    r0 = run(m, ScriptedPlanner({0: p0}), [])
    assert [rec.working_set for rec in r0.records] == [("s1",), ("s1",), (), (), ()]
    assert r0.records[4].confirmed == ("s1",)


# -- planning and delivery -------------------------------------------------------------------


def _estimate_mission():
    # Line n0..n4, depot {n4}. G: no energy, always in sync. U: no energy, sync at depot.
    # Plan: G n0 n0 n0 n0 n0; U n0 n1 n2 n3 n3 (H = 4). Both pushed at step 1: G → n1,
    # U → n2 (1 hop from n1). U recovers in 1 by waiting at n2 (plan(2) = n2): eigen
    # n2 n2 n3 n3 from step 1; its belief stays τ^0's projection (no upload).
    g = line_graph(5, {"depot": ["n4"]})
    m = make_mission(
        g,
        [make_agent(g, "G", "n0", kind="ugv"), make_agent(g, "U", "n0")],
        4,
        sync={"U": ["at:depot"]},
        envelope=envelope(["G", "U"], 1, 1, max_events=2),
    )
    p0 = joint_plan(m, 0, {"G": ["n0"] * 5, "U": ["n0", "n1", "n2", "n3", "n3"]})
    return m, p0, [event(1, "G", "n1"), event(1, "U", "n2")]


def test_estimate_is_realized_for_in_sync_and_believed_for_others() -> None:
    # Request at 1: G realized n1 (in sync), U believed n1 (τ^0 at 1), not its realized n2.
    m, p0, evs = _estimate_mission()
    planner = ScriptedPlanner({0: p0})
    run(m, planner, evs)
    req = planner.request_at(1)
    assert req.estimate == (st("n1"), st("n1"))
    assert req.in_sync == frozenset({"G"})
    assert req.previous == p0
    assert req.beliefs["U"] == p0.project("U")


def test_delivery_only_to_in_sync_agents() -> None:
    # The planner answers at 1 from the estimate: G n1 n2 n2 n2, U n1 n1 n1 n1. Only G gets
    # it; U keeps its recovered eigen plan and the planner's belief of it stays τ^0's.
    m, p0, evs = _estimate_mission()
    new = joint_plan(m, 1, {"G": ["n1", "n2", "n2", "n2"], "U": ["n1", "n1", "n1", "n1"]})
    r = run(m, ScriptedPlanner({0: p0, 1: new}), evs)
    rec1 = r.records[1]
    assert rec1.delivered == ("G",)
    assert rec1.plan == new
    assert rec1.eigen == (new.project("G"), aplan(1, "n2", "n2", "n3", "n3"))
    assert rec1.beliefs == (new.project("G"), p0.project("U"))
    assert r.records[2].realized == (st("n2"), st("n2"))
    assert r.records[2].plan == new  # no plan at 2: kept


def test_no_plan_keeps_the_previous_and_delivers_nothing() -> None:
    # Undisturbed, the planner answers "no plan" at 1: τ^1 = τ^0, nothing delivered, the
    # explanation is recorded, eigen and belief unchanged.
    m, p0, _ = _estimate_mission()
    r = run(m, ScriptedPlanner({0: p0, 1: PlanResponse(None, "nope")}), [])
    rec1 = r.records[1]
    assert rec1.planner_called and not rec1.plan_found
    assert rec1.explanation == "nope"
    assert rec1.plan == p0
    assert rec1.delivered == ()
    assert rec1.eigen == (p0.project("G"), p0.project("U")) == rec1.beliefs


def test_replan_every() -> None:
    # replan_every = 2, H = 4: the planner is called at 0, 2, 4 only; at 1 and 3 nothing is
    # delivered. At 2 it re-plans G: n0 n1 n1 (from its realized n0).
    g = line_graph(3)
    m = make_mission(g, [make_agent(g, "G", "n0")], 4, replan_every=2)
    p0 = joint_plan(m, 0, {"G": ["n0"] * 5})
    p2 = joint_plan(m, 2, {"G": ["n0", "n1", "n1"]})
    planner = ScriptedPlanner({0: p0, 2: p2})
    r = run(m, planner, [])
    assert planner.steps == [0, 2, 4]
    assert [rec.planner_called for rec in r.records] == [True, False, True, False, True]
    assert [rec.delivered for rec in r.records] == [("G",), (), ("G",), (), ()]
    assert [s.node for s in r.realized(0)] == ["n0", "n0", "n0", "n1", "n1"]


# -- tasks -----------------------------------------------------------------------------------


def test_task_updates_add_and_remove() -> None:
    # Line n0..n4; U: no energy, always in sync; planner only at 0. Site s1 {n4}; at step 2
    # s2 {n1} is added and s1 removed. Plan n0 n1 n2 n1 n0 (H = 4).
    # At 1 U stands on n1 but s2 is not yet in the assignment; at 3 it satisfies s2.
    # Working set: s1, s1, s2, (s2 confirmed at 3) –, –. Task time 3 (s1 no longer required).
    g = line_graph(5)
    m = make_mission(
        g,
        [make_agent(g, "U", "n0")],
        4,
        tasks=[site("s1", "n4")],
        updates=[update(2, add=[site("s2", "n1")], remove=["s1"])],
        replan_every=100,
    )
    p0 = joint_plan(m, 0, {"U": ["n0", "n1", "n2", "n1", "n0"]})
    r = run(m, ScriptedPlanner({0: p0}), [])
    assert [rec.working_set for rec in r.records] == [("s1",), ("s1",), ("s2",), (), ()]
    assert [rec.satisfied for rec in r.records] == [(), (), (), (("s2", "U"),), ()]
    assert r.records[3].confirmed == ("s2",)
    assert r.outcome.task_time == 3
    assert r.outcome.aborts == ()


def test_task_time_respects_kinds() -> None:
    # Line n0..n2; site k1 {n2} for ugvs. U (uav) stands on n2 at 2: not satisfied. G (ugv)
    # arrives at 3: task time 3.
    #   U: n0 n1 n2 n2     G: n0 n0 n1 n2
    g = line_graph(3)
    m = make_mission(
        g,
        [make_agent(g, "U", "n0"), make_agent(g, "G", "n0", kind="ugv")],
        3,
        tasks=[site("k1", "n2", kinds=["ugv"])],
        replan_every=100,
    )
    p0 = joint_plan(m, 0, {"U": ["n0", "n1", "n2", "n2"], "G": ["n0", "n0", "n1", "n2"]})
    r = run(m, ScriptedPlanner({0: p0}), [])
    assert [rec.satisfied for rec in r.records] == [(), (), (), (("k1", "G"),)]
    assert r.outcome.task_time == 3
    assert not r.outcome.aborted


def test_horizon_abort_when_the_task_is_not_done() -> None:
    # Site at n4, the plan never goes there: no task time, abort "horizon" at step H = 2.
    g = line_graph(5)
    m = make_mission(g, [make_agent(g, "U", "n0")], 2, tasks=[site("s", "n4")])
    r = run(m, ScriptedPlanner({0: joint_plan(m, 0, {"U": ["n0", "n1", "n2"]})}), [])
    assert r.outcome.task_time is None
    assert len(r.outcome.aborts) == 1
    (abort,) = r.outcome.aborts
    assert (abort.step, abort.agent) == (2, None)
    assert "horizon" in abort.reason


# -- errors ----------------------------------------------------------------------------------


def _error_mission():
    # Line n0..n4, "road" n0..n3. U: no energy, road only. V: no energy (not in the envelope).
    # E: C=4, move 1, wait 0, +4 waiting anywhere on the road. Envelope: U and E, steps 1..2,
    # radius 1, energy_loss 1, max_events 1. Everyone waits at n1 (U, E) / n0 (V), H = 3.
    g = line_graph(5, {"road": ["n0", "n1", "n2", "n3"]})
    agents = [
        make_agent(g, "U", "n1", nodes="road"),
        make_agent(g, "V", "n0"),
        make_agent(g, "E", "n1", capacity=4, move_cost=1, wait_cost=0, rate=4, at="road"),
    ]
    m = make_mission(g, agents, 3, envelope=envelope(["U", "E"], 1, 2, energy_loss=1))
    p0 = joint_plan(m, 0, {"U": ["n1"] * 4, "V": ["n0"] * 4, "E": [("n1", 4)] * 4})

    def stay(request):
        return joint_plan(
            m,
            request.step,
            {
                a: [s] * (m.horizon - request.step + 1)
                for a, s in zip(m.agent_names, request.estimate, strict=True)
            },
        )

    return m, ScriptedPlanner({0: p0}, default=stay)


@pytest.mark.parametrize(
    ("events", "match"),
    [
        ([event(1, "U", "n3")], "hops"),  # 2 hops from n1 > radius 1
        ([event(1, "U", "n0"), event(1, "U", "n2")], "one event per agent"),
        ([event(1, "V", "n1")], "agents"),  # V is not in the envelope
        ([event(1, "E", None, 2)], "energy_loss"),  # 2 > 1
        ([event(1, "U", None, 0)], "unchanged"),  # no change is no disturbance
        ([event(1, "U", "n1")], "unchanged"),
        ([event(2, "U", "n0")], "step"),  # an event of step 2 given at step 1
        ([event(1, "U", "n0"), event(1, "E", "n2")], "max_events"),  # 2 > max_events 1
    ],
)
def test_disturbances_outside_the_envelope_raise(events, match) -> None:
    m, planner = _error_mission()
    ex = Executor(m, planner)
    s0 = ex.init()
    with pytest.raises(DisturbanceError, match=match):
        ex.step(s0, events)


def test_disturbance_window_and_max_events_across_steps() -> None:
    m, planner = _error_mission()
    ex = Executor(m, planner)
    s0 = ex.init()
    # U pushed to n0 at 1 recovers (plan(2) = n1); a second event at 2 exceeds max_events 1.
    s1 = ex.step(s0, [event(1, "U", "n0")])
    with pytest.raises(DisturbanceError, match="max_events"):
        ex.step(s1, [event(2, "E", None, 1)])
    # Step 3 is outside the window [1, 2].
    s2 = ex.step(ex.step(s0))
    with pytest.raises(DisturbanceError, match="steps"):
        ex.step(s2, [event(3, "U", "n0")])
    # run() refuses events outside 1..H.
    with pytest.raises(DisturbanceError):
        run(m, planner, [event(0, "U", "n0")])
    with pytest.raises(DisturbanceError):
        run(m, planner, [event(4, "U", "n0")])


def test_disturbance_for_a_lost_agent_raises() -> None:
    # From test_out_of_sync_unrecoverable_is_lost: U is lost at 1; an event at 2 is refused.
    m, p0 = _unrecoverable_mission("n4")
    with pytest.raises(DisturbanceError, match="lost"):
        run(m, ScriptedPlanner({0: p0}), [event(1, "U", "n0"), event(2, "U", "n1")])


def test_disturbance_without_envelope_raises() -> None:
    g = line_graph(3)
    m = make_mission(g, [make_agent(g, "U", "n0")], 1)
    with pytest.raises(DisturbanceError):
        run(m, ScriptedPlanner({0: joint_plan(m, 0, {"U": ["n0", "n0"]})}), [event(1, "U", "n1")])


def test_invalid_plans_raise_plan_error() -> None:
    g = line_graph(3)
    u = make_agent(g, "U", "n0", capacity=2, move_cost=1, wait_cost=0)
    m = make_mission(g, [u], 2)
    good = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 1), ("n1", 1)]})
    wrong_start = joint_plan(m, 0, {"U": [("n1", 2), ("n1", 2), ("n1", 2)]})
    free_move = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 2), ("n2", 2)]})
    jump = joint_plan(m, 0, {"U": [("n0", 2), ("n2", 1), ("n2", 1)]})
    short = joint_plan(m, 0, {"U": [("n0", 2), ("n1", 1)]})
    for bad in (wrong_start, free_move, jump, short):
        with pytest.raises(PlanError):
            run(m, ScriptedPlanner({0: bad}), [])
    # At step 1: a plan that starts at the wrong step, or not in the estimate (n1, 1).
    at0 = good
    not_from_estimate = joint_plan(m, 1, {"U": [("n0", 2), ("n0", 2)]})
    for bad in (at0, not_from_estimate):
        with pytest.raises(PlanError):
            run(m, ScriptedPlanner({0: good, 1: bad}), [])


def test_stepping_a_finished_run_raises() -> None:
    g = line_graph(2)
    m = make_mission(g, [make_agent(g, "U", "n0")], 1)
    ex = Executor(m, ScriptedPlanner({0: joint_plan(m, 0, {"U": ["n0", "n1"]})}))
    s1 = ex.step(ex.init())
    assert s1.finished
    with pytest.raises(TransitionError):
        ex.step(s1)


def test_no_initial_plan_ends_the_run_at_once() -> None:
    g = line_graph(2)
    m = make_mission(g, [make_agent(g, "U", "n0")], 3, tasks=[site("s", "n1")])
    ex = Executor(m, ScriptedPlanner({0: PlanResponse(None, "infeasible")}))
    s0 = ex.init()
    assert s0.finished
    with pytest.raises(TransitionError):
        ex.step(s0)
    r = run(m, ScriptedPlanner({0: PlanResponse(None, "infeasible")}), [])
    assert len(r.records) == 1
    (abort,) = r.outcome.aborts
    assert (abort.step, abort.agent) == (0, None)
    assert "infeasible" in abort.reason


def test_a_lost_partner_still_recharges_by_co_location() -> None:
    # Line n0..n3, depot {n3}. G: no energy, in sync at the depot; plan n1 n2 n3. A: C=2,
    # start 0, move 1, wait 0, +2 with G; plan (n0,0) (n0,0) (n0,0) (G never planned at n0).
    # G is pushed to n0 at 1 (2 hops from n2): n=1 → n3 is 3 hops away, out of sync → lost
    # at n0. Step 1: G was not at n0 at the start → A's wait is ordinary (cost 0): (n0,0).
    # Step 2: lost G sits at n0 at both ends → A recharges min(2, 0+2) = 2 >= planned 0.
    g = line_graph(4, {"depot": ["n3"]})
    agents = [
        make_agent(g, "G", "n1", kind="ugv"),
        make_agent(g, "A", "n0", capacity=2, initial=0, wait_cost=0, rate=2, with_=["G"]),
    ]
    m = make_mission(
        g,
        agents,
        2,
        sync={"G": ["at:depot"]},
        replan_every=100,
        envelope=envelope(["G"], 1, 1, radius=2),
    )
    p0 = joint_plan(m, 0, {"G": ["n1", "n2", "n3"], "A": [("n0", 0)] * 3})
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "G", "n0")])
    assert [a.agent for a in r.records[1].lost] == ["G"]
    assert r.records[1].realized == (st("n0"), st("n0", 0))
    assert r.records[2].realized == (st("n0"), st("n0", 2))
    assert r.records[2].recoveries == ()  # more energy than planned: on plan


def test_disturbance_draining_energy_loses_the_agent_at_the_disturbed_node() -> None:
    # Line n0..n3; U: C=2, start 1, move 1, wait 0; plan (n0,1) (n1,0) (n1,0).
    # Event at 1: to n2, lose 1: intended (n1,0) → (n2,-1): lost at n2 with 0.
    g = line_graph(4)
    u = make_agent(g, "U", "n0", capacity=2, initial=1, move_cost=1, wait_cost=0)
    m = make_mission(g, [u], 2, envelope=envelope(["U"], 1, 2, energy_loss=2))
    p0 = joint_plan(m, 0, {"U": [("n0", 1), ("n1", 0), ("n1", 0)]})
    r = run(m, ScriptedPlanner({0: p0}), [event(1, "U", "n2", 1)])
    rec1 = r.records[1]
    assert rec1.realized == (st("n2", 0),)
    assert rec1.disturbances[0].actual == st("n2", 0)
    assert [(a.step, a.agent) for a in rec1.lost] == [(1, "U")]
    assert "drained" in rec1.lost[0].reason
    assert rec1.synced == () and rec1.recoveries == ()
    assert r.records[2].realized == (st("n2", 0),)


def test_run_uses_the_scenario_schedule_by_default() -> None:
    # The schedule's event (to n2 at 1) is applied when no disturbances are passed; an
    # explicit empty list runs undisturbed.
    g = line_graph(3)
    m = make_mission(
        g,
        [make_agent(g, "U", "n0")],
        2,
        replan_every=100,
        envelope=envelope(["U"], 1, 2),
        schedule=[event(1, "U", "n2")],
    )
    p0 = joint_plan(m, 0, {"U": ["n0", "n1", "n1"]})
    assert r_nodes(run(m, ScriptedPlanner({0: p0}))) == ["n0", "n2", "n1"]
    assert r_nodes(run(m, ScriptedPlanner({0: p0}), [])) == ["n0", "n1", "n1"]


def r_nodes(r) -> list[str]:
    return [s.node for s in r.realized(0)]


# -- disturbance options (the events a step accepts) -----------------------------------------


def test_disturbance_options_leave_out_an_agent_that_cannot_wait() -> None:
    # Line n0..n2, depot {n2}. G: no energy, always in sync. A: C=2, start (n1, 0), move 0,
    # wait 1, +2 with G; in sync only at the depot.
    #   τ^0:  G n0 n0 n0;  A (n1,0) (n0,0) (n0,2)   (recharge with G at step 2)
    #   τ^1:  G n0 n1;     A (n0,0) (n1,0)          (delivered to G only: A is out of sync)
    # At step 2 G leaves n0, so A's planned recharge is an ordinary wait: 0 - 1 < 0, A is
    # lost (out of energy) — it cannot take a disturbance. Its options must be empty.
    g = line_graph(3, {"depot": ["n2"]})
    agents = [
        make_agent(g, "G", "n0", kind="ugv"),
        make_agent(
            g, "A", "n1", capacity=2, initial=0, move_cost=0, wait_cost=1, rate=2, with_=["G"]
        ),
    ]
    m = make_mission(g, agents, 2, sync={"A": ["at:depot"]}, envelope=envelope(["A"], 1, 2))
    p0 = joint_plan(m, 0, {"G": ["n0", "n0", "n0"], "A": [("n1", 0), ("n0", 0), ("n0", 2)]})
    p1 = joint_plan(m, 1, {"G": ["n0", "n1"], "A": [("n0", 0), ("n1", 0)]})
    ex = Executor(m, ScriptedPlanner({0: p0, 1: p1}))
    s1 = ex.step(ex.init())
    assert s1.records[-1].delivered == ("G",)
    assert [a.agent for a in ex.step(s1).records[-1].lost] == ["A"]  # undisturbed: lost
    options = ex.disturbance_options(s1)
    for evs in options.values():  # whatever is offered must be accepted
        for ev in evs:
            ex.step(s1, [ev])
    assert "A" not in options


def test_random_disturbances_never_crash_a_valid_run() -> None:
    # Line n0..n1. G: no energy. A: C=2, start 0, wait 1, +2 with G. τ^0: G n0 n0,
    # A (n0,0) (n0,2). Envelope: G and A at step 1, max_events 2. With level 1 both are
    # disturbed (each has exactly one option: to n1); G leaving makes A's wait 0 - 1 < 0.
    from syncguard.executor.sources import random_level, run_with

    g = line_graph(2)
    agents = [
        make_agent(g, "G", "n0", kind="ugv"),
        make_agent(g, "A", "n0", capacity=2, initial=0, wait_cost=1, rate=2, with_=["G"]),
    ]
    m = make_mission(g, agents, 1, envelope=envelope(["G", "A"], 1, 1, max_events=2))
    p0 = joint_plan(m, 0, {"G": ["n0", "n0"], "A": [("n0", 0), ("n0", 2)]})
    r = run_with(m, ScriptedPlanner({0: p0}), random_level(1.0, 0))
    assert len(r.records) == 2


def test_disturbance_options_match_the_envelope() -> None:
    # _error_mission at step 1: U intended n1 (no energy, road n0..n3, radius 1) → n0, n2;
    # E intended (n1, 4) (energy_loss 1) → (n0,0) (n0,1) (–,1) (n2,0) (n2,1); V is not in
    # the envelope. After one event (max_events 1) nothing is offered any more.
    m, planner = _error_mission()
    ex = Executor(m, planner)
    s0 = ex.init()
    options = ex.disturbance_options(s0)
    assert sorted(options) == ["E", "U"]
    assert [(e.to, e.energy_loss) for e in options["U"]] == [("n0", 0), ("n2", 0)]
    assert [(e.to, e.energy_loss) for e in options["E"]] == [
        ("n0", 0),
        ("n0", 1),
        (None, 1),
        ("n2", 0),
        ("n2", 1),
    ]
    s1 = ex.step(s0, [options["U"][0]])
    assert ex.disturbance_options(s1) == {}
