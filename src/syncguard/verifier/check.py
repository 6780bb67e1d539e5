"""Checking one property of one scenario: the verdict, with its bound, coverage and trace."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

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
from syncguard.verifier.search import (
    FoldedTailRead,
    Found,
    PartResult,
    SearchCounts,
    Split,
    Subtree,
    cap_of,
    complete,
    counted,
    explore_subtree,
    first_found,
    groups,
    max_events_of,
    split,
    sum_counts,
)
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

    The search is the one a pool of workers makes (:func:`begin_check`, then
    :func:`check_subtree` for each subtree still needed, in order, then
    :func:`conclude_check`), made here in one process: the verdict and every byte of its
    report are the same.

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
    job = CheckJob(scenario, spec, expect, location, budget_seconds, start)
    try:
        return _check_in_turn(job, fold=True, on_progress=on_progress)
    except FoldedTailRead:
        # a replan failed where a folded plan's free tails would be read: every optimal
        # plan on its own, from the start
        return _check_in_turn(job, fold=False, on_progress=on_progress)


@dataclass(frozen=True)
class CheckJob:
    """One check as the units of work of a split search see it: the scenario, the property,
    the ``check:`` entry's expectation and position, and the budget from ``started`` (a
    ``time.monotonic()`` value of the process that made the job)."""

    scenario: Scenario
    spec: PropertySpec
    expect: Status | None = None
    location: Location | None = None
    budget_seconds: float | None = None
    started: float = 0.0
    whole_budget: float | None = None
    """The check's whole budget, when ``budget_seconds`` is what was left of it for one unit
    (what an ``unknown`` reason names)."""

    @property
    def deadline(self) -> float | None:
        return None if self.budget_seconds is None else self.started + self.budget_seconds

    def mission(self) -> Mission:
        return planned_by(self.scenario.mission, self.spec.algorithm)

    def context(self) -> CheckContext:
        where = Location() if self.location is None else self.location
        return CheckContext.of(
            self.scenario, self.spec, self.mission(), expect=self.expect, location=where
        )

    def planner(self, *, fold: bool) -> CachingPlanner:
        """A fresh planner for one unit of work (its counts are that unit's alone)."""
        deadline = self.deadline
        timeout_ms = None if deadline is None else max(1, int((deadline - time.monotonic()) * 1000))
        mission = self.mission()
        planner = CachingPlanner(mission, timeout_ms=timeout_ms)
        if fold and self.spec.plans == "every-optimal":
            planner.free_tails = free_tail_agents(mission)
        return planner


@dataclass(frozen=True)
class Begun:
    """The first unit of a split search (:func:`begin_check`): the undisturbed pass and the
    subtrees it leaves, and why the undisturbed run is vacuous (the reason a ``vacuous``
    verdict gives)."""

    split: Split
    vacuous_reason: str
    fold: bool
    max_events: int

    def cap(self, subtree: Subtree, parts: dict[int, CheckedPart]) -> int | None:
        """The cap ``subtree`` is to be explored with now, given the ``parts`` done, or
        ``None`` when it is no longer needed (:func:`~syncguard.verifier.search.cap_of`)."""
        best = first_found(p.part for p in parts.values())
        cap = cap_of(subtree, best, self.max_events)
        return cap if cap >= len(subtree.events) else None

    def complete(self, parts: dict[int, CheckedPart]) -> bool:
        """Whether ``parts`` decide the search."""
        return complete(self.split.subtrees, _results(parts), self.max_events)


@dataclass(frozen=True)
class CheckedPart:
    """One subtree checked (:func:`check_subtree`): its result and, when it holds a violating
    run, the ``violated`` verdict of that run with the trace the executor confirmed (its
    coverage that of the subtree alone, until :func:`conclude_check` puts the check's)."""

    part: PartResult
    verdict: Verdict | None = None


def searched(spec: PropertySpec) -> bool:
    """Whether ``spec`` is decided by the search over disturbance sequences, which can be
    split into subtrees (the others are one unit of work each)."""
    return spec.name not in ("plan", "recoverability")


def begin_check(
    job: CheckJob,
    *,
    fold: bool = True,
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> Verdict | Begun:
    """The first unit of work of ``job``: its verdict if that needs no subtree (a property
    the search does not decide, a violation of the undisturbed pass, or an envelope with no
    subtree), else the subtrees to check.

    Raises
    ------
    FoldedTailRead
        The check must be made again with ``fold=False``.
    """
    if not searched(job.spec):
        return _whole(job, fold=fold)
    ctx, mission = job.context(), job.mission()
    planner = job.planner(fold=fold)
    try:
        split_ = split(mission, job.spec, planner, deadline=job.deadline, on_progress=on_progress)
    except BudgetExceeded as exc:
        return _budget_verdict(job, exc)
    begun = Begun(
        split_, _vacuous_reason(mission, job.spec, planner), fold, max_events_of(mission, job.spec)
    )
    if split_.found is not None or not split_.subtrees:
        found, counts = counted(split_, {}, begun.max_events)
        return _searched_verdict(job, ctx, begun, found, counts)
    return begun


def check_subtree(
    job: CheckJob,
    subtree: Subtree,
    cap: int,
    *,
    fold: bool = True,
    on_progress: Callable[[SearchCounts], None] | None = None,
    seen: set[object] | None = None,
) -> CheckedPart | Verdict:
    """One subtree of ``job``'s search: its result, with the confirmed ``violated`` verdict
    of its first violating run if it has one; or the ``unknown`` verdict of the whole check
    if the budget ran out. ``seen``: the merged states of the earlier subtrees of its group.

    Raises
    ------
    FoldedTailRead
        The check must be made again with ``fold=False``.
    """
    mission = job.mission()
    planner = job.planner(fold=fold)
    try:
        part = explore_subtree(
            mission,
            job.spec,
            planner,
            subtree,
            cap=cap,
            deadline=job.deadline,
            on_progress=on_progress,
            seen=seen,
        )
    except BudgetExceeded as exc:
        return _budget_verdict(job, exc)
    if part.found is None:
        return CheckedPart(part)
    j = part.found.judgement
    violation = Violation(step=j.step, agent=j.agent, what=j.reason)
    executor = Executor(mission, planner)
    ctx = job.context()
    cov = _search_coverage(sum_counts(part.passes.values()), job.spec)
    verdict = _violated(ctx, job.scenario, mission, executor, part.found.state, violation, cov)
    return CheckedPart(part, verdict)


def check_group(
    job: CheckJob,
    group: Sequence[tuple[Subtree, int]],
    *,
    fold: bool = True,
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> tuple[CheckedPart, ...] | Verdict:
    """The subtrees of one group (:func:`~syncguard.verifier.search.groups`), each with its
    cap, in order, sharing their merged states: their results, or the ``unknown`` verdict of
    the whole check if the budget ran out."""
    seen: set[object] = set()
    out: list[CheckedPart] = []
    for subtree, cap in group:
        checked = check_subtree(job, subtree, cap, fold=fold, on_progress=on_progress, seen=seen)
        if isinstance(checked, Verdict):
            return checked
        out.append(checked)
    return tuple(out)


def conclude_check(job: CheckJob, begun: Begun, parts: dict[int, CheckedPart]) -> Verdict:
    """The verdict of ``job`` from its subtrees' results (every subtree that may hold the
    first violating run: :func:`~syncguard.verifier.search.complete`): made of data only, so
    the process that gathers the parts can make it.

    Raises
    ------
    ValueError
        When ``parts`` do not decide the search yet.
    """
    found, counts = counted(begun.split, _results(parts), begun.max_events)
    best = first_found(p.part for p in parts.values())
    verdict = None if best is None else parts[best.index].verdict
    return _searched_verdict(job, job.context(), begun, found, counts, verdict)


def _check_in_turn(
    job: CheckJob, *, fold: bool, on_progress: Callable[[SearchCounts], None] | None
) -> Verdict:
    """:func:`begin_check`, :func:`check_subtree` for each subtree still needed, in order,
    and :func:`conclude_check`, in this process."""
    progress = _Running(on_progress)
    begun = begin_check(job, fold=fold, on_progress=progress.part(-1))
    if isinstance(begun, Verdict):
        return begun
    parts: dict[int, CheckedPart] = {}
    for group in groups(begun.split.subtrees):
        seen: set[object] = set()
        for subtree in group:
            cap = begun.cap(subtree, parts)
            if cap is None:
                continue
            report = progress.part(subtree.index)
            checked = check_subtree(
                job, subtree, cap, fold=begun.fold, on_progress=report, seen=seen
            )
            if isinstance(checked, Verdict):
                return checked  # the budget ran out
            parts[subtree.index] = checked
    return conclude_check(job, begun, parts)


def _results(parts: dict[int, CheckedPart]) -> dict[int, PartResult]:
    return {i: p.part for i, p in parts.items()}


class _Running:
    """Progress of a search made of parts: each part's latest counts, added up."""

    def __init__(self, on_progress: Callable[[SearchCounts], None] | None) -> None:
        self.on_progress = on_progress
        self.latest: dict[int, SearchCounts] = {}

    def part(self, index: int) -> Callable[[SearchCounts], None] | None:
        if self.on_progress is None:
            return None

        def report(counts: SearchCounts) -> None:
            self.latest[index] = counts
            assert self.on_progress is not None
            self.on_progress(sum_counts(self.latest.values()))

        return report


def _budget_verdict(job: CheckJob, exc: BudgetExceeded) -> Verdict:
    # the time budget says how long it was; a count limit (plans: every-optimal) says itself
    budget = job.budget_seconds if job.whole_budget is None else job.whole_budget
    timed = budget is not None and str(exc) == "time budget exhausted"
    reason = f"{exc} after {budget} s" if timed else str(exc)
    verdict = Verdict(job.context(), "unknown", reason, Coverage("explicit", complete=False))
    return replace(verdict, seconds=time.monotonic() - job.started)


def _whole(job: CheckJob, *, fold: bool) -> Verdict:
    """A check that is one unit of work (``plan``, ``recoverability``)."""
    ctx, mission = job.context(), job.mission()
    planner = job.planner(fold=fold)
    try:
        verdict = _decide(ctx, job.scenario, mission, planner, job.deadline)
    except BudgetExceeded as exc:
        return _budget_verdict(job, exc)
    if planner.unknown and verdict.status == "holds":
        reason = f"the solver gave no answer on {planner.unknown} planning call(s)"
        verdict = Verdict(ctx, "unknown", reason, verdict.coverage)
    return replace(verdict, seconds=time.monotonic() - job.started)


def _searched_verdict(
    job: CheckJob,
    ctx: CheckContext,
    begun: Begun,
    found: Found | None,
    counts: SearchCounts,
    violated: Verdict | None = None,
) -> Verdict:
    """The verdict of a search from its first violating run and counts; ``violated`` is that
    run's confirmed verdict when a subtree made it (else it is made here)."""
    spec = job.spec
    cov = _search_coverage(counts, spec)
    if found is not None:
        if violated is None:
            j = found.judgement
            violation = Violation(step=j.step, agent=j.agent, what=j.reason)
            mission = job.mission()
            executor = Executor(mission, job.planner(fold=begun.fold))
            violated = _violated(ctx, job.scenario, mission, executor, found.state, violation, cov)
        trace = None if violated.trace is None else replace(violated.trace, coverage=cov)
        verdict = replace(violated, coverage=cov, trace=trace)
    elif counts.holds:
        # a merged state's runs are covered by the equivalent state explored before it
        merged = f"; {counts.merged} states merged with equivalent ones" if counts.merged else ""
        reason = (
            f"no run violates it ({counts.runs} runs covered, {counts.excluded} "
            f"excluded by the hypothesis{merged})"
        )
        verdict = Verdict(ctx, "holds", reason, cov)
    else:
        reason = (
            "the hypothesis admits no run" if counts.excluded else "no run reaches the conclusion"
        )
        verdict = Verdict(ctx, "vacuous", begun.vacuous_reason or reason, cov)
    if counts.unknown and verdict.status == "holds":
        reason = f"the solver gave no answer on {counts.unknown} planning call(s)"
        verdict = Verdict(ctx, "unknown", reason, verdict.coverage)
    return replace(verdict, seconds=time.monotonic() - job.started)


def _decide(
    ctx: CheckContext,
    scenario: Scenario,
    mission: Mission,
    planner: CachingPlanner,
    deadline: float | None,
) -> Verdict:
    if ctx.spec.name == "plan":
        return _check_plan(ctx, scenario, mission, planner)
    return _check_recoverability(ctx, scenario, mission, planner, deadline)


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


def _search_coverage(counts: SearchCounts, spec: PropertySpec) -> Coverage:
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
        solver_calls=counts.solver_calls,
        cache_hits=counts.cache_hits,
        choice_points=counts.choice_points if every else None,
        choices=counts.choices if every else None,
        merged=counts.merged,
    )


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


__all__ = [
    "Begun",
    "CheckJob",
    "CheckedPart",
    "begin_check",
    "check",
    "check_group",
    "check_subtree",
    "conclude_check",
    "searched",
]
