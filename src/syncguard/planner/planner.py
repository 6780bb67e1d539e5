"""The sync-constrained planner: Algorithm 1 or 3 around the constraint solver 𝒪."""

from __future__ import annotations

from syncguard.model import Mission, PlanRequest, PlanResponse
from syncguard.model.constraints import PlanningProblem
from syncguard.planner.algorithms import planning_problem
from syncguard.planner.oracle import Infeasible, Result, Solution, solve


class SyncPlanner:
    """A :class:`~syncguard.executor.Planner` backed by the z3 encodings.

    Deterministic: a request is answered from the request alone (a fresh solver per call,
    seeded by the mission's planner seed), so the same request always gets the same plan.

    Parameters
    ----------
    mission
        The mission (its ``planner`` settings choose the algorithm, objective and seed).
    timeout_ms
        Per-query budget handed to z3 (see the verifier for hard stops).
    """

    def __init__(self, mission: Mission, *, timeout_ms: int | None = None) -> None:
        self.mission = mission
        self.timeout_ms = timeout_ms
        self.calls: list[tuple[PlanningProblem, Result]] = []

    def solve(self, request: PlanRequest) -> tuple[PlanningProblem, Result]:
        """The planning problem Alg. 1/3 builds for ``request`` and 𝒪's answer."""
        problem = planning_problem(request)
        result = solve(problem, seed=self.mission.planner.seed, timeout_ms=self.timeout_ms)
        self.calls.append((problem, result))
        return problem, result

    def plan(self, request: PlanRequest) -> PlanResponse:
        return response_of(*self.solve(request))


def response_of(problem: PlanningProblem, result: Result) -> PlanResponse:
    """The executor's answer for 𝒪's ``result`` on ``problem``: the plan, or why there is none."""
    if isinstance(result, Solution):
        return PlanResponse(result.plan)
    if isinstance(result, Infeasible):
        return PlanResponse(None, result.explanation(problem))
    return PlanResponse(None, f"solver gave no answer: {result.reason}")
