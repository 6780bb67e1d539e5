"""The Fig. 2 storyline of the paper, run through the executor with a scripted plan.

The plan τ^0 (hand-made, valid for the scenario; H = 12):

    step:  0    1    2    3    4    5    6    7    8    9    10   11   12
    G   : 0,1  0,1  1,1  1,1  1,1  1,1  2,1  3,1  4,1  4,1  4,1  4,1  4,1
    A1  : 0,1  0,2  0,2  1,2  1,1  1,1  2,1  3,1  4,1  4,2  4,1  4,1  4,1
    A2  : 0,1  1,1  1,1  1,0  1,1  1,1  2,1  3,1  4,1  5,1  5,0  5,1  5,1

Depots are 0,1 and 5,1; a UAV is in sync at a depot or on G. So: step 0 everyone in sync;
step 1 no UAV in sync (A1 at 0,2, A2 at 1,1 while G still waits at 0,1); step 2 A2 is planned
to meet G at 1,1, but the schedule pushes it to 1,0 (one hop), so it misses the sync and
recovers in n* = 1 (waiting at 1,0: energy 6 → 5 = planned 5); step 4 all three meet at 1,1.
"""

from __future__ import annotations

from pathlib import Path

from syncguard.executor import PlanRequest, PlanResponse, run
from syncguard.model import AgentState, JointPlan, Mission
from syncguard.scenario import load_scenario

SCENARIO = Path(__file__).parents[1] / "case_studies" / "fig2_demo" / "scenario.yaml"

G = ["0,1", "0,1", "1,1", "1,1", "1,1", "1,1", "2,1", "3,1", "4,1", "4,1", "4,1", "4,1", "4,1"]
A1 = ["0,1", "0,2", "0,2", "1,2", "1,1", "1,1", "2,1", "3,1", "4,1", "4,2", "4,1", "4,1", "4,1"]
A2 = ["0,1", "1,1", "1,1", "1,0", "1,1", "1,1", "2,1", "3,1", "4,1", "5,1", "5,0", "5,1", "5,1"]
# Energies worked out from DESIGN §2 (capacity 8, move 1, wait 1, +3 for a wait at a depot or
# on G when G is there at both ends, capped at 8). A2's wait at 1,1 in step 2 pays 1: G was
# still at 0,1 at step 1. Both UAVs recharge on G at step 5 (+3) and A1 again at 4,1.
E_A1 = [8, 7, 6, 5, 4, 7, 6, 5, 4, 3, 2, 5, 8]
E_A2 = [8, 7, 6, 5, 4, 7, 6, 5, 4, 3, 2, 1, 4]


def plan0(mission: Mission) -> JointPlan:
    states = [
        (AgentState(g), AgentState(a1, e1), AgentState(a2, e2))
        for g, a1, a2, e1, e2 in zip(G, A1, A2, E_A1, E_A2, strict=True)
    ]
    return JointPlan.from_states(0, mission.agent_names, states)


class KeepPlan:
    """τ^0 at step 0; afterwards the previous plan's tail (it stays valid in this story)."""

    def __init__(self) -> None:
        self.requests: list[PlanRequest] = []

    def plan(self, request: PlanRequest) -> PlanResponse:
        self.requests.append(request)
        if request.previous is None:
            return PlanResponse(plan0(request.mission))
        prev, k = request.previous, request.step
        states = [prev.at(t) for t in range(k, prev.end + 1)]
        return PlanResponse(JointPlan.from_states(k, prev.agents, states))


def test_fig2_storyline_step_by_step() -> None:
    scenario = load_scenario(SCENARIO)
    mission = scenario.mission
    assert mission.agent_names == ("G", "A1", "A2")
    planner = KeepPlan()
    result = run(mission, planner)  # the scenario's schedule: A2 pushed to 2,1 at step 2
    recs = result.records

    assert recs[0].synced == ("G", "A1", "A2")  # step 0: everyone in sync
    assert recs[1].synced == ("G",)  # step 1: no UAV in sync
    # step 2: A2 was to sync on G at 1,1; the disturbance put it at 2,1 instead
    (dist,) = recs[2].disturbances
    assert (dist.event.agent, dist.intended, dist.actual) == (
        "A2",
        AgentState("1,1", 6),
        AgentState("1,0", 6),
    )
    assert recs[2].synced == ("G",)
    (rec,) = recs[2].recoveries
    assert (rec.agent, rec.n_star) == ("A2", 1)
    assert rec.path == (AgentState("1,0", 6), AgentState("1,0", 5))
    assert ("s1", "A2") in recs[2].satisfied  # pushed onto s1 a step early
    assert recs[3].realized[2] == AgentState("1,0", 5)  # back on its eigen plan
    assert "s1" not in recs[3].confirmed  # A2 is out of sync: nobody knows yet
    assert recs[3].synced == ("G",)
    # step 4: everyone syncs again on G at 2,1; A2 uploads s1
    assert recs[4].synced == ("G", "A1", "A2")
    assert {u.agent: u.sites for u in recs[4].uploads}["A2"] == ("s1",)
    assert "s1" in recs[4].confirmed
    assert recs[4].delivered == ("G", "A1", "A2")
    # the planner saw A2's believed state (1,1 at step 2), not where it really was
    at_step2 = next(r for r in planner.requests if r.step == 2)
    assert at_step2.estimate[2] == AgentState("1,1", 6)
    assert at_step2.in_sync == frozenset({"G"})
    # the rest of the run: s2 at step 9 (A1), s3 (added at step 6) at step 10 (A2)
    assert ("s2", "A1") in recs[9].satisfied
    assert ("s3", "A2") in recs[10].satisfied
    assert result.outcome.task_time == 10
    assert not result.outcome.aborted


def test_fig2_without_disturbance_has_no_recovery() -> None:
    mission = load_scenario(SCENARIO).mission
    result = run(mission, KeepPlan(), [])
    assert all(not r.recoveries and not r.disturbances for r in result.records)
    assert result.records[2].synced == ("G", "A2")  # A2 meets G at 1,1 as planned
    assert ("s1", "A2") in result.records[3].satisfied
    assert result.outcome.task_time == 10
