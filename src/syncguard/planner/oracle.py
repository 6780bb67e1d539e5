"""The constraint solver 𝒪: an optimal joint plan for a :class:`PlanningProblem`, or why none.

Every plan the encodings return is checked by :func:`syncguard.model.constraints.check_solution`
(the model's rules, not the encodings') before it is used; one that fails is an internal error.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from syncguard.encodings import Unrolling, Z3Session, decode_plan
from syncguard.model import InternalError, JointPlan, PlanError
from syncguard.model.constraints import (
    PlanningProblem,
    check_solution,
    energy_spent,
    makespan,
)
from syncguard.planner.explain import explanation


@dataclass(frozen=True)
class SolveStats:
    """What one call of 𝒪 cost: term building, solving, and solver calls."""

    build_seconds: float
    solve_seconds: float
    solver_calls: int


@dataclass(frozen=True)
class Solution:
    """An optimal plan (``optimal`` is false when a budget cut the optimization, or the
    canonical tie-break, short)."""

    plan: JointPlan
    objective: str
    value: int
    optimal: bool
    stats: SolveStats


@dataclass(frozen=True)
class Infeasible:
    """No plan: the constraint groups of an unsatisfiable core, in people's words."""

    conflict: tuple[str, ...]
    stats: SolveStats

    def explanation(self, problem: PlanningProblem) -> str:
        """``no plan from step K within horizon H: …``: the groups in conflict, and for those
        that cheap checks (hops, kinds, nodes, energy; no solver) show impossible on their own,
        why (:mod:`syncguard.planner.explain`)."""
        return explanation(problem, self.conflict)


@dataclass(frozen=True)
class Unknown:
    """The solver gave no answer (a budget ran out); ``reason`` says why."""

    reason: str
    stats: SolveStats


Result = Solution | Infeasible | Unknown


class _Clock:
    def __init__(self) -> None:
        self.build = 0.0
        self.solve = 0.0
        self.calls = 0

    def stats(self) -> SolveStats:
        return SolveStats(self.build, self.solve, self.calls)


def solve(
    problem: PlanningProblem,
    *,
    seed: int = 0,
    timeout_ms: int | None = None,
    site_chain: bool = False,
    canonical: bool = False,
) -> Result:
    """Run 𝒪 on ``problem``.

    With ``canonical`` the plan is the first feasible plan in the total order of
    docs/semantics.md, "The canonical plan": least objective, then lexicographically by
    agent in scenario order, an agent's waits (latest step first: a wait is preferred to a
    move), then its nodes (steps ascending, in graph order). The exception is a hint (the
    previous plan's tail, part of the problem) that still answers the problem with the
    optimal objective value: it is returned as it is. No solver release, seed or setting can
    change the plan.

    Parameters
    ----------
    problem
        The call: start state, sites, Φ, Ψ, objective.
    seed
        z3's random seed.
    timeout_ms
        z3's per-query budget; an exhausted budget gives :class:`Unknown` (or a
        :class:`Solution` that is not proven optimal).
    site_chain
        Encode sites with "visited by step t" chains, or (default, measured faster in
        benchmarks/RESULTS.md) one flat clause per site and bound.
    canonical
        Return the canonical plan. Not yet the default: it costs 7–15× on a first call
        (benchmarks/RESULTS.md); ``False`` (default) returns an optimal plan, whichever z3
        finds first, so which of several optimal plans comes back may depend on the z3
        release (hence the pinned range in pyproject.toml).

    Returns
    -------
    Solution | Infeasible | Unknown
        ``Infeasible`` names the constraint groups in conflict.

    Raises
    ------
    InternalError
        If a decoded plan fails the model's checks (a bug in the encodings).
    """
    clock = _Clock()
    t0 = time.perf_counter()
    unrolling = Unrolling(problem, site_chain=site_chain)
    hint = _usable_hint(problem)
    if hint is not None:
        value = _proven_hint_makespan(problem, unrolling, hint)
        if value is not None:
            clock.build += time.perf_counter() - t0
            return Solution(hint, problem.objective, value, True, clock.stats())
    unrolling.build()
    session = Z3Session(unrolling.text, seed=seed, timeout_ms=timeout_ms)
    clock.build += time.perf_counter() - t0
    guards = (*unrolling.site_guards, *unrolling.frozen_guards, *unrolling.sync_guards)
    best = hint
    if best is None:
        answer = _check(session, guards, clock)
        if answer == "unknown":
            return Unknown(session.last_reason, clock.stats())
        if answer == "unsat":
            return _explain(problem, seed, timeout_ms, clock)
        best = _decoded(problem, unrolling, session)
    best, value, optimal = _minimize(problem, unrolling, session, guards, clock, best)
    if canonical and optimal and best is not hint:
        best, optimal = _canonical(problem, unrolling, session, guards, clock, best, value)
    return Solution(best, problem.objective, value, optimal, clock.stats())


class _Cut(Exception):
    """The solver gave no answer during the tie-break: the plan is not proven canonical."""


def _canonical(
    problem: PlanningProblem,
    unrolling: Unrolling,
    session: Z3Session,
    guards: tuple[str, ...],
    clock: _Clock,
    best: JointPlan,
    value: int,
) -> tuple[JointPlan, bool]:
    """From an objective-optimal ``best``, the first plan of the canonical order (the
    tie-break of :class:`_TieBreak`). Every step is settled by the solver's sat/unsat answers
    alone, never by which model it returns. Returns the plan and whether it is proven first
    (false when a budget ran out)."""
    t0 = time.perf_counter()
    bound = unrolling.makespan_bound if problem.objective == "makespan" else unrolling.energy_bound
    fixed, text = bound(value)
    session.add(text + "\n" + unrolling.moves())
    clock.build += time.perf_counter() - t0
    tie = _TieBreak(problem, unrolling, session, (*guards, fixed), clock, best)
    try:
        tie.solve(0, len(tie.items))
    except _Cut:
        return tie.best, False
    return tie.best, True


_Item = tuple[bool, int, int]
"""A position of the tie-break: ``(is_node, agent, step)``; a wait item is the transition
``step → step + 1``, a node item the agent's node at ``step``."""


class _TieBreak:
    """The lexicographic tie-break of docs/semantics.md, "The canonical plan".

    Agents in scenario order; for each agent, first its waits, latest step first (a plan that
    waits at a later step comes first: the agent does its moves early and then waits, rather
    than idling first or wandering at the end), then its nodes, steps ascending, by the
    graph's node order. Items fixed by the domains (one node on both sides) are skipped: every
    plan agrees on them.

    ``solve(a, b)`` asks once whether some plan that keeps the fixed items ``[0, a)`` is
    lexicographically smaller on ``[a, b)``: unsat fixes the whole range at once (the cheap,
    usual case); sat gives a smaller plan, and the two halves are settled in turn.
    """

    def __init__(
        self,
        problem: PlanningProblem,
        unrolling: Unrolling,
        session: Z3Session,
        base: tuple[str, ...],
        clock: _Clock,
        best: JointPlan,
    ) -> None:
        self.problem = problem
        self.unrolling = unrolling
        self.session = session
        self.base = base
        self.clock = clock
        self.best = best
        self.prefix: list[str] = []
        k, h = problem.step, problem.mission.horizon
        dom = unrolling.domains
        self.items: list[_Item] = []
        for i in range(len(problem.mission.agents)):
            self.items += [
                (False, i, t)
                for t in range(h - 1, k - 1, -1)
                if len(dom[i][t - k]) > 1 or len(dom[i][t + 1 - k]) > 1
            ]
            self.items += [(True, i, t) for t in range(k + 1, h + 1) if len(dom[i][t - k]) > 1]

    def _node(self, i: int, t: int) -> int:
        m = self.problem.mission
        return m.graph.index(self.best.project(m.agents[i].name).at(t).node)

    def _entry(self, item: _Item) -> tuple[str, list[str]]:
        """The item's literal "as in ``best``" and the literals of the values ranked before."""
        is_node, i, t = item
        u = self.unrolling
        if is_node:
            here = self._node(i, t)
            better = [v for v in u.domains[i][t - self.problem.step] if v < here]
            return u.pos(i, t, here), [u.pos(i, t, v) for v in better]
        mv = u.move(i, t)
        if self._node(i, t) == self._node(i, t + 1):
            return f"(not {mv})", []
        return mv, [f"(not {mv})"]

    def solve(self, a: int, b: int) -> None:
        while a < b:
            entries = [self._entry(self.items[j]) for j in range(a, b)]
            if not any(better for _, better in entries):
                break  # already first at every item of the range
            t0 = time.perf_counter()
            guard, text = self.unrolling.lex_smaller(entries)
            self.session.add(text)
            self.clock.build += time.perf_counter() - t0
            answer = _check(self.session, (*self.base, *self.prefix, guard), self.clock)
            if answer == "unknown":
                raise _Cut
            if answer == "unsat":
                break
            self.best = _decoded(self.problem, self.unrolling, self.session)
            if b - a > 1:
                mid = (a + b) // 2
                self.solve(a, mid)
                self.solve(mid, b)
                return
        guard, text = self.unrolling.fix([self._entry(self.items[j])[0] for j in range(a, b)])
        self.session.add(text)
        self.prefix.append(guard)


def _proven_hint_makespan(
    problem: PlanningProblem, unrolling: Unrolling, hint: JointPlan
) -> int | None:
    """The makespan of a usable hint when no plan can finish earlier, else ``None``.

    Such a hint is optimal and needs no formula (the usual case once the sites are done).
    """
    if problem.objective != "makespan":
        return None
    lower = unrolling.makespan_lower_bound()
    value = makespan(problem, hint)
    return value if lower is not None and value <= lower else None


def _objective_value(problem: PlanningProblem, plan: JointPlan) -> int:
    if problem.objective == "makespan":
        return makespan(problem, plan)
    return energy_spent(problem.mission, plan)


def _minimize(
    problem: PlanningProblem,
    unrolling: Unrolling,
    session: Z3Session,
    guards: tuple[str, ...],
    clock: _Clock,
    best: JointPlan,
) -> tuple[JointPlan, int, bool]:
    """Improve the plan ``best`` to an optimal one with bounds on the objective.

    Returns the best plan found, its objective value, and whether it is proven optimal (false
    when the solver gave no answer for a bound).
    """
    if problem.objective == "makespan":
        lower = max((steps[0][0] for steps in unrolling.site_steps if steps), default=problem.step)
        low, bound = lower - 1, unrolling.makespan_bound
    else:
        low, bound = -1, unrolling.energy_bound
    high = _objective_value(problem, best)
    first = True
    while high - low > 1:
        # probe just below the incumbent first: when it is optimal (the usual case after a
        # replan) one unsatisfiable call proves it; otherwise bisect
        mid = high - 1 if first else (low + high) // 2
        first = False
        t0 = time.perf_counter()
        guard, text = bound(mid)
        session.add(text)
        clock.build += time.perf_counter() - t0
        answer = _check(session, (*guards, guard), clock)
        if answer == "sat":
            best = _decoded(problem, unrolling, session)
            high = _objective_value(problem, best)
        elif answer == "unsat":
            low = mid
        else:
            return best, high, False
    return best, high, True


def _usable_hint(problem: PlanningProblem) -> JointPlan | None:
    """The problem's hint (the previous plan's tail) if it answers the problem as it is."""
    if problem.hint is None:
        return None
    try:
        check_solution(problem, problem.hint)
    except PlanError:
        return None
    return problem.hint


def _check(session: Z3Session, guards: tuple[str, ...], clock: _Clock) -> str:
    t0 = time.perf_counter()
    answer = session.check(guards)
    clock.solve += time.perf_counter() - t0
    clock.calls += 1
    return answer.status


def _decoded(problem: PlanningProblem, unrolling: Unrolling, session: Z3Session) -> JointPlan:
    try:
        plan = decode_plan(unrolling, session.true_variables())
        check_solution(problem, plan)
    except (PlanError, ValueError) as exc:
        raise InternalError(f"the encodings returned an invalid plan: {exc}") from exc
    return plan


def _explain(
    problem: PlanningProblem, seed: int, timeout_ms: int | None, clock: _Clock
) -> Infeasible | Unknown:
    """Rebuild without pinning frozen prefixes into the domains, so every named group is
    removable, and read the unsatisfiable core."""
    t0 = time.perf_counter()
    unrolling = Unrolling(problem, pin_frozen=False).build()
    session = Z3Session(unrolling.text, seed=seed, timeout_ms=timeout_ms)
    clock.build += time.perf_counter() - t0
    guards = (*unrolling.site_guards, *unrolling.frozen_guards, *unrolling.sync_guards)
    answer = _check(session, guards, clock)
    if answer == "unknown":
        return Unknown(session.last_reason, clock.stats())
    if answer == "sat":
        raise InternalError("pinned and unpinned encodings disagree on feasibility")
    labels = tuple(unrolling.groups[g].label for g in session.core())
    return Infeasible(labels, clock.stats())
