"""The search over disturbances: every sequence in the envelope, explored explicitly.

Runs are explored depth first from the shared prefix (the executor is a pure function on
immutable states, so a branch costs only its own steps), sequences with fewer events first
(a counterexample found has as few disturbances as possible), and every planner call is cached
by its planning problem (𝒪 is a function of the problem), so branches that reach the same
question ask the solver once. A branch stops as soon as the property's judgement is decided:
the events of later steps cannot change it, so stopping early loses no coverage.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from syncguard.executor import ExecState, Executor
from syncguard.model import DisturbanceError, DisturbanceEvent, Mission
from syncguard.model.exceptions import BudgetExceeded
from syncguard.model.properties import PropertySpec
from syncguard.planner.cache import CachingPlanner
from syncguard.verifier.properties import PENDING, Judgement, judge, judged_part


@dataclass
class SearchCounts:
    """How much of the bound a search covered, counted as it goes (the verdict's
    :class:`~syncguard.verifier.verdict.Coverage` is made from it)."""

    runs: int = 0
    states: int = 0
    excluded: int = 0
    vacuous: int = 0
    holds: int = 0
    sequences_by_events: dict[int, int] = field(default_factory=dict)
    choice_points: int = 0
    """``plans: every-optimal``: steps at which the run branched on a choice (several optimal
    plans, or several shortest recovery paths)."""
    choices: int = 0
    """``plans: every-optimal``: the branches taken at those steps, all together."""
    merged: int = 0
    """``plans: every-optimal``: states not explored again because an equivalent one was (the
    same run state and the same judged part of the records; see :func:`merge_key`)."""

    def branched(self, branches: int) -> None:
        if branches > 1:
            self.choice_points += 1
            self.choices += branches


class FoldedTailRead(Exception):
    """A planning call found no plan right after a choice that stood for several optimal
    plans differing only in free agents' tails (``CachingPlanner.folded``): those tails are
    now read, so the check must be made again with every optimal plan on its own."""


def check_folded(executor: Executor, state: ExecState, children: tuple[ExecState, ...]) -> None:
    """Raise :class:`FoldedTailRead` if ``state``'s plan stands for several and a child's
    planning call found none (the only way its free tails are read)."""
    folded: set[object] | None = getattr(executor.planner, "folded", None)
    if not folded or state.plan not in folded:
        return
    for child in children:
        record = child.records[-1]
        if record.planner_called and not record.plan_found:
            raise FoldedTailRead(f"no plan at step {record.step} after a folded choice")


@dataclass(frozen=True)
class Found:
    """A violating run: its final state, the judgement, and the events that made it."""

    state: ExecState
    judgement: Judgement
    events: tuple[DisturbanceEvent, ...]


def event_combinations(
    executor: Executor, state: ExecState, budget: int
) -> Iterator[tuple[DisturbanceEvent, ...]]:
    """Every set of events the envelope allows at the next step, with at most ``budget``
    events, in a fixed order (agents in scenario order, options in envelope order)."""
    options = executor.disturbance_options(state)
    agents = list(options)
    for size in range(1, min(budget, len(agents)) + 1):
        for chosen in itertools.combinations(agents, size):
            for combo in itertools.product(*(options[a] for a in chosen)):
                yield tuple(combo)


def explore(
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    *,
    deadline: float | None = None,
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> tuple[Found | None, SearchCounts]:
    """Explore every run of ``mission`` (disturbance sequences of the envelope, or only the
    undisturbed run when ``spec`` assumes perfect execution) and judge each.

    Returns
    -------
    (Found | None, SearchCounts)
        The first violating run found (fewest events first), and what was covered.

    Raises
    ------
    BudgetExceeded
        When ``deadline`` (a ``time.monotonic()`` value) passes.
    """
    executor = Executor(mission, planner)
    coverage = SearchCounts()
    every = spec.plans == "every-optimal"
    roots = executor.init_branches() if every else (executor.init(),)
    env = mission.envelope
    max_events = env.max_events if (env is not None and spec.disturbed) else 0
    for exact in range(max_events + 1):
        if exact == 0:
            coverage.branched(len(roots))
        found = _explore_exactly(executor, spec, roots, exact, coverage, deadline, on_progress)
        if found is not None:
            return found, coverage
    return None, coverage


def merge_key(mission: Mission, spec: PropertySpec, state: ExecState) -> object:
    """Two states with equal keys have the same future (the executor reads every field of a
    run state but its records) and every extension of their runs is judged alike (the
    records agree on :func:`~syncguard.verifier.properties.judged_part`): exploring one is
    exploring both. Choices that differ only in what nothing reads any more (a plan the
    planner replaced, an eigen plan a new plan overwrote, a recovery path's inner states once
    passed) meet here."""
    fields = (
        state.step,
        state.realized,
        state.eigen,
        state.beliefs,
        state.plan,
        state.lost,
        state.last_sync,
        state.visits,
        state.confirmed,
        state.events,
        state.aborts,
        state.finished,
    )
    return fields, judged_part(mission, spec, state.records)


def successors(
    executor: Executor,
    state: ExecState,
    events: tuple[DisturbanceEvent, ...],
    *,
    every: bool,
    counts: SearchCounts | None = None,
) -> tuple[ExecState, ...]:
    """The states after the next step with ``events``: the one of syncguard's own choices, or
    (``every``) one per choice of optimal plan and shortest recovery path."""
    if not every:
        return (executor.step(state, events),)
    out = executor.branches(state, events)
    check_folded(executor, state, out)
    if counts is not None:
        counts.branched(len(out))
    return out


def _explore_exactly(
    executor: Executor,
    spec: PropertySpec,
    roots: tuple[ExecState, ...],
    exact: int,
    coverage: SearchCounts,
    deadline: float | None,
    on_progress: Callable[[SearchCounts], None] | None,
) -> Found | None:
    """Depth-first over runs with exactly ``exact`` disturbance events."""
    mission = executor.mission
    every = spec.plans == "every-optimal"
    # a branch point is counted once, in the pass of the events it has (its own pass)
    stack: list[ExecState] = list(reversed(roots))
    seen: set[object] = set()
    while stack:
        state = stack.pop()
        if every:
            key = merge_key(mission, spec, state)
            if key in seen:
                if len(state.events) == exact:
                    coverage.merged += 1
                continue
            seen.add(key)
        coverage.states += 1
        if deadline is not None and time.monotonic() > deadline:
            raise BudgetExceeded("time budget exhausted")
        if on_progress is not None and coverage.states % 64 == 0:
            on_progress(coverage)
        used = len(state.events)
        verdict = judge(mission, spec, state.records, final=state.finished)
        if verdict == PENDING and state.finished:
            raise AssertionError("a finished run must be judged")
        if verdict != PENDING or state.finished:
            if used != exact:
                continue  # counted in the pass with its own number of events
            coverage.runs += 1
            coverage.sequences_by_events[exact] = coverage.sequences_by_events.get(exact, 0) + 1
            if verdict.kind == "excluded":
                coverage.excluded += 1
            elif verdict.kind == "vacuous":
                coverage.vacuous += 1
            elif verdict.kind == "satisfied":
                coverage.holds += 1
            else:
                return Found(state, verdict, state.events)
            continue
        remaining = exact - used
        if remaining and not _can_still_place(mission, state, remaining):
            continue  # not enough steps left in the envelope for the events still owed
        children: list[ExecState] = []
        if remaining:
            for combo in event_combinations(executor, state, remaining):
                try:
                    after = successors(executor, state, combo, every=every, counts=coverage)
                except DisturbanceError:
                    continue  # this combination cannot happen (e.g. it disables a step)
                children.extend(after)
        mine = coverage if used == exact else None
        children[:0] = successors(executor, state, (), every=every, counts=mine)
        stack.extend(reversed(children))
    return None


def _can_still_place(mission: Mission, state: ExecState, remaining: int) -> bool:
    env = mission.envelope
    if env is None:
        return False
    steps_left = env.last - max(env.first, state.step + 1) + 1
    return steps_left > 0 and steps_left * len(env.agents) >= remaining
