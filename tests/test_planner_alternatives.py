"""Every optimal plan (:func:`syncguard.planner.alternatives.optimal_plans`) against every
feasible plan.

The plans are listed by ``tests/bruteforce_planner.py:all_plans`` (an exhaustive search written
from docs/design.md); the optimal ones are those of least ``joints_cost``. The order of the
plans after the first is written here from the docstring of ``plan_key`` alone: for each agent
in scenario order its nodes (steps ascending, graph order), then the energy levels of the
agents with an energy record.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools

import pytest

import syncguard.planner.alternatives as alternatives
import syncguard.planner.oracle as oracle
from bruteforce_planner import Joint, Model, all_plans, as_states, joints_cost, to_joint
from syncguard.encodings import Answer, Z3Session
from syncguard.model import (
    Agent,
    Energy,
    Graph,
    InternalError,
    JointPlan,
    Mission,
    PlanError,
    Recharge,
    TaskSite,
)
from syncguard.model.constraints import FrozenPrefix, PlanningProblem, check_solution
from syncguard.planner import (
    Infeasible,
    OptimalPlans,
    Solution,
    TooManyPlans,
    Unknown,
    optimal_plans,
    plan_key,
    solve,
)
from test_planner_bruteforce import random_problem

LIMIT = 150
"""The random problems' limit: those with more optimal plans must give ``TooManyPlans``."""


def joints_of(plan: JointPlan) -> list[Joint]:
    return [to_joint(plan.at(t)) for t in range(plan.start, plan.end + 1)]


def documented_key(problem: PlanningProblem, joints: list[Joint]) -> tuple[int, ...]:
    order = {v: n for n, v in enumerate(problem.mission.graph.nodes)}
    agents = problem.mission.agents
    key = [order[joint[i][0]] for i in range(len(agents)) for joint in joints]
    for i, agent in enumerate(agents):
        if agent.energy is not None:
            key += [joint[i][1] for joint in joints]  # type: ignore[misc]
    return tuple(key)


def _costs(problem: PlanningProblem, plans: list[list[Joint]]) -> list[int]:
    """The objective of each plan: ``joints_cost``'s sums, with one transition model for all
    (``joints_cost`` rebuilds it per call, most of the time with thousands of plans)."""
    model = Model(problem.mission)
    out = []
    for joints in plans:
        if problem.objective == "energy":
            spent = [model.step_cost(a, b) for a, b in itertools.pairwise(joints)]
            out.append(sum(c for c in spent if c is not None))
            assert None not in spent
            continue
        visits = [
            next(
                t
                for t, joint in enumerate(joints, start=problem.step)
                if any(
                    node in s.nodes and (s.kinds is None or spec.kind in s.kinds)
                    for spec, (node, _) in zip(model.specs, joint, strict=True)
                )
            )
            for s in problem.sites
        ]
        out.append(max(visits, default=problem.step))
    if plans:  # spot check: the same as joints_cost
        n = len(plans) // 2
        assert out[n] == joints_cost(problem, plans[n])[problem.objective == "energy"]
    return out


def _check(problem: PlanningProblem) -> str:
    """Compare with the brute force; the kind of case, for the coverage check."""
    plans = all_plans(problem)
    if plans is None:
        return "too many to list"
    result = optimal_plans(problem, limit=LIMIT)
    if not plans:
        assert isinstance(result, Infeasible), result
        return "infeasible"
    costs = _costs(problem, plans)
    best = min(costs)
    want = {repr(j) for j, c in zip(plans, costs, strict=True) if c == best}
    if len(want) > LIMIT:
        assert result == TooManyPlans(LIMIT), result
        return "too many"
    assert isinstance(result, OptimalPlans), result
    assert result.objective == problem.objective
    assert result.value == best
    got = [joints_of(plan) for plan in result.plans]
    assert len({repr(j) for j in got}) == len(got), "a plan is listed twice"
    assert {repr(j) for j in got} == want
    first = solve(problem)
    assert isinstance(first, Solution)
    assert result.plans[0] == first.plan
    keys = [documented_key(problem, j) for j in got[1:]]
    assert keys == sorted(keys)
    assert [plan_key(problem, plan) for plan in result.plans[1:]] == keys
    for plan in result.plans:
        check_solution(problem, plan)
    return "one" if len(got) == 1 else "several"


def _check_seeds(objective: str, seeds: range) -> None:
    kinds: dict[str, int] = {}
    later = 0  # feasible problems that start after step 0 or freeze a prefix after the start
    for seed in seeds:
        problem = random_problem(seed, objective)
        try:
            kind = _check(problem)
        except AssertionError as exc:
            raise AssertionError(f"random_problem({seed}, {objective!r}): {exc}") from exc
        kinds[kind] = kinds.get(kind, 0) + 1
        if kind in {"one", "several", "too many"} and (
            problem.step > 0 or any(phi.first > problem.step for phi in problem.frozen)
        ):
            later += 1
    # the sample covers every case
    assert set(kinds) >= {"infeasible", "one", "several", "too many"}, kinds
    assert kinds["several"] >= 30, kinds
    assert later >= 10


def test_makespan_plans_are_the_brute_force_optima() -> None:
    _check_seeds("makespan", range(400))


def test_energy_plans_are_the_brute_force_optima() -> None:
    _check_seeds("energy", range(400))


# -- determinism: seeds and solver settings stand in for other z3 releases ------------------

SOLVER_SETTINGS: list[dict[str, object]] = [
    {},
    {"phase": "random"},
    {"phase": "always_true"},
    {"phase": "always_false", "random_seed": 7},
]


@pytest.mark.parametrize(
    ("seed", "objective"),
    [(2, "makespan"), (13, "makespan"), (37, "makespan"), (12, "energy"), (51, "energy")],
)
def test_same_plans_for_every_seed_and_solver_setting(
    seed: int, objective: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = random_problem(seed, objective)
    answers = set()
    for z3_seed in (0, 1, 42):
        for options in SOLVER_SETTINGS:
            session = functools.partial(Z3Session, options=options)
            monkeypatch.setattr(oracle, "Z3Session", session)
            monkeypatch.setattr(alternatives, "Z3Session", session)
            result = optimal_plans(problem, seed=z3_seed)
            assert isinstance(result, OptimalPlans) and len(result.plans) > 2
            answers.add(result)
    assert len(answers) == 1


# -- hand-made cases --------------------------------------------------------------------------

LINE = ("n0", "n1", "n2")
LINE_EDGES = (("n0", "n1"), ("n1", "n2"))


def _line_problem(horizon: int, energy: Energy | None = None) -> PlanningProblem:
    """One uav on n0–n1–n2 with the site n1: it is there at step 1, then free to wander."""
    m = Mission(
        "hand",
        horizon,
        Graph(LINE, LINE_EDGES),
        (Agent("A", "uav", "n0", frozenset(LINE), energy),),
        {},
        (TaskSite("s", frozenset({"n1"})),),
    )
    return PlanningProblem.initial(m)


def _plan(nodes: list[str]) -> JointPlan:
    return JointPlan.from_states(0, ("A",), [as_states(((v, None),)) for v in nodes])


def test_a_free_agent_has_every_wander_after_its_site() -> None:
    # after n1 at step 1, each of the 3 later steps may go to any neighbour or stay: from n1
    # three choices, from n0 or n2 two
    result = optimal_plans(_line_problem(3))
    assert isinstance(result, OptimalPlans) and result.value == 1
    nodes = [[plan.at(t)[0].node for t in range(4)] for plan in result.plans]
    assert nodes[0] == ["n0", "n1", "n1", "n1"]
    assert len(nodes) == 7
    assert nodes[1:] == sorted(nodes[1:], key=lambda ns: [LINE.index(v) for v in ns])
    assert all(ns[1] == "n1" for ns in nodes)


def test_the_limit_stops_the_enumeration() -> None:
    problem = _line_problem(3)
    assert optimal_plans(problem, limit=3) == TooManyPlans(3)
    assert optimal_plans(problem, limit=6) == TooManyPlans(6)
    result = optimal_plans(problem, limit=7)
    assert isinstance(result, OptimalPlans) and len(result.plans) == 7
    assert optimal_plans(problem, limit=1) == TooManyPlans(1)
    with pytest.raises(ValueError, match="limit"):
        optimal_plans(problem, limit=0)


def test_an_optimal_hint_comes_first() -> None:
    wander = _plan(["n0", "n1", "n2", "n1", "n1"])
    problem = dataclasses.replace(_line_problem(4), hint=wander)
    result = optimal_plans(problem)
    assert isinstance(result, OptimalPlans)
    assert result.plans[0] == wander
    canonical = solve(dataclasses.replace(problem, hint=None))
    assert isinstance(canonical, Solution)
    assert canonical.plan in result.plans[1:]
    without = optimal_plans(dataclasses.replace(problem, hint=None))
    assert isinstance(without, OptimalPlans)
    assert set(without.plans) == set(result.plans)


def test_energy_is_part_of_the_plans() -> None:
    # a move costs 1 of 3 and a wait nothing: the energy optima move once, to n1, at step 1,
    # 2 or 3 (each is a different plan); under makespan every wander is optimal (three moves
    # at most: the battery suffices for all)
    energy = Energy(3, 3, 1, 0, None)
    problem = _line_problem(3, energy)
    result = optimal_plans(dataclasses.replace(problem, objective="energy"))
    assert isinstance(result, OptimalPlans) and result.value == 1
    assert [joints_of(plan) for plan in result.plans] == [
        [(("n0", 3),), (("n1", 2),), (("n1", 2),), (("n1", 2),)],  # canonical: moves early
        [(("n0", 3),), (("n0", 3),), (("n0", 3),), (("n1", 2),)],
        [(("n0", 3),), (("n0", 3),), (("n1", 2),), (("n1", 2),)],
    ]
    result = optimal_plans(problem)
    assert isinstance(result, OptimalPlans)
    assert len(result.plans) == 7
    for plan in result.plans:
        check_solution(problem, plan)


def test_a_pinned_plan_is_the_only_one() -> None:
    problem = _line_problem(2)
    phi = FrozenPrefix("A", 0, tuple(as_states(((v, None),))[0] for v in ["n0", "n1", "n2"]))
    result = optimal_plans(dataclasses.replace(problem, frozen=(phi,)))
    assert isinstance(result, OptimalPlans)
    assert [joints_of(plan) for plan in result.plans] == [
        [(("n0", None),), (("n1", None),), (("n2", None),)]
    ]


def test_infeasible_passes_through() -> None:
    problem = _line_problem(0)  # the site n1 is out of reach at step 0
    assert isinstance(optimal_plans(problem), Infeasible)


# -- budgets and internal errors --------------------------------------------------------------


def test_a_plan_not_proven_optimal_is_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    problem = _line_problem(3)
    real = solve(problem)
    assert isinstance(real, Solution)
    monkeypatch.setattr(
        alternatives, "solve", lambda *a, **k: dataclasses.replace(real, optimal=False)
    )
    result = optimal_plans(problem)
    assert isinstance(result, Unknown) and "budget" in result.reason


class _GivesUp(Z3Session):
    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        self.last_reason = "canceled"
        return Answer("unknown", "canceled")


def test_a_query_without_answer_is_unknown(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(alternatives, "Z3Session", _GivesUp)
    result = optimal_plans(_line_problem(3))
    assert isinstance(result, Unknown) and result.reason == "canceled"
    assert result.stats.solver_calls >= 2  # solve's calls are counted too


def test_an_invalid_plan_is_an_internal_error(monkeypatch: pytest.MonkeyPatch) -> None:
    problem = _line_problem(3)
    real = solve(problem)
    monkeypatch.setattr(alternatives, "solve", lambda *a, **k: real)

    def broken(problem: PlanningProblem, plan: JointPlan) -> None:
        raise PlanError("broken")

    monkeypatch.setattr(alternatives, "check_solution", broken)
    with pytest.raises(InternalError, match="invalid plan"):
        optimal_plans(problem)


def test_a_plan_off_the_optimum_is_an_internal_error(monkeypatch: pytest.MonkeyPatch) -> None:
    problem = _line_problem(3)
    real = solve(problem)
    assert isinstance(real, Solution)
    monkeypatch.setattr(alternatives, "makespan", lambda problem, plan: real.value + 1)
    with pytest.raises(InternalError, match="optimum"):
        optimal_plans(problem)


def _class_of(problem: PlanningProblem, joints: list[Joint], fold: frozenset[str]) -> str:
    """What tells folded classes apart (``optimal_plans``' docstring): every unfolded agent's
    whole part, energies included, and each folded agent's part up to step k + 1."""
    names = problem.mission.agent_names
    last = 1  # joints are listed from the problem's step
    return repr(
        tuple(
            tuple(joint[i] for joint in (joints[: last + 1] if name in fold else joints))
            for i, name in enumerate(names)
        )
    )


def _check_folded(problem: PlanningProblem, fold: frozenset[str]) -> bool:
    """One plan per class of the brute force's optimal plans; False if too many to list."""
    plans = all_plans(problem)
    if plans is None or not plans:
        return False
    costs = _costs(problem, plans)
    best = min(costs)
    want = {_class_of(problem, j, fold) for j, c in zip(plans, costs, strict=True) if c == best}
    if len(want) > LIMIT:
        return False
    result = optimal_plans(problem, limit=LIMIT, fold=fold)
    assert isinstance(result, OptimalPlans), result
    got = [_class_of(problem, joints_of(plan), fold) for plan in result.plans]
    assert len(set(got)) == len(got), "a class is listed twice"
    assert set(got) == want
    return len(want) > 1


def test_a_partner_recharging_with_a_folded_agent_keeps_its_classes() -> None:
    # A (battery 1, a move costs 1, recharge 1 on C's node) must reach n1 by step 1; C is
    # folded after step 1. A's levels after n1 depend on where C's tail goes: if C stays on
    # n1 A may recharge there, if C leaves it cannot. Those are different classes (A's part
    # differs), even though the positions the clause blocks on are the same.
    with_c = Recharge(1, with_agents=("C",))
    m = Mission(
        "hand",
        3,
        Graph(LINE, LINE_EDGES),
        (
            Agent("A", "uav", "n0", frozenset(LINE), Energy(1, 1, 1, 1, with_c)),
            Agent("C", "ugv", "n1", frozenset(LINE), None),
        ),
        {},
        (TaskSite("s", frozenset({"n1"}), frozenset({"uav"})),),
    )
    problem = PlanningProblem.initial(m)
    assert _check_folded(problem, frozenset({"C"}))


def test_folded_classes_are_the_brute_force_classes() -> None:
    several = 0
    for seed in range(120):
        problem = random_problem(seed, "makespan" if seed % 2 else "energy")
        names = problem.mission.agent_names
        fold = frozenset(names[seed % len(names) :: 2])  # every other agent, from a seed's
        try:
            several += _check_folded(problem, fold)
        except AssertionError as exc:
            raise AssertionError(f"random_problem({seed}), fold {sorted(fold)}: {exc}") from exc
    assert several >= 20
