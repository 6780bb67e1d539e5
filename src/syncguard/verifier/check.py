"""Checking one property of one scenario: the verdict, with its bound, coverage and trace."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace

from syncguard.executor import ExecState, Executor
from syncguard.model import InternalError, Mission
from syncguard.model.constraints import PlanningProblem
from syncguard.model.exceptions import BudgetExceeded
from syncguard.model.properties import PropertySpec
from syncguard.planner import Infeasible, Solution
from syncguard.planner.cache import CachingPlanner, free_tail_agents, solve_once
from syncguard.scenario import Scenario
from syncguard.verifier.properties import judge, planned_by
from syncguard.verifier.recoverability import survey, undisturbed_run, undisturbed_tree
from syncguard.verifier.replay import replay
from syncguard.verifier.search import FoldedTailRead, SearchCounts, explore
from syncguard.verifier.trace import TraceScenario, build_trace
from syncguard.verifier.verdict import (
    CheckContext,
    Coverage,
    Location,
    Status,
    Verdict,
    Violation,
)


def check(
    scenario: Scenario,
    spec: PropertySpec,
    *,
    budget_seconds: float | None = None,
    on_progress: Callable[[SearchCounts], None] | None = None,
    expect: Status | None = None,
    location: Location | None = None,
    started: float | None = None,
) -> Verdict:
    """Check ``spec`` on ``scenario``.

    Parameters
    ----------
    budget_seconds
        The time budget; it counts from ``started`` (a ``time.monotonic()`` value, default
        now), so a caller that spent part of it already (loading the scenario) passes when
        the budget began.
    expect, location
        The ``check:`` entry's expected status and position (default: none), kept in the
        verdict.

    Returns
    -------
    Verdict
        ``holds`` only when every run of the bound was covered; ``violated`` only with a trace
        that the executor confirmed; ``unknown`` when the budget ran out or the solver gave up.

    Raises
    ------
    InternalError
        A counterexample the executor does not confirm (a bug).
    """
    start = time.monotonic() if started is None else started
    deadline = None if budget_seconds is None else start + budget_seconds
    mission = planned_by(scenario.mission, spec.algorithm)
    where = Location() if location is None else location
    ctx = CheckContext.of(scenario, spec, mission, expect=expect, location=where)
    timeout_ms = None if deadline is None else max(1, int((deadline - time.monotonic()) * 1000))
    planner = CachingPlanner(mission, timeout_ms=timeout_ms)
    if spec.plans == "every-optimal":
        planner.free_tails = free_tail_agents(mission)
    try:
        try:
            verdict = _decide(ctx, scenario, mission, planner, deadline, on_progress)
        except FoldedTailRead:
            # a replan failed where a folded plan's free tails would be read: every optimal
            # plan on its own, from the start
            planner = CachingPlanner(mission, timeout_ms=timeout_ms)
            verdict = _decide(ctx, scenario, mission, planner, deadline, on_progress)
    except BudgetExceeded as exc:
        # the time budget says how long it was; a count limit (plans: every-optimal) says itself
        timed = budget_seconds is not None and str(exc) == "time budget exhausted"
        reason = f"{exc} after {budget_seconds} s" if timed else str(exc)
        verdict = Verdict(ctx, "unknown", reason, Coverage("explicit", complete=False))
    if planner.unknown and verdict.status == "holds":
        reason = f"the solver gave no answer on {planner.unknown} planning call(s)"
        verdict = Verdict(ctx, "unknown", reason, verdict.coverage)
    return replace(verdict, seconds=time.monotonic() - start)


def _decide(
    ctx: CheckContext,
    scenario: Scenario,
    mission: Mission,
    planner: CachingPlanner,
    deadline: float | None,
    on_progress: Callable[[SearchCounts], None] | None,
) -> Verdict:
    spec = ctx.spec
    if spec.name == "plan":
        return _check_plan(ctx, scenario, mission, planner)
    if spec.name == "recoverability":
        return _check_recoverability(ctx, scenario, mission, planner, deadline)
    return _check_search(ctx, scenario, mission, planner, deadline, on_progress)


def _check_plan(
    ctx: CheckContext, scenario: Scenario, mission: Mission, planner: CachingPlanner
) -> Verdict:
    problem = PlanningProblem.initial(mission)
    result = solve_once(problem, seed=mission.planner.seed, timeout_ms=planner.inner.timeout_ms)
    # one call of 𝒪, counted as the explicit checks count them (planning problems solved): how
    # many queries z3 needed depends on the models it returns, so it is not part of the verdict
    cov = Coverage("symbolic", complete=True, solver_calls=1)
    if isinstance(result, Solution):
        return Verdict(ctx, "holds", f"τ^0 exists: {result.objective} {result.value}", cov)
    if isinstance(result, Infeasible):
        executor = Executor(mission, planner)
        violation = Violation(step=0, agent=None, what=result.explanation(problem))
        return _violated(ctx, scenario, mission, executor, executor.init(), violation, cov)
    return Verdict(ctx, "unknown", f"the solver gave no answer: {result.reason}", cov)


def _violated(
    ctx: CheckContext,
    scenario: Scenario,
    mission: Mission,
    executor: Executor,
    state: ExecState,
    violation: Violation,
    coverage: Coverage,
) -> Verdict:
    """The ``violated`` verdict of the run through ``state``, with its trace, once the
    executor has confirmed the trace."""
    state = executor.finish(state)  # no more disturbances: a trace shows the whole run
    trace = build_trace(
        mission,
        TraceScenario(ctx.scenario, ctx.provenance.scenario_sha256, mission.name),
        ctx.spec,
        ctx.bound,
        coverage,
        violation,
        records=state.records,
        events=state.events,
        outcome=executor.outcome(state),
    )
    confirmed = replay(trace, scenario.mission, scenario.sha256)
    if not confirmed.confirmed:
        raise InternalError(
            "a counterexample was not confirmed by the executor: " + "; ".join(confirmed.problems)
        )
    return Verdict(ctx, "violated", violation.what, coverage, violation=violation, trace=trace)


def _search_coverage(counts: SearchCounts, planner: CachingPlanner, spec: PropertySpec) -> Coverage:
    every = spec.plans == "every-optimal"
    return Coverage(
        "explicit",
        complete=True,
        runs=counts.runs,
        runs_by_events=tuple(sorted(counts.sequences_by_events.items())),
        runs_holding=counts.holds,
        runs_excluded_by_hypothesis=counts.excluded,
        runs_vacuous=counts.vacuous,
        states=counts.states,
        solver_calls=planner.solver_calls,
        cache_hits=planner.hits,
        choice_points=counts.choice_points if every else None,
        choices=counts.choices if every else None,
        merged=counts.merged,
    )


def _check_search(
    ctx: CheckContext,
    scenario: Scenario,
    mission: Mission,
    planner: CachingPlanner,
    deadline: float | None,
    on_progress: Callable[[SearchCounts], None] | None,
) -> Verdict:
    spec = ctx.spec
    found, counts = explore(mission, spec, planner, deadline=deadline, on_progress=on_progress)
    cov = _search_coverage(counts, planner, spec)
    if found is not None:
        j = found.judgement
        violation = Violation(step=j.step, agent=j.agent, what=j.reason)
        executor = Executor(mission, planner)
        return _violated(ctx, scenario, mission, executor, found.state, violation, cov)
    if counts.holds:
        # a merged state's runs are covered by the equivalent state explored before it
        merged = f"; {counts.merged} states merged with equivalent ones" if counts.merged else ""
        reason = (
            f"no run violates it ({counts.runs} runs covered, {counts.excluded} "
            f"excluded by the hypothesis{merged})"
        )
        return Verdict(ctx, "holds", reason, cov)
    reason = "the hypothesis admits no run" if counts.excluded else "no run reaches the conclusion"
    example = _vacuous_reason(mission, spec, planner)
    return Verdict(ctx, "vacuous", example or reason, cov)


def _vacuous_reason(mission: Mission, spec: PropertySpec, planner: CachingPlanner) -> str:
    """Why the undisturbed run is vacuous or excluded (the reason to show people)."""
    executor = Executor(mission, planner)
    state = executor.finish(executor.init())
    j = judge(mission, spec, state.records, final=True)
    return j.reason


def _own_run_fails(executor: Executor, spec: PropertySpec, states: Sequence[ExecState]) -> bool:
    env = executor.mission.envelope
    if env is None or env.max_events == 0:
        return False
    return survey(executor, spec, states, None).first_bad is not None


def _check_recoverability(
    ctx: CheckContext,
    scenario: Scenario,
    mission: Mission,
    planner: CachingPlanner,
    deadline: float | None,
) -> Verdict:
    executor = Executor(mission, planner)
    tree = None
    states: Sequence[ExecState] = undisturbed_run(executor)
    if ctx.spec.plans == "every-optimal" and not _own_run_fails(executor, ctx.spec, states):
        # the own run's choices are among every-optimal's: a bad disturbance there is one of
        # its counterexamples, found without listing the other runs
        tree = undisturbed_tree(executor, ctx.spec, deadline)
        states = tree.states
    env = mission.envelope
    if env is None or env.max_events == 0:
        reason = "the scenario's envelope allows no disturbance"
        return Verdict(ctx, "vacuous", reason, Coverage("explicit", True, disturbances=0))
    found = survey(executor, ctx.spec, states, deadline)
    cov = Coverage(
        "explicit",
        complete=True,
        disturbances=found.checked,
        solver_calls=planner.solver_calls,
        cache_hits=planner.hits,
        choice_points=None if tree is None else tree.choice_points,
        choices=None if tree is None else tree.choices,
    )
    if found.first_bad is not None:
        after, violation = found.first_bad
        verdict = _violated(ctx, scenario, mission, executor, after, violation, cov)
        return replace(verdict, profile=found.profile)
    if found.checked == 0:
        reason = "no disturbance of the envelope can happen in the undisturbed run"
        return Verdict(ctx, "vacuous", reason, cov, profile=found.profile)
    reason = f"all {found.checked} disturbances of the envelope are recoverable within the bound"
    return Verdict(ctx, "holds", reason, cov, profile=found.profile)


__all__ = ["check"]
