"""The Fig. 2 storyline of the paper (case_studies/fig2_demo), step by step.

Map (see the scenario's header): A1 flies D0 n1 n2 n3 D3 n5 (north), A2 D0 e1 D1 e3 D2 e5
(south); the depots D0..D3 are the UAVs' only sync states (they meet the road only there).
Both sites are 5 hops away along the only paths, so every makespan-optimal τ^0 is, for the
UAVs, on steps 0..5:

    step:  0   1   2   3   4   5
    A1  :  D0  n1  n2  n3  D3  n5
    A2  :  D0  e1  D1  e3  D2  e5

Energies (capacity 6, move 1, wait 1, +3 for a wait at a depot or on G): 6 5 4 3 2 1 for both.
Storyline: step 0 all in sync; step 1 no UAV in sync; step 2 A2 is planned onto depot D1 but
the schedule pushes it one hop ahead to e3 (intended D1/e4, actual e3/e4), so it misses the
sync; its eigen plan has e3/e3 at step 3, and waiting at e3 gives 4 − 1 = 3 ≥ 3, so Alg. 2
rejoins in n* = 1; step 4 A1 is at D3 and A2 at D2: everyone in sync again. Task time 5.
"""

from __future__ import annotations

from pathlib import Path

from syncguard.executor import PlanRequest, PlanResponse, Run, run
from syncguard.model import AgentState, JointPlan, Mission
from syncguard.planner import SyncPlanner
from syncguard.scenario import load_scenario

SCENARIO = Path(__file__).parents[1] / "case_studies" / "fig2_demo" / "scenario.yaml"

# A hand-made τ^0 to the horizon 8 (after step 5 the UAVs return to a depot and recharge).
G = ["D0", "r1", "r2", "r3", "r4", "r4", "r4", "r4", "r4"]
A1 = ["D0", "n1", "n2", "n3", "D3", "n5", "D3", "D3", "D3"]
A2 = ["D0", "e1", "D1", "e3", "D2", "e5", "D2", "D2", "D2"]
E1 = [6, 5, 4, 3, 2, 1, 0, 3, 6]  # waits at D3 recharge: 0 → 3 → 6
E2 = [6, 5, 4, 3, 2, 1, 0, 3, 6]


def plan0(mission: Mission) -> JointPlan:
    states = [
        (AgentState(g), AgentState(a1, e1), AgentState(a2, e2))
        for g, a1, a2, e1, e2 in zip(G, A1, A2, E1, E2, strict=True)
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


def assert_storyline(result: Run) -> None:
    recs = result.records
    assert recs[0].synced == ("G", "A1", "A2")  # step 0: everyone in sync
    assert recs[1].synced == ("G",)  # step 1: no UAV in sync
    (dist,) = recs[2].disturbances  # step 2: A2 misses its sync at D1
    assert (dist.event.agent, dist.intended, dist.actual) == (
        "A2",
        AgentState("D1", 4),
        AgentState("e3", 4),
    )
    assert recs[2].synced == ("G",)
    (rec,) = recs[2].recoveries
    assert (rec.agent, rec.n_star, rec.path) == (
        "A2",
        1,
        (AgentState("e3", 4), AgentState("e3", 3)),
    )
    assert recs[3].realized[2] == AgentState("e3", 3)  # back on its eigen plan
    assert recs[3].synced == ("G",)
    assert recs[4].synced == ("G", "A1", "A2")  # step 4: everyone syncs again
    assert recs[4].delivered == ("G", "A1", "A2")
    assert recs[4].realized[1:] == (AgentState("D3", 2), AgentState("D2", 2))
    assert ("north", "A1") in recs[5].satisfied and ("south", "A2") in recs[5].satisfied
    assert result.outcome.task_time == 5
    assert not result.outcome.aborted


def test_fig2_storyline_with_a_scripted_plan() -> None:
    mission = load_scenario(SCENARIO).mission
    planner = KeepPlan()
    result = run(mission, planner)  # the scenario's schedule: A2 pushed to e3 at step 2
    assert_storyline(result)
    # the planner saw A2's believed state at step 2 (D1), not where it really was
    at_step2 = next(r for r in planner.requests if r.step == 2)
    assert at_step2.estimate[2] == AgentState("D1", 4)
    assert at_step2.in_sync == frozenset({"G"})


def test_fig2_storyline_with_the_real_planner() -> None:
    mission = load_scenario(SCENARIO).mission
    result = run(mission, SyncPlanner(mission))
    assert_storyline(result)
    # the optimal τ^0 follows the corridors (makespan 5)
    plan = result.records[0].plan
    assert plan is not None
    assert [plan.project("A1").at(k).node for k in range(6)] == A1[:6]
    assert [plan.project("A2").at(k).node for k in range(6)] == A2[:6]


def test_fig2_without_disturbance_has_no_recovery() -> None:
    mission = load_scenario(SCENARIO).mission
    result = run(mission, KeepPlan(), [])
    assert all(not r.recoveries and not r.disturbances for r in result.records)
    assert result.records[2].synced == ("G", "A2")  # A2 syncs at D1 as planned
    assert result.outcome.task_time == 5


def test_fig2_checks_give_their_expected_verdicts(tmp_path: Path) -> None:
    """`verify` on the case study: every `check:` entry matches its `expect` (exit 0), and the
    four violations come with traces that replay."""
    from syncguard.cli.main import run as cli

    assert cli(["verify", str(SCENARIO), "--out-dir", str(tmp_path), "--format", "json"]) == 0
    traces = sorted(tmp_path.glob("*.trace.json"))
    assert len(traces) == 4
    for trace in traces:
        assert cli(["trace", "replay", str(trace), "--scenario", str(SCENARIO)]) == 0
