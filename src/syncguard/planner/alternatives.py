"""Every optimal plan of a planning problem: every answer an optimal 𝒪 could give.

For the verifier's "every-optimal" quantifier. 𝒪 (:func:`syncguard.planner.oracle.solve`)
returns one plan; any plan that answers the problem (sites within the horizon, Φ, Ψ,
transitions, energy) with the optimal objective value could have been its answer under
another tie-break. :func:`optimal_plans` lists them all: 𝒪's own plan first, then the others
by the order of :func:`plan_key`, which is computed from the plans alone, so the result is
the same under every z3 release, seed and setting.

The enumeration bounds the objective by the optimum and blocks each plan found with one
clause on its positions (``p{i}_{t}_{v}``, the encoding's decision variables) until the
formula is unsatisfiable. Energies need no blocking: the unrolling determines them from the
positions (a move, a plain wait or a recharging wait, the last settled by the positions of
the agent and its partners, fixes the next level from the last; the start level is fixed).
With folded tails they do: an agent recharging with a folded agent has levels that depend on
the folded agent's tail, which the clause no longer names, so the clause names the levels of
every agent that is not folded as well.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from syncguard.encodings import SatSession, Session, Unrolling, Z3Session, decode_plan
from syncguard.model import InternalError, JointPlan, PlanError
from syncguard.model.constraints import (
    FrozenPrefix,
    PlanningProblem,
    check_solution,
    energy_spent,
    makespan,
)
from syncguard.planner.oracle import (
    Backend,
    Clock,
    Infeasible,
    Solution,
    Unknown,
    raise_if_interrupted,
    solve,
    solver_backend,
)


@dataclass(frozen=True)
class OptimalPlans:
    """Every optimal plan of a problem: ``plans[0]`` is :func:`solve`'s (the canonical plan,
    or the problem's hint when 𝒪 keeps it), the rest in a fixed order defined by the plans
    alone (ascending :func:`plan_key`)."""

    plans: tuple[JointPlan, ...]
    objective: str
    value: int


@dataclass(frozen=True)
class TooManyPlans:
    """More than ``limit`` optimal plans: the enumeration stopped (the verifier reports
    unknown)."""

    limit: int


def plan_key(problem: PlanningProblem, plan: JointPlan) -> tuple[int, ...]:
    """The order of :attr:`OptimalPlans.plans` after the first: for each agent in scenario
    order, its nodes at steps ``problem.step .. H`` by their index in the graph's node order;
    then, for each agent with an energy record in scenario order, its energy levels at those
    steps. Compared as tuples, smaller first.

    Two different plans of one problem have different keys (the nodes alone tell them apart,
    since the energies follow from them)."""
    m = problem.mission
    g = m.graph
    steps = range(problem.step, m.horizon + 1)
    key = [g.index(plan.at(t)[i].node) for i in range(len(m.agents)) for t in steps]
    for i, agent in enumerate(m.agents):
        if agent.energy is not None:
            for t in steps:
                energy = plan.at(t)[i].energy
                key.append(-1 if energy is None else energy)
    return tuple(key)


def optimal_plans(
    problem: PlanningProblem,
    *,
    seed: int = 0,
    timeout_ms: int | None = None,
    limit: int = 1000,
    fold: frozenset[str] = frozenset(),
    backend: str | None = None,
) -> OptimalPlans | TooManyPlans | Infeasible | Unknown:
    """Every plan an optimal 𝒪 could return for ``problem``.

    First :func:`solve` (canonical) gives the optimum and the first plan; then the formula,
    with the objective bounded by the optimum, is asked for one more plan at a time, each
    plan found blocked by a clause on its positions, until it is unsatisfiable.

    Parameters
    ----------
    problem
        The call: start state, sites, Φ, Ψ, objective (and hint, which :func:`solve` may keep).
    seed
        z3's random seed (it changes the cost only, never the result).
    timeout_ms
        z3's per-query budget, as in :func:`solve`; a query that runs out gives
        :class:`Unknown`.
    limit
        The most plans to list (𝒪's included); with more the answer is :class:`TooManyPlans`.
    fold
        Agents whose parts after step ``problem.step + 1`` do not tell plans apart: one plan
        stands for each class of optimal plans equal but there — :func:`solve`'s for its own
        class, for every other class the canonical plan of the problem with the class's
        common part pinned (so the choice depends on the problem alone).
    backend
        ``"z3"`` or ``"cadical"``, as in :func:`solve` (default: ``$SYNCGUARD_SOLVER``, else
        z3); the list is the same on both.

    Returns
    -------
    OptimalPlans | TooManyPlans | Infeasible | Unknown
        ``OptimalPlans`` lists every optimal plan: ``plans[0]`` is :func:`solve`'s, the rest
        sorted by :func:`plan_key`. ``Infeasible`` and ``Unknown`` from :func:`solve` pass
        through; a :class:`Solution` that is not proven optimal (and canonical), or a query
        with no answer, gives ``Unknown``; ``TooManyPlans`` when there are more than
        ``limit`` optimal plans. ``Unknown.stats`` count :func:`solve`'s work as well.

    Raises
    ------
    ValueError
        If ``limit`` is less than 1.
    InternalError
        If a decoded plan fails the model's checks or does not have the optimal objective
        value (a bug in the encodings).
    KeyboardInterrupt
        On a Ctrl-C during any query (z3's "interrupted from keyboard" answer, through
        :func:`~syncguard.planner.oracle.raise_if_interrupted`), never an :class:`Unknown`.
    """
    if limit < 1:
        raise ValueError(f"limit must be at least 1, not {limit}")
    solver = solver_backend(backend)
    result = solve(problem, seed=seed, timeout_ms=timeout_ms, backend=solver)
    if not isinstance(result, Solution):
        return result
    if not result.optimal:
        return Unknown(
            "a solver budget ran out before 𝒪's plan was proven optimal and canonical",
            result.stats,
        )
    clock = Clock(result.stats)
    t0 = time.perf_counter()
    enum = _Enumeration(problem, seed, timeout_ms, result.value, fold, solver)
    enum.block(result.plan)
    clock.build += time.perf_counter() - t0
    found: list[JointPlan] = []
    while enum.free:
        t0 = time.perf_counter()
        answer = raise_if_interrupted(enum.session.check(enum.guards))
        clock.solve += time.perf_counter() - t0
        clock.calls += 1
        if answer.status == "unknown":
            return Unknown(answer.reason or enum.session.last_reason, clock.stats())
        if answer.status == "unsat":
            break
        if 1 + len(found) == limit:
            return TooManyPlans(limit)
        t0 = time.perf_counter()
        plan = enum.take()
        enum.block(plan)
        clock.build += time.perf_counter() - t0
        if fold:
            chosen = _class_plan(problem, plan, fold, seed, timeout_ms, result.value, solver)
            if not isinstance(chosen, JointPlan):
                return chosen
            plan = chosen
        found.append(plan)
    found.sort(key=lambda plan: plan_key(problem, plan))
    return OptimalPlans((result.plan, *found), result.objective, result.value)


def _class_plan(
    problem: PlanningProblem,
    member: JointPlan,
    fold: frozenset[str],
    seed: int,
    timeout_ms: int | None,
    value: int,
    solver: Backend,
) -> JointPlan | Unknown:
    """The canonical plan of ``member``'s class: ``problem`` with every part ``member`` shares
    with its class pinned (the other agents' whole parts, the folded agents' to step k + 1)."""
    k = problem.step
    pins = []
    for name, part in zip(problem.mission.agent_names, member.plans, strict=True):
        last = min(k + 1, member.end) if name in fold else member.end
        pins.append(FrozenPrefix(name, k, tuple(part.at(t) for t in range(k, last + 1))))
    pinned = replace(problem, frozen=(*problem.frozen, *pins), hint=None)
    result = solve(pinned, seed=seed, timeout_ms=timeout_ms, backend=solver)
    if isinstance(result, Solution) and result.optimal and result.value == value:
        return result.plan
    if isinstance(result, Unknown):
        return result
    if isinstance(result, Solution) and not result.optimal:
        return Unknown("a solver budget ran out choosing a class's canonical plan", result.stats)
    raise InternalError("a class of optimal plans has no canonical plan of the optimal value")


class _Enumeration:
    """The formula of ``problem`` with the objective bounded by ``value``, in a session of
    its own, and the read-out of its models' positions."""

    def __init__(
        self,
        problem: PlanningProblem,
        seed: int,
        timeout_ms: int | None,
        value: int,
        fold: frozenset[str] = frozenset(),
        solver: Backend = "z3",
    ) -> None:
        self.problem = problem
        self.value = value
        m = problem.mission
        k, h = problem.step, m.horizon
        u = self.unrolling = Unrolling(problem).build()
        # Z3Session looked up here, at call time: the tests stand other settings in for it
        self.session: Session = (
            SatSession(u.text, seed=seed, timeout_ms=timeout_ms)
            if solver == "cadical"
            else Z3Session(u.text, seed=seed, timeout_ms=timeout_ms)
        )
        bound = u.makespan_bound if problem.objective == "makespan" else u.energy_bound
        guard, text = bound(value)
        self.session.add(text)
        self.guards = (*u.site_guards, *u.frozen_guards, *u.sync_guards, guard)
        # the positions a plan chooses: (agent, step) pairs whose domain has several nodes
        self.cells = [
            (i, t)
            for i in range(len(m.agents))
            for t in range(k, h + 1)
            if len(u.domains[i][t - k]) > 1
        ]
        self.free = bool(self.cells)  # else the formula has one plan: 𝒪's
        # the cells that tell classes apart (all, unless some agents' tails are folded)
        names = m.agent_names
        self.distinct = [(i, t) for i, t in self.cells if names[i] not in fold or t <= k + 1]
        # read-out: the node of each cell, then the energy level of each agent with an energy
        # record at each step (the levels follow from the positions; read to decode and check)
        self.charged = [
            (i, t)
            for i, agent in enumerate(m.agents)
            if agent.energy is not None
            for t in range(k, h + 1)
        ]
        digits = [[(u.pos(i, t, v), v) for v in u.domains[i][t - k]] for i, t in self.cells]
        digits += [
            [(u.energy_bit(i, t, j), 1) for j in range(1, self._capacity(i) + 1)]
            for i, t in self.charged
        ]
        self.reader = self.session.reader(digits)
        # with folding, the levels of the unfolded agents tell classes apart too (a partner's
        # recharge can depend on a folded tail); unfolded, the positions settle them
        self.distinct_levels = (
            [(i, t) for i, t in self.charged if names[i] not in fold and t > k] if fold else []
        )

    def _capacity(self, i: int) -> int:
        energy = self.problem.mission.agents[i].energy
        assert energy is not None
        return energy.capacity

    def block(self, plan: JointPlan) -> None:
        """Exclude ``plan`` (its class, when tails are folded): some agent is elsewhere at some
        step, or some unfolded agent at another energy level."""
        if not self.free:
            return
        u = self.unrolling
        g = self.problem.mission.graph
        lits = [f"(not {u.pos(i, t, g.index(plan.at(t)[i].node))})" for i, t in self.distinct]
        for i, t in self.distinct_levels:
            level = plan.at(t)[i].energy
            assert level is not None
            if level >= 1:
                lits.append(f"(not {u.energy_bit(i, t, level)})")
            if level < self._capacity(i):
                lits.append(u.energy_bit(i, t, level + 1))
        self.session.add(f"(assert (or false {' '.join(lits)}))")

    def take(self) -> JointPlan:
        """The last model's plan (the last check was sat), checked with the model's rules and
        against the optimum."""
        u = self.unrolling
        m = self.problem.mission
        k = self.problem.step
        values = self.session.read(self.reader)
        n = len(self.cells)
        nodes = dict(zip(self.cells, values[:n], strict=True))
        true = {
            u.pos(i, t, nodes.get((i, t), u.domains[i][t - k][0]))
            for i in range(len(m.agents))
            for t in range(k, m.horizon + 1)
        }
        for (i, t), level in zip(self.charged, values[n:], strict=True):
            true.update(f"e{i}_{t}_{j}" for j in range(1, level + 1))
        try:
            plan = decode_plan(u, frozenset(true))
            check_solution(self.problem, plan)
            if self.problem.objective == "makespan":
                value = makespan(self.problem, plan)
            else:
                value = energy_spent(m, plan)
        except (PlanError, ValueError) as exc:
            raise InternalError(f"the encodings returned an invalid plan: {exc}") from exc
        if value != self.value:
            raise InternalError(
                f"the encodings returned a plan of {self.problem.objective} {value} under the "
                f"bound of the optimum {self.value}"
            )
        return plan
