"""The constraint solver 𝒪: an optimal joint plan for a :class:`PlanningProblem`, or why none.

Every plan the encodings return is checked by :func:`syncguard.model.constraints.check_solution`
(the model's rules, not the encodings') before it is used; one that fails is an internal error.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

from syncguard.encodings import (
    Answer,
    SatSession,
    Session,
    Unrolling,
    Z3Session,
    decode_plan,
)
from syncguard.model import InternalError, JointPlan, PlanError, next_nodes
from syncguard.model.constraints import (
    PlanningProblem,
    check_solution,
    makespan,
    objective_value,
)
from syncguard.planner.conflict import Undecided, preferred_conflict, remembering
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
    """No plan: the preferred conflict of the constraint groups (:mod:`syncguard.planner.conflict`),
    in people's words."""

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

Backend = Literal["z3", "cadical"]
"""The solver that answers 𝒪's queries: z3 (the default) or CaDiCaL (python-sat). Every query
is settled by sat/unsat answers alone, so both give the same plans and values."""

SOLVER_VARIABLE = "SYNCGUARD_SOLVER"
"""The environment variable that chooses the back end when a call names none."""


def solver_backend(backend: str | None = None) -> Backend:
    """The back end to use: ``backend`` if given, else ``$SYNCGUARD_SOLVER``, else z3 (the one
    place that reads the variable).

    Raises
    ------
    ValueError
        For a name that is no back end.
    """
    name = backend if backend is not None else os.environ.get(SOLVER_VARIABLE) or "z3"
    if name == "z3":
        return "z3"
    if name == "cadical":
        return "cadical"
    where = "backend" if backend is not None else SOLVER_VARIABLE
    raise ValueError(f"{where}: unknown solver {name!r} (z3 or cadical)")


def new_session(backend: Backend, text: str, seed: int, timeout_ms: int | None) -> Session:
    """A session of ``backend`` loaded with ``text``."""
    if backend == "cadical":
        return SatSession(text, seed=seed, timeout_ms=timeout_ms)
    # looked up at call time: the tests stand other z3 settings in for Z3Session
    return Z3Session(text, seed=seed, timeout_ms=timeout_ms)


class Clock:
    """What a call of 𝒪 (or a listing of its answers) has cost so far; ``start``: costs
    already spent (another call's :class:`SolveStats`)."""

    def __init__(self, start: SolveStats | None = None) -> None:
        self.build = 0.0 if start is None else start.build_seconds
        self.solve = 0.0 if start is None else start.solve_seconds
        self.calls = 0 if start is None else start.solver_calls

    def stats(self) -> SolveStats:
        return SolveStats(self.build, self.solve, self.calls)


def solve(
    problem: PlanningProblem,
    *,
    seed: int = 0,
    timeout_ms: int | None = None,
    site_chain: bool = False,
    canonical: bool = True,
    backend: str | None = None,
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
        Return the canonical plan (default: the plan, and every verdict built on it, is then the
        same under every supported z3 release, seed and setting). ``False`` returns an optimal
        plan, whichever z3 finds first — cheaper (the canonical plan costs 1.5–1.8× on a first
        call, benchmarks/RESULTS.md) but which of several optimal plans comes back may depend on
        the z3 release; only benchmarks and tests use it.
    backend
        ``"z3"`` or ``"cadical"`` (:data:`Backend`); default: ``$SYNCGUARD_SOLVER``, else z3
        (:func:`solver_backend`). The canonical plan, the value and ``optimal`` are the same
        on both, and so is an infeasible problem's conflict.

    Returns
    -------
    Solution | Infeasible | Unknown
        ``Infeasible`` names the constraint groups in conflict.

    Raises
    ------
    InternalError
        If a decoded plan fails the model's checks (a bug in the encodings).
    ValueError
        If ``backend`` (or ``$SYNCGUARD_SOLVER``) names no back end.
    """
    solver = solver_backend(backend)
    clock = Clock()
    t0 = time.perf_counter()
    unrolling = Unrolling(problem, site_chain=site_chain)
    hint = _usable_hint(problem)
    if hint is not None:
        value = _proven_hint_makespan(problem, unrolling, hint)
        if value is not None:
            clock.build += time.perf_counter() - t0
            return Solution(hint, problem.objective, value, True, clock.stats())
    unrolling.build()
    session = new_session(solver, unrolling.text, seed, timeout_ms)
    clock.build += time.perf_counter() - t0
    guards = (*unrolling.site_guards, *unrolling.frozen_guards, *unrolling.sync_guards)
    if canonical:
        return _solve_canonical(
            problem, unrolling, session, guards, clock, hint, seed, timeout_ms, solver
        )
    best = hint
    if best is None:
        failed = _first_answer(problem, session, guards, clock, seed, timeout_ms, solver)
        if failed is not None:
            return failed
        best = _decoded(problem, unrolling, session)
    best, value, optimal = _minimize(problem, unrolling, session, guards, clock, best)
    return Solution(best, problem.objective, value, optimal, clock.stats())


def _solve_canonical(
    problem: PlanningProblem,
    unrolling: Unrolling,
    session: Session,
    guards: tuple[str, ...],
    clock: Clock,
    hint: JointPlan | None,
    seed: int,
    timeout_ms: int | None,
    solver: Backend,
) -> Result:
    """:func:`solve` with ``canonical``: the objective's optimum, then the tie-break.

    Which model z3 returns only changes the cost: the optimum is settled by bounds and the
    tie-break by unsat answers and strict improvements."""
    t0 = time.perf_counter()
    models = _Models(problem, unrolling, session)
    clock.build += time.perf_counter() - t0
    low: int | None = None
    if hint is None and problem.objective == "makespan":
        # the domains' lower bound is usually the optimum: one query settles it
        lower = unrolling.makespan_lower_bound()
        if lower is not None:
            t0 = time.perf_counter()
            fixed, text = unrolling.makespan_bound(lower)
            session.add(text)
            clock.build += time.perf_counter() - t0
            answer = _check(session, (*guards, fixed), clock)
            if answer == "unknown":
                return Unknown(session.last_reason, clock.stats())
            if answer == "sat":
                models.take()
                value = _objective_value(problem, models.plan())
                plan, optimal = _canonical(
                    problem, unrolling, session, guards, clock, models, value, fixed
                )
                return Solution(plan, problem.objective, value, optimal, clock.stats())
            low = lower
    best = hint
    if best is None:
        failed = _first_answer(problem, session, guards, clock, seed, timeout_ms, solver)
        if failed is not None:
            return failed
        models.take()
        best = models.plan()
    best, value, optimal = _minimize(
        problem, unrolling, session, guards, clock, best, low=low, decode=models
    )
    if optimal and best is not hint:
        best, optimal = _canonical(problem, unrolling, session, guards, clock, models, value)
    return Solution(best, problem.objective, value, optimal, clock.stats())


class _Models:
    """The models of a canonical solve, read with one compiled evaluation each (positions and
    energies) instead of printing the whole model; ``nodes[i][t - k]`` is the last taken
    model's node index of agent ``i`` at step ``t``."""

    def __init__(self, problem: PlanningProblem, unrolling: Unrolling, session: Session):
        self.problem = problem
        self.unrolling = unrolling
        self.session = session
        m = problem.mission
        k, h = problem.step, m.horizon
        u = unrolling
        digits: list[list[tuple[str, int]]] = []
        for i in range(len(m.agents)):
            digits += [[(u.pos(i, t, v), v) for v in u.domains[i][t - k]] for t in range(k, h + 1)]
        for i, agent in enumerate(m.agents):
            if agent.energy is not None:
                cap = agent.energy.capacity
                digits += [
                    [(f"e{i}_{t}_{j}", 1) for j in range(1, cap + 1)] for t in range(k, h + 1)
                ]
        self.reader = session.reader(digits)
        self.nodes: list[list[int]] = []
        self.energies: dict[int, list[int]] = {}
        self._plan: JointPlan | None = None

    def take(self) -> None:
        """Read the session's last model (it must be sat)."""
        m = self.problem.mission
        n = self.problem.mission.horizon - self.problem.step + 1
        values = self.session.read(self.reader)
        self.nodes = [values[i * n : (i + 1) * n] for i in range(len(m.agents))]
        rest = values[len(m.agents) * n :]
        self.energies = {}
        for i, agent in enumerate(m.agents):
            if agent.energy is not None:
                self.energies[i], rest = rest[:n], rest[n:]
        self._plan = None

    def plan(self) -> JointPlan:
        """The last taken model as a plan, checked with the model's rules."""
        if self._plan is None:
            k = self.problem.step
            true = {
                self.unrolling.pos(i, k + d, v)
                for i, row in enumerate(self.nodes)
                for d, v in enumerate(row)
            }
            for i, row in self.energies.items():
                true.update(f"e{i}_{k + d}_{j}" for d, e in enumerate(row) for j in range(1, e + 1))
            try:
                plan = decode_plan(self.unrolling, frozenset(true))
                check_solution(self.problem, plan)
            except (PlanError, ValueError) as exc:
                raise InternalError(f"the encodings returned an invalid plan: {exc}") from exc
            self._plan = plan
        return self._plan

    def __call__(self) -> JointPlan:
        self.take()
        return self.plan()


class _Cut(Exception):
    """The solver gave no answer during the tie-break: the plan is not proven canonical."""


def _canonical(
    problem: PlanningProblem,
    unrolling: Unrolling,
    session: Session,
    guards: tuple[str, ...],
    clock: Clock,
    models: _Models,
    value: int,
    fixed: str | None = None,
) -> tuple[JointPlan, bool]:
    """From the objective-optimal model last taken by ``models``, the first plan of the
    canonical order (the tie-break of :class:`_TieBreak`). Every step is settled by the
    solver's sat/unsat answers alone, never by which model it returns. ``fixed``: a guard that
    already bounds the objective by ``value``. Returns the plan and whether it is proven first
    (false when a budget ran out)."""
    t0 = time.perf_counter()
    text = unrolling.moves()
    if fixed is None:
        bound = (
            unrolling.makespan_bound if problem.objective == "makespan" else unrolling.energy_bound
        )
        fixed, more = bound(value)
        text = more + "\n" + text
    session.add(text)
    clock.build += time.perf_counter() - t0
    tie = _TieBreak(problem, unrolling, session, (*guards, fixed), clock, models)
    try:
        tie.solve()
    except _Cut:
        return models.plan(), False
    return models.plan(), True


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

    :meth:`solve` settles the items in order, one section (an agent's waits, then its nodes)
    at a time. An item whose value in the current model cannot be beaten once the earlier
    items are settled (a wait; a node with no smaller successor of the settled node before
    it) is settled without a question; otherwise a question under the settled items either is
    unsat (settling a range at once) or gives a smaller model. No decision depends on which
    model the solver returns.
    """

    def __init__(
        self,
        problem: PlanningProblem,
        unrolling: Unrolling,
        session: Session,
        base: tuple[str, ...],
        clock: Clock,
        models: _Models,
    ) -> None:
        self.problem = problem
        self.unrolling = unrolling
        self.session = session
        self.base = base
        self.clock = clock
        self.models = models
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
        self.sections: list[tuple[int, int]] = []
        for n, item in enumerate(self.items):
            if n == 0 or item[:2] != self.items[n - 1][:2]:
                self.sections.append((n, n + 1))
            else:
                self.sections[-1] = (self.sections[-1][0], n + 1)
        g = problem.mission.graph
        self.succ = [
            {g.index(v): {g.index(u) for u in next_nodes(agent, g, v)} for v in g.nodes}
            for agent in problem.mission.agents
        ]

    def _node(self, i: int, t: int) -> int:
        return self.models.nodes[i][t - self.problem.step]

    def _entry(self, item: _Item) -> tuple[str, list[str]]:
        """The item's literal "as in the best model" and the literals of the values ranked
        before."""
        is_node, i, t = item
        u = self.unrolling
        if is_node:
            here = self._node(i, t)
            # every question keeps the agent's waits and its node at t - 1 (earlier items) as
            # in the model, so only the successors of that node that keep the wait or the
            # move can be better: other values are unsat by construction, not worth a question
            before = self._node(i, t - 1)
            if before == here:
                return u.pos(i, t, here), []
            better = [v for v in self.succ[i][before] if v < here and v != before]
            return u.pos(i, t, here), [u.pos(i, t, v) for v in better]
        mv = u.move(i, t)
        if self._node(i, t) == self._node(i, t + 1):
            return f"(not {mv})", []
        return mv, [f"(not {mv})"]

    def solve(self) -> None:
        for a, b in self.sections:
            if self.items[a][0]:
                self._settle_nodes(a, b)
            else:
                self._settle_waits(a, b)

    def _ask(self, guard: str) -> bool:
        """Is there a plan with the settled items and ``guard``? (sat: its model is taken)"""
        answer = _check(self.session, (*self.base, *self.prefix, guard), self.clock)
        if answer == "unknown":
            raise _Cut
        if answer == "sat":
            self.models.take()
        return answer == "sat"

    def _fix(self, lits: list[str]) -> None:
        if lits:
            guard, text = self.unrolling.fix(lits)
            self.session.add(text)
            self.prefix.append(guard)

    def _skip(self, j: int, b: int) -> int:
        """Settle, without a question, the items from ``j`` on where no better value exists
        once the earlier items are settled (the model's value is then the first plan's):
        returns the first item that has one."""
        same: list[str] = []
        while j < b:
            lit, better = self._entry(self.items[j])
            if better:
                break
            same.append(lit)
            j += 1
        self._fix(same)
        return j

    def _lex(self, j: int, b: int) -> bool:
        """Is some plan lexicographically smaller on ``[j, b)``? unsat settles the range."""
        entries = [self._entry(self.items[n]) for n in range(j, b)]
        t0 = time.perf_counter()
        guard, text = self.unrolling.lex_smaller(entries)
        self.session.add(text)
        self.clock.build += time.perf_counter() - t0
        if self._ask(guard):
            return True
        self._fix([lit for lit, _ in entries])
        return False

    def _settle_waits(self, a: int, b: int) -> None:
        """An agent's waits, latest first. The first plan waits on the longest run of items
        it can, so ask "waits on all of ``[j, e)``" with a window that doubles after sat and
        halves after unsat (the solver's models improve a step at a time when only asked for
        something smaller); an unsat on one item settles a move there. After each move, one
        question on the whole rest of the section: unsat (the model is already first there,
        the usual case once the moves are early) settles it all."""
        j, w = a, b - a
        while True:
            j = self._skip(j, b)
            if j == b:
                return
            e = min(b, j + w)
            guard, text = self.unrolling.fix(
                [f"(not {self.unrolling.move(i, t)})" for _, i, t in self.items[j:e]]
            )
            self.session.add(text)
            if self._ask(guard):
                w *= 2
                continue
            if e - j > 1:
                w = max(1, (e - j) // 2)
                continue
            self._fix([self._entry(self.items[j])[0]])  # it must move there
            j, w = j + 1, 1
            j = self._skip(j, b)
            if j < b and not self._lex(j, b):
                return

    def _settle_nodes(self, a: int, b: int) -> None:
        """An agent's nodes: "lexicographically smaller on ``[j, e)``?" with a window that
        doubles after unsat (which settles it) and halves after sat (a smaller model)."""
        j, w = a, b - a
        while True:
            j = self._skip(j, b)
            if j == b:
                return
            e = min(b, j + w)
            if self._lex(j, e):
                w = max(1, w // 2)
            else:
                j, w = e, w * 2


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
    return objective_value(problem, plan)


def _minimize(
    problem: PlanningProblem,
    unrolling: Unrolling,
    session: Session,
    guards: tuple[str, ...],
    clock: Clock,
    best: JointPlan,
    *,
    low: int | None = None,
    decode: Callable[[], JointPlan] | None = None,
) -> tuple[JointPlan, int, bool]:
    """Improve the plan ``best`` to an optimal one with bounds on the objective.

    ``low``: a makespan known to be infeasible (default: below the first step any site can be
    visited); ``decode`` reads a sat model (default: the whole model, printed).

    Returns the best plan found, its objective value, and whether it is proven optimal (false
    when the solver gave no answer for a bound).
    """
    if problem.objective == "makespan":
        if low is None:
            lower = max(
                (steps[0][0] for steps in unrolling.site_steps if steps), default=problem.step
            )
            low = lower - 1
        bound = unrolling.makespan_bound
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
            best = decode() if decode is not None else _decoded(problem, unrolling, session)
            high = _objective_value(problem, best)
        elif answer == "unsat":
            low = mid
        else:
            return best, high, False
    return best, high, True


def _first_answer(
    problem: PlanningProblem,
    session: Session,
    guards: tuple[str, ...],
    clock: Clock,
    seed: int,
    timeout_ms: int | None,
    solver: Backend,
) -> Infeasible | Unknown | None:
    """The first check, with no objective bound: ``None`` when a plan exists (the session
    holds its model), else why there is none."""
    answer = _check(session, guards, clock)
    if answer == "unknown":
        return Unknown(session.last_reason, clock.stats())
    if answer == "unsat":
        return _explain(problem, seed, timeout_ms, clock, solver)
    return None


def _usable_hint(problem: PlanningProblem) -> JointPlan | None:
    """The problem's hint (the previous plan's tail) if it answers the problem as it is."""
    if problem.hint is None:
        return None
    try:
        check_solution(problem, problem.hint)
    except PlanError:
        return None
    return problem.hint


INTERRUPTED_REASON = "interrupted from keyboard"
"""The reason of z3's ``unknown`` when a Ctrl-C (SIGINT) arrived during a check: z3 takes the
signal itself while it solves, so Python never sees it and the check just answers unknown."""


def raise_if_interrupted(answer: Answer) -> Answer:
    """``answer``, unless it is an ``unknown`` caused by a Ctrl-C: then raise
    ``KeyboardInterrupt``, so an interrupt is never turned into an ``unknown`` result, an
    abort or a plan that is "not proven optimal" (every query of 𝒪 goes through here)."""
    if answer.status == "unknown" and answer.reason == INTERRUPTED_REASON:
        raise KeyboardInterrupt
    return answer


def _check(session: Session, guards: tuple[str, ...], clock: Clock) -> str:
    t0 = time.perf_counter()
    answer = raise_if_interrupted(session.check(guards))
    clock.solve += time.perf_counter() - t0
    clock.calls += 1
    return answer.status


def _decoded(problem: PlanningProblem, unrolling: Unrolling, session: Session) -> JointPlan:
    try:
        plan = decode_plan(unrolling, session.true_variables())
        check_solution(problem, plan)
    except (PlanError, ValueError) as exc:
        raise InternalError(f"the encodings returned an invalid plan: {exc}") from exc
    return plan


def _explain(
    problem: PlanningProblem, seed: int, timeout_ms: int | None, clock: Clock, solver: Backend
) -> Infeasible | Unknown:
    """Rebuild without pinning frozen prefixes into the domains, so every named group is
    removable, and find the preferred conflict of the groups in the problem's order (sites,
    Φ, Ψ) by QuickXplain (:mod:`syncguard.planner.conflict`): a function of the problem alone,
    settled by sat/unsat answers. The solver's cores only spare checks whose answer they imply
    (a group containing a core is unsat), never decide one. An ``unknown`` answer gives
    :class:`Unknown`: a conflict not proven preferred is never reported."""
    t0 = time.perf_counter()
    unrolling = Unrolling(problem, pin_frozen=False).build()
    session = new_session(solver, unrolling.text, seed, timeout_ms)
    clock.build += time.perf_counter() - t0
    guards = (*unrolling.site_guards, *unrolling.frozen_guards, *unrolling.sync_guards)

    def check(group: tuple[str, ...]) -> tuple[bool | None, tuple[str, ...]]:
        answer = _check(session, group, clock)
        if answer == "unknown":
            return None, ()
        return answer == "sat", session.core() if answer == "unsat" else ()

    try:
        conflict = preferred_conflict(guards, remembering(check))
    except Undecided:
        return Unknown(session.last_reason, clock.stats())
    if conflict is None:
        raise InternalError("pinned and unpinned encodings disagree on feasibility")
    labels = tuple(unrolling.groups[g].label for g in conflict)
    return Infeasible(labels, clock.stats())
