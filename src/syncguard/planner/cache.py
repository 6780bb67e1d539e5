"""A planner with cached answers: per problem in one planner, per process for 𝒪's final ones.

𝒪 is a function of its planning problem (and seed), so a question asked twice needs the solver
once: the verifier's search asks the same question from many branches, and the checks of one
``verify`` run share a worker process.
"""

from __future__ import annotations

from dataclasses import replace

from syncguard.model import (
    AtRegion,
    InRange,
    InternalError,
    JointPlan,
    Mission,
    PlanRequest,
    PlanResponse,
    Relay,
    SyncClause,
    WithAgent,
)
from syncguard.model.constraints import PlanningProblem
from syncguard.model.exceptions import BudgetExceeded
from syncguard.planner import store
from syncguard.planner.algorithms import planning_problem
from syncguard.planner.alternatives import OptimalPlans, TooManyPlans, optimal_plans
from syncguard.planner.oracle import Infeasible, Result, Solution, Unknown, solve
from syncguard.planner.planner import SyncPlanner, response_of

_ANSWERS: dict[tuple[PlanningProblem, int, bool], Solution | Infeasible] = {}
_ANSWERS_MAX = 50_000

_OPTIMAL: dict[
    tuple[PlanningProblem, int, frozenset[str]], OptimalPlans | TooManyPlans | Infeasible
] = {}
"""Every optimal plan of a problem (``plans: every-optimal``), listed once per process: the
planners of a search's parts (one each) share the listings."""

MAX_OPTIMAL_PLANS = 1000
"""How many optimal plans one planning call may have under ``plans: every-optimal`` before the
check gives up (unknown, with the reason): listing them is the cost of that quantifier."""


def solve_once(
    problem: PlanningProblem, *, seed: int, timeout_ms: int | None, canonical: bool = True
) -> Result:
    """𝒪's answer to ``problem``, solved once per process.

    𝒪 is a function of its problem (and seed), so the checks of one ``verify`` run — which share
    a worker process — ask z3 for τ^0 once instead of once per check. Only final answers are
    kept (an optimal plan, or infeasibility): an answer cut short by a budget depends on the
    budget, not only on the problem. ``canonical`` is :func:`solve`'s (part of the key).

    With a persistent store configured (:mod:`syncguard.planner.store`), final answers are also
    read from and written to it, so other processes and later runs share them.
    """
    key = (problem, seed, canonical)
    found = _ANSWERS.get(key)
    if found is not None:
        return found
    disk = store.active()
    stored = None if disk is None else disk.get(problem, seed=seed, canonical=canonical)
    if stored is not None:
        result: Result = stored
    else:
        result = solve(problem, seed=seed, timeout_ms=timeout_ms, canonical=canonical)
    if isinstance(result, Infeasible) or (isinstance(result, Solution) and result.optimal):
        if len(_ANSWERS) >= _ANSWERS_MAX:
            _ANSWERS.clear()
        _ANSWERS[key] = result
        if disk is not None and stored is None:
            disk.put(problem, result, seed=seed, canonical=canonical)
    return result


def free_tail_agents(mission: Mission) -> frozenset[str]:
    """The agents whose part of a plan made at step ``k`` is read, after step ``k + 1``, only if
    the planning call of step ``k + 1`` finds no plan (docs/semantics.md, "The plan quantifier").

    Such an agent is always in sync (so it uploads and receives the new plan at ``k + 1``),
    outside the disturbance envelope and without a recharge partner (so it never leaves its
    plan), and no agent's sync rule names it (so Φ and Ψ of ``k + 1`` never read where it is;
    a relay clause names every agent, since a chain may pass through any of them);
    and the planner is called at every step. The paper's UGV of Fig. 2, riding its road on a
    permanent link, is one: its optimal routes after the next step are thousands of choices
    that nothing reads unless a replan fails.
    """
    if mission.planner.replan_every != 1:
        return frozenset()
    env = mission.envelope
    disturbed = set() if env is None else set(env.agents)
    named = {
        clause.agent
        for name, rule in mission.sync.items()
        for clause in rule
        if isinstance(clause, WithAgent | InRange) and _reads_partner(mission, name, rule, clause)
    }
    if any(
        isinstance(clause, Relay) and _relay_reads(mission, name, rule)
        for name, rule in mission.sync.items()
        for clause in rule
    ):
        named |= set(mission.agent_names)  # a relay chain may pass through any agent
    return frozenset(
        a.name
        for a in mission.agents
        if mission.always_in_sync(a.name)
        and a.name not in disturbed
        and a.name not in named
        and not a.recharge_partners
    )


def _reads_partner(
    mission: Mission, name: str, rule: tuple[SyncClause, ...], clause: WithAgent | InRange
) -> bool:
    """Whether ``name``'s sync rule can depend on where ``clause``'s partner is: a
    ``with: partner`` clause is redundant where every node the two can share already syncs
    ``name`` by an ``at:`` clause of the same rule (Fig. 2's UAVs meet their UGV only at
    depots); a range link likewise where every node of ``name`` with a node of the partner in
    range is covered."""
    mine = mission.agent(name).nodes
    theirs = mission.agent(clause.agent).nodes
    covered: set[str] = set()
    for other in rule:
        if isinstance(other, AtRegion):
            covered |= other.nodes
    if isinstance(clause, WithAgent):
        return not (mine & theirs) <= covered
    # the first node found ends the scan (the nodes in range are computed only up to it)
    return any(not theirs.isdisjoint(mission.reach(clause, u)) for u in mine - covered)


def _relay_reads(mission: Mission, name: str, rule: tuple[SyncClause, ...]) -> bool:
    """Whether a relay clause of ``name``'s rule can depend on where the other agents are: not
    where every node ``name`` may hold already syncs it by an ``at:`` clause of the rule."""
    covered: set[str] = set()
    for other in rule:
        if isinstance(other, AtRegion):
            covered |= other.nodes
    return not mission.agent(name).nodes <= covered


class CachingPlanner:
    """A :class:`SyncPlanner` whose answers are cached by planning problem (and 𝒪's final
    answers by :func:`solve_once`)."""

    def __init__(self, mission: Mission, *, timeout_ms: int | None = None) -> None:
        self.inner = SyncPlanner(mission, timeout_ms=timeout_ms)
        self.cache: dict[object, PlanResponse] = {}
        self.every: dict[PlanningProblem, tuple[PlanResponse, ...]] = {}
        self.choice_points = 0  # planning problems with more than one optimal plan
        self.free_tails: frozenset[str] = frozenset()
        """Agents whose plan after the next step ``answers`` folds (:func:`free_tail_agents`;
        empty: every optimal plan is its own answer)."""
        self.folded: set[JointPlan] = set()
        """The answers that stand for several optimal plans differing only in free tails."""
        self.hits = 0
        self.unknown = 0  # calls the solver could not answer

    @property
    def solver_calls(self) -> int:
        return len(self.cache.keys() | self.every.keys())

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

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        """Every optimal answer to ``request`` (``plans: every-optimal``): the canonical plan
        first, then the other optimal plans in :func:`optimal_plans`' order; one response
        without a plan when there is none.

        Raises
        ------
        BudgetExceeded
            More than :data:`MAX_OPTIMAL_PLANS` optimal plans, or the solver gave no answer
            (a partial list would make a verdict about some of the choices only).
        """
        problem = planning_problem(request)
        own = self.plan(request)
        # the hint (the previous plan's tail) picks which optimal plan 𝒪 returns, not which
        # plans are optimal: the list is kept without it, and the own answer put first
        general = replace(problem, hint=None)
        found = self.every.get(general)
        if found is None:
            found = self.every[general] = self._optimal(general, request.step)
        else:
            self.hits += 1
        if own.plan is not None:
            if own.plan not in (r.plan for r in found):
                raise InternalError(
                    f"𝒪's plan at step {request.step} is not among the optimal plans"
                )
            found = (own, *(r for r in found if r.plan != own.plan))
        return self._fold(found, request.step) if self.free_tails else found

    def _fold(self, answers: tuple[PlanResponse, ...], k: int) -> tuple[PlanResponse, ...]:
        """The answers with the free agents' tails folded (:func:`optimal_plans` lists one plan
        per class already; 𝒪's own plan, put first, may stand for another member of its
        class, which is then dropped). Every answer is noted in :attr:`folded`: a class may
        hold plans that differ after step ``k + 1``, read only if the next replan fails."""
        names = self.inner.mission.agent_names
        seen: set[object] = set()
        out = []
        for response in answers:
            plan = response.plan
            if plan is None:
                return answers
            key = tuple(
                tuple(part.at(t) for t in range(k, min(k + 1, plan.end) + 1))
                if name in self.free_tails
                else part
                for name, part in zip(names, plan.plans, strict=True)
            )
            if key in seen:
                continue
            seen.add(key)
            self.folded.add(plan)
            out.append(response)
        return tuple(out)

    def _optimal(self, problem: PlanningProblem, step: int) -> tuple[PlanResponse, ...]:
        seed = self.inner.mission.planner.seed
        key = (problem, seed, self.free_tails)
        result: OptimalPlans | TooManyPlans | Infeasible | Unknown | None = _OPTIMAL.get(key)
        if result is None:
            result = optimal_plans(
                problem,
                seed=seed,
                timeout_ms=self.inner.timeout_ms,
                limit=MAX_OPTIMAL_PLANS,
                fold=self.free_tails,
            )
            # final answers only, as solve_once keeps them (a budget's cut is not the problem's)
            if not isinstance(result, Unknown):
                if len(_OPTIMAL) >= _ANSWERS_MAX:
                    _OPTIMAL.clear()
                _OPTIMAL[key] = result
        if isinstance(result, TooManyPlans):
            raise BudgetExceeded(
                f"more than {result.limit} optimal plans at the planning call of step "
                f"{step}: too many choices to cover (plans: every-optimal)"
            )
        if isinstance(result, OptimalPlans):
            responses = tuple(PlanResponse(plan) for plan in result.plans)
            if len(responses) > 1:
                self.choice_points += 1
        elif isinstance(result, Unknown):
            raise BudgetExceeded(
                f"the solver gave no answer listing the optimal plans of step {step}: "
                f"{result.reason}"
            )
        else:
            responses = (response_of(problem, result),)
        return responses


__all__ = ["CachingPlanner", "free_tail_agents", "solve_once"]
