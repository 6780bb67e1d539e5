"""A planner with cached answers: per problem in one planner, per process for 𝒪's final ones.

𝒪 is a function of its planning problem (and seed), so a question asked twice needs the solver
once: the verifier's search asks the same question from many branches, and the checks of one
``verify`` run share a worker process.
"""

from __future__ import annotations

from syncguard.model import Mission, PlanRequest, PlanResponse
from syncguard.model.constraints import PlanningProblem
from syncguard.planner.algorithms import planning_problem
from syncguard.planner.oracle import Infeasible, Result, Solution, Unknown, solve
from syncguard.planner.planner import SyncPlanner, response_of

_ANSWERS: dict[tuple[PlanningProblem, int, bool], Solution | Infeasible] = {}
_ANSWERS_MAX = 50_000


def solve_once(
    problem: PlanningProblem, *, seed: int, timeout_ms: int | None, canonical: bool = False
) -> Result:
    """𝒪's answer to ``problem``, solved once per process.

    𝒪 is a function of its problem (and seed), so the checks of one ``verify`` run — which share
    a worker process — ask z3 for τ^0 once instead of once per check. Only final answers are
    kept (an optimal plan, or infeasibility): an answer cut short by a budget depends on the
    budget, not only on the problem. ``canonical`` is :func:`solve`'s (part of the key).
    """
    key = (problem, seed, canonical)
    found = _ANSWERS.get(key)
    if found is not None:
        return found
    result = solve(problem, seed=seed, timeout_ms=timeout_ms, canonical=canonical)
    if isinstance(result, Infeasible) or (isinstance(result, Solution) and result.optimal):
        if len(_ANSWERS) >= _ANSWERS_MAX:
            _ANSWERS.clear()
        _ANSWERS[key] = result
    return result


class CachingPlanner:
    """A :class:`SyncPlanner` whose answers are cached by planning problem (and 𝒪's final
    answers by :func:`solve_once`)."""

    def __init__(self, mission: Mission, *, timeout_ms: int | None = None) -> None:
        self.inner = SyncPlanner(mission, timeout_ms=timeout_ms)
        self.cache: dict[object, PlanResponse] = {}
        self.hits = 0
        self.unknown = 0  # calls the solver could not answer

    @property
    def solver_calls(self) -> int:
        return len(self.cache)

    def plan(self, request: PlanRequest) -> PlanResponse:
        problem = planning_problem(request)
        found = self.cache.get(problem)
        if found is not None:
            self.hits += 1
            return found
        result = solve_once(
            problem, seed=self.inner.mission.planner.seed, timeout_ms=self.inner.timeout_ms
        )
        if isinstance(result, Unknown):
            self.unknown += 1
        response = self.cache[problem] = response_of(problem, result)
        return response


__all__ = ["CachingPlanner", "solve_once"]
