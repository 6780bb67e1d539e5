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
from syncguard.verifier.properties import PENDING, Judgement, judge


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
    root = executor.init()
    env = mission.envelope
    max_events = env.max_events if (env is not None and spec.disturbed) else 0
    for exact in range(max_events + 1):
        found = _explore_exactly(executor, spec, root, exact, coverage, deadline, on_progress)
        if found is not None:
            return found, coverage
    return None, coverage


def _explore_exactly(
    executor: Executor,
    spec: PropertySpec,
    root: ExecState,
    exact: int,
    coverage: SearchCounts,
    deadline: float | None,
    on_progress: Callable[[SearchCounts], None] | None,
) -> Found | None:
    """Depth-first over runs with exactly ``exact`` disturbance events."""
    mission = executor.mission
    stack: list[ExecState] = [root]
    while stack:
        state = stack.pop()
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
                    children.append(executor.step(state, combo))
                except DisturbanceError:
                    continue  # this combination cannot happen (e.g. it disables a step)
        children.insert(0, executor.step(state, ()))
        stack.extend(reversed(children))
    return None


def _can_still_place(mission: Mission, state: ExecState, remaining: int) -> bool:
    env = mission.envelope
    if env is None:
        return False
    steps_left = env.last - max(env.first, state.step + 1) + 1
    return steps_left > 0 and steps_left * len(env.agents) >= remaining
