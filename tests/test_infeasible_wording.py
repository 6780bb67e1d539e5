"""How ``plan`` (and every "no plan" in a trace) says why a planning problem has no plan: a group
of the unsatisfiable core that cheap checks show impossible alone is reported with the reason
(hops vs the horizon, kinds, nodes, energy); "conflict between" only for two or more groups."""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bruteforce_planner import brute_force
from syncguard.cli.main import run
from syncguard.model import (
    Agent,
    AgentState,
    AtRegion,
    Energy,
    Graph,
    Mission,
    Recharge,
    TaskSite,
    WithAgent,
)
from syncguard.model.constraints import FrozenPrefix, PlanningProblem, SyncRequirement
from syncguard.planner import Infeasible, solve
from syncguard.planner.explain import dead_ends, why_alone
from test_planner_bruteforce import random_problem

EXAMPLES = Path(__file__).parent / "data" / "examples"
LINE = ("n0", "n1", "n2", "n3", "n4", "n5", "n6")
EDGES = tuple(itertools.pairwise(LINE))
DEPOT = frozenset({"n0"})


def mission(
    horizon: int,
    sites: tuple[TaskSite, ...],
    agents: tuple[Agent, ...] | None = None,
    sync: bool = False,
) -> Mission:
    """The line n0–n6; by default one uav U at n0 without energy (syncing at the depot n0)."""
    g = Graph(LINE, EDGES, {}, {"depot": DEPOT})
    team = agents or (Agent("U", "uav", "n0", frozenset(LINE)),)
    rules = {a.name: (AtRegion("depot", DEPOT),) for a in team} if sync else {}
    return Mission("line", horizon, g, team, rules, sites)


def why(problem: PlanningProblem) -> str:
    result = solve(problem)
    assert isinstance(result, Infeasible), result
    text = result.explanation(problem)
    assert text == result.explanation(problem)  # deterministic
    return text


def initial(m: Mission, *frozen: FrozenPrefix, sync: tuple[SyncRequirement, ...] = ()) -> str:
    return why(PlanningProblem(m, 0, m.initial_state(), m.tasks, frozen, sync))


def test_site_too_many_hops_away() -> None:
    m = mission(3, (TaskSite("far", frozenset({"n5", "n6"})),))
    assert initial(m) == (
        "no plan from step 0 within horizon 3: site far cannot be visited: it is 5 hops from "
        "the nearest agent that may visit it (U at n0); the horizon is 3"
    )


def test_nearest_allowed_agent_is_named_and_steps_left_after_step_0() -> None:
    # V is nearer but a ugv; the site is for uavs; at step 2, U is at n1 and 2 steps remain.
    team = (
        Agent("U", "uav", "n0", frozenset(LINE)),
        Agent("W", "uav", "n0", frozenset(LINE)),
        Agent("V", "ugv", "n5", frozenset(LINE)),
    )
    m = mission(4, (TaskSite("far", frozenset({"n6"}), frozenset({"uav"})),), team)
    start = (AgentState("n1"), AgentState("n0"), AgentState("n5"))
    problem = PlanningProblem(m, 2, start, m.tasks)
    assert why(problem) == (
        "no plan from step 2 within horizon 4: site far cannot be visited: it is 5 hops from "
        "the nearest agent that may visit it (U at n1 at step 2); 2 steps remain to the horizon 4"
    )


def test_no_agent_of_the_kinds() -> None:
    site = TaskSite("g", frozenset({"n1"}), frozenset({"ugv", "boat"}))
    m = mission(4, (TaskSite("ok", frozenset({"n1"})), site))
    assert initial(m) == (
        "no plan from step 0 within horizon 4: site g cannot be visited: it is for agents of "
        "kind boat or ugv and the team has none (kinds: uav)"
    )


def test_no_allowed_agent_may_enter_its_nodes() -> None:
    team = (Agent("U", "uav", "n0", frozenset(LINE[:4])),)
    m = mission(6, (TaskSite("end", frozenset({"n4", "n5", "n6"})),), team)
    assert initial(m) == (
        "no plan from step 0 within horizon 6: site end cannot be visited: no agent may enter "
        "its nodes (n4, n5, n6)"
    )
    kinds = (TaskSite("end", frozenset({"n4"}), frozenset({"uav"})),)
    assert initial(mission(6, kinds, team)).endswith(
        "site end cannot be visited: no agent of kind uav may enter its nodes (n4)"
    )


def test_site_cut_off_from_every_allowed_agent() -> None:
    team = (Agent("U", "uav", "n0", frozenset({"n0", "n1", "n3", "n4"})),)
    m = mission(6, (TaskSite("s", frozenset({"n4"})),), team)
    assert initial(m).endswith(
        "site s cannot be visited: no agent that may visit it (U at n0) has a path to its "
        "nodes (n4)"
    )


def test_energy_without_recharge() -> None:
    battery = Energy(capacity=3, initial=3, move_cost=1, wait_cost=0)
    team = (Agent("A1", "uav", "n0", frozenset(LINE), battery),)
    m = mission(6, (TaskSite("s2", frozenset({"n4"})),), team)
    assert initial(m) == (
        "no plan from step 0 within horizon 6: site s2 cannot be visited: A1 (at n0, 4 hops "
        "away) can make at most 3 moves with capacity 3 and no recharge"
    )


def test_energy_with_a_recharge_out_of_reach() -> None:
    # the charger at n6 is 6 hops away, the battery holds 2 moves of cost 2 (energy 5 of 6)
    battery = Energy(6, 5, move_cost=2, wait_cost=0, recharge=Recharge(2, frozenset({"n6"})))
    team = (Agent("A1", "uav", "n0", frozenset(LINE), battery),)
    m = mission(8, (TaskSite("s", frozenset({"n3"})),), team)
    assert initial(m).endswith(
        "site s cannot be visited: A1 (at n0, 3 hops away) can make at most 2 moves with "
        "energy 5 of capacity 6 and no recharge reachable"
    )


def test_energy_with_a_recharge_that_is_not_enough() -> None:
    # a charger at the start, but each wait gives 1 and the horizon is short
    battery = Energy(2, 1, move_cost=1, wait_cost=0, recharge=Recharge(1, frozenset({"n0"})))
    team = (Agent("A1", "uav", "n0", frozenset(LINE), battery),)
    m = mission(2, (TaskSite("s", frozenset({"n2"})),), team)
    assert initial(m).endswith(
        "site s cannot be visited: A1 (at n0, 2 hops away) cannot get there with energy 1 of "
        "capacity 2, even recharging wherever it could"
    )


def test_two_groups_are_a_conflict_between_them() -> None:
    far = TaskSite("far", frozenset({"n4"}))
    m = mission(4, (far,))
    hold = FrozenPrefix("U", 0, (AgentState("n0"), AgentState("n0")))
    assert initial(m, hold) == (
        "no plan from step 0 within horizon 4: conflict between site far and U's frozen prefix "
        "to step 1"
    )
    m = mission(4, (far,), sync=True)
    assert initial(m, sync=(SyncRequirement("U", 4),)) == (
        "no plan from step 0 within horizon 4: conflict between site far and sync requirement "
        "of U at step 4"
    )


def test_a_sync_requirement_out_of_reach() -> None:
    # U (at n3 at step 2) syncs at the depot n0 or with G, who never leaves n6; 1 step to go
    team = (
        Agent("U", "uav", "n0", frozenset(LINE)),
        Agent("G", "ugv", "n6", frozenset({"n6"})),
    )
    g = Graph(LINE, EDGES, {}, {"depot": DEPOT})
    rules = {"U": (AtRegion("depot", DEPOT), WithAgent("G"))}
    m = Mission("line", 6, g, team, rules, ())
    start = (AgentState("n3"), AgentState("n6"))
    problem = PlanningProblem(m, 2, start, (), (), (SyncRequirement("U", 3),))
    assert why(problem) == (
        "no plan from step 2 within horizon 6: sync requirement of U at step 3 cannot be met: "
        "U at n3 at step 2 can neither reach region depot (3 hops away) nor meet G (at n6) "
        "by step 3"
    )


def test_start_state_without_any_trajectory() -> None:
    battery = Energy(capacity=2, initial=2, move_cost=1, wait_cost=1)
    team = (Agent("U", "uav", "n0", frozenset(LINE), battery),)
    m = mission(4, (), team)
    assert initial(m) == (
        "no plan from step 0 within horizon 4: the start state itself admits no trajectory: "
        "U (at n0, energy 2; move cost 1, wait cost 1, no recharge) runs out of energy at step "
        "2 whatever it does; the horizon is 4"
    )


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


E3_WHY = (
    "no plan from step 0 within horizon 6: site far cannot be visited: U (at a, 3 hops away) "
    "can make at most 2 moves with capacity 2 and no recharge"
)


def test_plan_and_verify_say_it_for_the_example(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    e3 = str(EXAMPLES / "e3_no_energy.yaml")
    code, out, _ = cli(capsys, "plan", e3)
    assert code == 1 and E3_WHY in out
    code, out, _ = cli(capsys, "verify", e3, "--out-dir", str(tmp_path))
    assert code == 0
    assert f"plan: violated: {E3_WHY}" in out


# -- soundness: a reason is a proof --------------------------------------------------------


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**63 - 1))
def test_every_reason_given_is_true(seed: int) -> None:
    """On the brute-force tests' random problems: whenever a site or sync requirement gets a
    reason, that group alone (with the start state and dynamics) has no plan; whenever agents
    are said to run out of energy, the problem without any group has none."""
    problem = random_problem(seed)
    bare = dataclasses.replace(problem, sites=(), frozen=(), sync=())
    if dead_ends(problem):
        assert not brute_force(bare).feasible
    for site in problem.sites:
        if why_alone(problem, site) is not None:
            assert not brute_force(dataclasses.replace(bare, sites=(site,))).feasible, site
    for psi in problem.sync:
        if why_alone(problem, psi) is not None:
            assert not brute_force(dataclasses.replace(bare, sync=(psi,))).feasible, psi
