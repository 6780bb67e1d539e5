"""𝒪's canonical plan (docs/semantics.md, "The canonical plan") against every feasible plan.

The order's key is written here from the docs alone, not imported from the planner:

1. the objective (makespan or energy spent), least first;
2. lexicographically over the agents in scenario order, for each agent
   a. its waits, latest transition first: at ``t → t+1`` a wait (same node) comes before a move;
   b. then its nodes, steps ascending from ``k + 1``, by their index in the graph's node order.

Plans are listed by ``tests/bruteforce_planner.py:all_plans`` (an exhaustive search written from
docs/design.md); the hint rule is checked by hand-made cases.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import syncguard.planner.oracle as oracle
from bruteforce_planner import Joint, all_plans, as_states, joints_cost, to_joint
from syncguard.encodings import Z3Session
from syncguard.model import Agent, Energy, Graph, JointPlan, Mission, Recharge, TaskSite
from syncguard.model.constraints import PlanningProblem, check_solution
from syncguard.planner import Infeasible, Solution, solve
from syncguard.scenario import load_scenario
from test_planner_bruteforce import SEEDS, SETTINGS, random_problem

EXAMPLES = Path(__file__).parent / "data" / "examples"


def canonical_key(problem: PlanningProblem, joints: list[Joint]) -> tuple[object, ...]:
    """The documented order's key of a trajectory (smaller is earlier)."""
    makespan, energy = joints_cost(problem, joints)
    objective = makespan if problem.objective == "makespan" else energy
    order = {v: n for n, v in enumerate(problem.mission.graph.nodes)}
    lex: list[int] = []
    for i in range(len(problem.mission.agents)):
        nodes = [joint[i][0] for joint in joints]
        lex += [int(nodes[t] != nodes[t + 1]) for t in range(len(nodes) - 2, -1, -1)]
        lex += [order[v] for v in nodes[1:]]
    return (objective, tuple(lex))


def joints_of(plan: JointPlan) -> list[Joint]:
    return [to_joint(plan.at(t)) for t in range(plan.start, plan.end + 1)]


def first_plan(problem: PlanningProblem, plans: list[list[Joint]]) -> list[Joint]:
    """The unique first plan of the order (the key tells plans apart: energy follows nodes)."""
    keyed = sorted(plans, key=lambda j: canonical_key(problem, j))  # type: ignore[arg-type, return-value]
    if len(keyed) > 1:
        assert canonical_key(problem, keyed[0]) != canonical_key(problem, keyed[1]), (
            "two plans share a key: the order is not total"
        )
    return keyed[0]


def _check_canonical(problem: PlanningProblem) -> None:
    plans = all_plans(problem)
    if plans is None:
        return  # too many plans to list
    result = solve(problem, canonical=True)
    if not plans:
        assert isinstance(result, Infeasible), result
        return
    assert isinstance(result, Solution), result
    assert result.optimal
    check_solution(problem, result.plan)
    got = joints_of(result.plan)
    want = first_plan(problem, plans)
    assert got == want, (canonical_key(problem, got), canonical_key(problem, want))


@settings(SETTINGS, max_examples=400)
@given(SEEDS)
def test_makespan_plan_is_first_in_the_order(seed: int) -> None:
    _check_canonical(random_problem(seed, "makespan"))


@settings(SETTINGS, max_examples=300)
@given(SEEDS)
def test_energy_plan_is_first_in_the_order(seed: int) -> None:
    _check_canonical(random_problem(seed, "energy"))


# -- determinism: seeds and solver settings stand in for other z3 releases ------------------

SOLVER_SETTINGS: list[dict[str, object]] = [
    {},
    {"phase": "random"},
    {"phase": "always_true"},
    {"phase": "always_false", "random_seed": 7},
    {"random_seed": 12345, "phase": "caching"},
]


def _plans_under_settings(problem: PlanningProblem, monkeypatch: pytest.MonkeyPatch) -> set[str]:
    out = set()
    for seed in (0, 1, 42):
        for options in SOLVER_SETTINGS:
            monkeypatch.setattr(oracle, "Z3Session", functools.partial(Z3Session, options=options))
            result = solve(problem, seed=seed, canonical=True)
            assert isinstance(result, Solution) and result.optimal
            out.add(repr(joints_of(result.plan)))
    monkeypatch.undo()
    return out


@settings(SETTINGS, max_examples=40)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_same_plan_for_every_seed_and_solver_setting(seed: int, objective: str) -> None:
    problem = random_problem(seed, objective)
    if not isinstance(solve(problem, canonical=True), Solution):
        return
    with pytest.MonkeyPatch.context() as mp:
        assert len(_plans_under_settings(problem, mp)) == 1


def test_settings_change_the_non_canonical_plan_but_not_the_canonical(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The design example: equally optimal plans exist, and z3's choice among them moves with
    # its settings (as with its releases); the canonical plan does not.
    path = EXAMPLES / "design_fig2_demo.yaml"
    problem = PlanningProblem.initial(load_scenario(path).mission)
    assert len(_plans_under_settings(problem, monkeypatch)) == 1
    loose = set()
    for options in SOLVER_SETTINGS:
        monkeypatch.setattr(oracle, "Z3Session", functools.partial(Z3Session, options=options))
        result = solve(problem, canonical=False)
        assert isinstance(result, Solution)
        loose.add(repr(joints_of(result.plan)))
    assert len(loose) > 1, "the settings do not stand in for another release here"


# -- hand-made cases --------------------------------------------------------------------------


def _mission(
    nodes: tuple[str, ...],
    edges: tuple[tuple[str, str], ...],
    agents: tuple[Agent, ...],
    sites: tuple[TaskSite, ...],
    horizon: int,
) -> Mission:
    return Mission("hand", horizon, Graph(nodes, edges), agents, {}, sites)


def _nodes_of(plan: JointPlan, agent: str) -> list[str]:
    own = plan.project(agent)
    return [own.at(t).node for t in range(own.start, own.end + 1)]


def test_equal_plans_differ_only_in_the_tie_break() -> None:
    # A diamond a–b–d, a–c–d: U reaches the site d at step 2 through b or c, one move each.
    # b comes before c in the node order, so U goes through b.
    nodes = ("a", "b", "c", "d")
    edges = (("a", "b"), ("a", "c"), ("b", "d"), ("c", "d"))
    m = _mission(
        nodes,
        edges,
        (Agent("U", "uav", "a", frozenset(nodes)),),
        (TaskSite("s", frozenset({"d"})),),
        3,
    )
    result = solve(PlanningProblem.initial(m), canonical=True)
    assert isinstance(result, Solution)
    assert _nodes_of(result.plan, "U") == ["a", "b", "d", "d"]
    # the same graph with c listed before b: through c
    m2 = dataclasses.replace(m, graph=Graph(("a", "c", "b", "d"), edges))
    result = solve(PlanningProblem.initial(m2), canonical=True)
    assert isinstance(result, Solution)
    assert _nodes_of(result.plan, "U") == ["a", "c", "d", "d"]


def test_agent_done_early_waits_instead_of_wandering() -> None:
    # Line n0–n4, H = 6. The ugv A (on n0, n1 only) visits its site n1 at step 1; the uav B
    # needs until step 4 for n4. A has nothing left to do after step 1: it waits there (a
    # wait at a later step comes first: no back and forth), and B moves at once rather than
    # idling first and rushing later.
    nodes = ("n0", "n1", "n2", "n3", "n4")
    edges = (("n0", "n1"), ("n1", "n2"), ("n2", "n3"), ("n3", "n4"))
    agents = (
        Agent("A", "ugv", "n0", frozenset({"n0", "n1"})),
        Agent("B", "uav", "n0", frozenset(nodes)),
    )
    sites = (
        TaskSite("near", frozenset({"n1"}), frozenset({"ugv"})),
        TaskSite("far", frozenset({"n4"})),
    )
    m = _mission(nodes, edges, agents, sites, 6)
    result = solve(PlanningProblem.initial(m), canonical=True)
    assert isinstance(result, Solution) and result.value == 4
    assert _nodes_of(result.plan, "A") == ["n0", "n1", "n1", "n1", "n1", "n1", "n1"]
    assert _nodes_of(result.plan, "B") == ["n0", "n1", "n2", "n3", "n4", "n4", "n4"]


def test_uav_with_paid_waits_goes_back_to_recharge() -> None:
    # U pays 1 per wait except at the depot n0; after the site n2 at step 2 it cannot wait
    # out H = 8 away from the depot (4 quanta left), so it flies straight back and waits there.
    nodes = ("n0", "n1", "n2")
    edges = (("n0", "n1"), ("n1", "n2"))
    energy = Energy(6, 6, 1, 1, Recharge(1, frozenset({"n0"}), None))
    m = _mission(
        nodes,
        edges,
        (Agent("U", "uav", "n0", frozenset(nodes), energy),),
        (TaskSite("s", frozenset({"n2"})),),
        8,
    )
    problem = PlanningProblem.initial(m)
    _check_canonical(problem)
    result = solve(problem, canonical=True)
    assert isinstance(result, Solution)
    assert _nodes_of(result.plan, "U") == ["n0", "n1", "n2", "n1", "n0", "n0", "n0", "n0", "n0"]


def test_an_optimal_hint_is_kept_as_it_is() -> None:
    # The hint wanders (A moves n1 → n2 → n1 after its site) but finishes as early as any
    # plan: 𝒪 keeps it (the hint rule); without the hint 𝒪 gives the canonical plan.
    nodes = ("n0", "n1", "n2")
    edges = (("n0", "n1"), ("n1", "n2"))
    m = _mission(
        nodes,
        edges,
        (Agent("A", "uav", "n0", frozenset(nodes)),),
        (TaskSite("s", frozenset({"n1"})),),
        4,
    )
    wander = ["n0", "n1", "n2", "n1", "n1"]
    hint = JointPlan.from_states(0, ("A",), [as_states(((v, None),)) for v in wander])
    problem = dataclasses.replace(PlanningProblem.initial(m), hint=hint)
    result = solve(problem, canonical=True)
    assert isinstance(result, Solution) and result.plan == hint
    result = solve(dataclasses.replace(problem, hint=None), canonical=True)
    assert isinstance(result, Solution)
    assert _nodes_of(result.plan, "A") == ["n0", "n1", "n1", "n1", "n1"]


def test_a_hint_that_is_not_optimal_gives_the_canonical_plan() -> None:
    nodes = ("n0", "n1", "n2")
    edges = (("n0", "n1"), ("n1", "n2"))
    m = _mission(
        nodes,
        edges,
        (Agent("A", "uav", "n0", frozenset(nodes)),),
        (TaskSite("s", frozenset({"n1"})),),
        4,
    )
    late = ["n0", "n0", "n1", "n2", "n1"]  # visits the site at step 2; step 1 is possible
    hint = JointPlan.from_states(0, ("A",), [as_states(((v, None),)) for v in late])
    result = solve(dataclasses.replace(PlanningProblem.initial(m), hint=hint), canonical=True)
    assert isinstance(result, Solution) and result.value == 1
    assert _nodes_of(result.plan, "A") == ["n0", "n1", "n1", "n1", "n1"]


@settings(SETTINGS, max_examples=150)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_non_canonical_mode_is_still_optimal(seed: int, objective: str) -> None:
    problem = random_problem(seed, objective)
    a, b = solve(problem, canonical=True), solve(problem, canonical=False)
    assert type(a) is type(b)
    if isinstance(a, Solution):
        assert isinstance(b, Solution)
        assert a.value == b.value
        check_solution(problem, b.plan)
