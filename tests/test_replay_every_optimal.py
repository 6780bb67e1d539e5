"""Replaying traces of ``plans: every-optimal`` (docs/semantics.md, "The plan quantifier"): a
recorded plan must answer its problem *optimally*, a recorded recovery path must be one of the
step's shortest; a trace that records anything else is refused, under either quantifier."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from bruteforce_planner import all_plans, as_states, joints_cost
from syncguard.model import JointPlan, Recovery
from syncguard.model.constraints import PlanningProblem
from syncguard.scenario import load_scenario
from syncguard.verifier import PropertySpec, check, replay
from syncguard.verifier.replay import ReplayPlanner

ROOT = Path(__file__).resolve().parent.parent
E1 = ROOT / "tests/data/examples/e1_line_depot.yaml"
E2 = ROOT / "tests/data/examples/e2_rendezvous_alg1.yaml"  # 108 feasible τ^0, makespans 4-6


def _every_optimal_sync_trace():  # type: ignore[no-untyped-def]
    sc = load_scenario(E1)
    verdict = check(sc, PropertySpec("sync", agent="U", plans="every-optimal"))
    assert verdict.status == "violated" and verdict.trace is not None
    return sc, verdict.trace


def test_an_every_optimal_trace_replays_and_names_its_quantifier() -> None:
    sc, trace = _every_optimal_sync_trace()
    assert trace.spec.plans == "every-optimal"
    assert trace.to_data()["property"]["plans"] == "every-optimal"  # type: ignore[index]
    done = replay(trace, sc.mission, sc.sha256)
    assert done.confirmed, done.problems


def test_a_recovery_path_that_is_not_a_shortest_one_is_refused() -> None:
    sc, trace = _every_optimal_sync_trace()
    k, record = next((r.step, r) for r in trace.records if r.recoveries)
    rec = record.recoveries[0]
    # one step longer than Alg. 2's least n*: wait once more before rejoining
    longer = Recovery(rec.agent, rec.step, rec.n_star + 1, (rec.path[0], *rec.path))
    records = list(trace.records)
    records[k] = dataclasses.replace(record, recoveries=(longer,))
    tampered = dataclasses.replace(trace, records=tuple(records))
    done = replay(tampered, sc.mission, sc.sha256)
    assert not done.confirmed
    assert any("not shortest recovery paths" in p for p in done.problems), done.problems


def test_a_feasible_plan_that_is_not_optimal_is_refused() -> None:
    mission = load_scenario(E2).mission
    problem = PlanningProblem.initial(mission)
    plans = all_plans(problem)
    assert plans
    costs = [joints_cost(problem, p)[0] for p in plans]  # makespan
    worse = plans[costs.index(max(costs))]
    assert max(costs) > min(costs)
    plan = JointPlan.from_states(0, mission.agent_names, [as_states(j) for j in worse])
    checker = ReplayPlanner(mission, ())
    checker._check_optimal(0, problem, plan)
    assert checker.problems == [
        f"step 0: the recorded plan is not optimal (makespan {max(costs)}, 𝒪's optimum "
        f"{min(costs)})"
    ]
    best = plans[costs.index(min(costs))]
    ok = ReplayPlanner(mission, ())
    ok._check_optimal(
        0, problem, JointPlan.from_states(0, mission.agent_names, [as_states(j) for j in best])
    )
    assert ok.problems == []
