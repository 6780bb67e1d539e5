"""The search over disturbances: every sequence in the envelope, explored explicitly.

Runs are explored depth first from the shared prefix (the executor is a pure function on
immutable states, so a branch costs only its own steps), sequences with fewer events first
(a counterexample found has as few disturbances as possible), and every planner call is cached
by its planning problem (𝒪 is a function of the problem), so branches that reach the same
question ask the solver once. A branch stops as soon as the property's judgement is decided:
the events of later steps cannot change it, so stopping early loses no coverage. A state with
the key of one already explored (the same future, judged alike: :func:`merge_key`) is not
explored again, whichever choices or disturbances led to it, and a pass of ``n`` events starts
from the prefixes the lower passes left instead of walking them again.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator, Sequence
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
    """States not explored again because an equivalent one was (the same key, see
    :func:`merge_key`, and the same judgement)."""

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
    executor: Executor, state: ExecState, budget: int, *, least: int = 1
) -> Iterator[tuple[DisturbanceEvent, ...]]:
    """Every set of events the envelope allows at the next step, with ``least`` to ``budget``
    events, in a fixed order (fewer events first, agents in scenario order, options in
    envelope order)."""
    options = executor.disturbance_options(state)
    agents = list(options)
    for size in range(max(least, 1), min(budget, len(agents)) + 1):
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

    The runs are explored in passes of exactly 0, 1, …, ``max_events`` events, each pass in
    the depth-first order of the tree of all sequences (at a state: no event first, then the
    combinations of :func:`event_combinations`), so the first violating run found has the
    fewest events and is the first such run in that order. A pass does not walk the states
    of the lower passes again: it starts from the prefix tree they left (:class:`_Prefix`),
    the states at which events can still be placed. A state whose key (:func:`merge_key`,
    and its judgement) equals that of one already explored is not explored again.

    Returns
    -------
    (Found | None, SearchCounts)
        The first violating run found (fewest events first), and what was covered.

    Raises
    ------
    BudgetExceeded
        When ``deadline`` (a ``time.monotonic()`` value) passes.
    """
    search = _Search(Executor(mission, planner), spec, deadline, on_progress)
    every = spec.plans == "every-optimal"
    roots = search.executor.init_branches() if every else (search.executor.init(),)
    env = mission.envelope
    max_events = env.max_events if (env is not None and spec.disturbed) else 0
    search.coverage.branched(len(roots))
    forest = search.walk(roots, 0, collect=max_events > 0)
    for exact in range(1, max_events + 1):
        if search.found is not None:
            break
        forest = search.extend(forest, exact, collect=exact < max_events)
    return search.found, search.coverage


def merge_key(mission: Mission, spec: PropertySpec, state: ExecState) -> object:
    """Two states with equal keys have the same future and every extension of their runs is
    judged alike: exploring one is exploring both. The key holds exactly what the executor
    reads of a run state — the last realized joint state (not the earlier ones), the eigen
    plans, beliefs, the planner's plan, lost agents, last syncs, the sites each agent visited
    since its last sync (what its next upload lists; earlier visits are read only by the
    outcome), confirmed sites, the *number* of events used (``max_events``; the one event per
    agent and step rule only sees this step's events), and whether the run is over — and of
    its records what the property reads once the run goes on (:func:`~syncguard.verifier.
    properties.judged_part`). Not the aborts, the events themselves, or the records, which
    only the trace of a found run shows: that trace comes from the state found, which is
    always the first of its key. So choices and disturbance sequences that differ only in
    what nothing reads any more (a plan the planner replaced, an eigen plan a new plan
    overwrote, a recovery path once walked, a disturbance once recovered from) meet here."""
    since_sync = frozenset(
        (agent, site)
        for step, agent, site in state.visits
        if step > state.last_sync[mission.index(agent)]
    )
    fields = (
        state.step,
        state.realized[-1],
        state.eigen,
        state.beliefs,
        state.plan,
        state.lost,
        state.last_sync,
        since_sync,
        state.confirmed,
        len(state.events),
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


@dataclass
class _Prefix:
    """A state explored in an earlier pass at which the next pass can still place events
    (pending, and enough steps of the envelope left: :func:`_can_still_place`), with the
    states of that kind below it in depth-first order: what the next pass needs of the lower
    passes' trees to hang its new events on."""

    state: ExecState
    below: list[_Prefix]


class _Search:
    """The state of one :func:`explore`: the counts, the keys seen, the violation found."""

    def __init__(
        self,
        executor: Executor,
        spec: PropertySpec,
        deadline: float | None,
        on_progress: Callable[[SearchCounts], None] | None,
    ) -> None:
        self.executor = executor
        self.mission = executor.mission
        self.spec = spec
        self.every = spec.plans == "every-optimal"
        self.deadline = deadline
        self.on_progress = on_progress
        self.coverage = SearchCounts()
        self.found: Found | None = None
        # the key holds the number of events, so keys of different passes never meet
        self.seen: set[object] = set()

    def extend(self, forest: list[_Prefix], exact: int, *, collect: bool) -> list[_Prefix]:
        """Pass ``exact``: below every prefix state, depth first, the combinations that bring
        its events to exactly ``exact``. In the tree of all sequences a state's combinations
        of that size are its last children, so they come after everything below its other
        children; they are computed when the state is reached (preorder), as a walk of the
        whole tree would, so a planning call that raises does so at the same point."""
        out: list[_Prefix] = []
        for node in forest:
            kept = self._extend(node, exact, collect)
            if self.found is not None:
                return []
            if kept is not None:
                out.append(kept)
        return out

    def _extend(self, node: _Prefix, exact: int, collect: bool) -> _Prefix | None:
        state = node.state
        used = len(state.events)
        owed = exact - used
        seeds: list[ExecState] = []
        for combo in event_combinations(self.executor, state, owed, least=owed):
            try:
                after = successors(
                    self.executor, state, combo, every=self.every, counts=self.coverage
                )
            except DisturbanceError:
                continue  # this combination cannot happen (e.g. it disables a step)
            seeds.extend(after)
        below = self.extend(node.below, exact, collect=collect)
        if self.found is not None:
            return None
        below += self.walk(seeds, exact, collect=collect)
        # a state that cannot place one more event has no descendant that can
        if collect and _can_still_place(self.mission, state, exact + 1 - used):
            return _Prefix(state, below)
        return None

    def walk(self, seeds: Sequence[ExecState], exact: int, *, collect: bool) -> list[_Prefix]:
        """Depth-first from ``seeds`` (states with ``exact`` events) with no further event:
        judge and count every run; the prefix tree of the states where a later pass can
        place an event (``collect``)."""
        mission, spec, coverage = self.mission, self.spec, self.coverage
        top: list[_Prefix] = []
        stack: list[tuple[ExecState, list[_Prefix] | None]] = [
            (s, top if collect else None) for s in reversed(seeds)
        ]
        while stack:
            state, parent = stack.pop()
            verdict = judge(mission, spec, state.records, final=state.finished)
            key = (merge_key(mission, spec, state), verdict.kind)
            if key in self.seen:
                coverage.merged += 1
                continue
            self.seen.add(key)
            coverage.states += 1
            if self.deadline is not None and time.monotonic() > self.deadline:
                raise BudgetExceeded("time budget exhausted")
            if self.on_progress is not None and coverage.states % 64 == 0:
                self.on_progress(coverage)
            if verdict == PENDING and state.finished:
                raise AssertionError("a finished run must be judged")
            if verdict != PENDING or state.finished:
                coverage.runs += 1
                by_events = coverage.sequences_by_events
                by_events[exact] = by_events.get(exact, 0) + 1
                if verdict.kind == "excluded":
                    coverage.excluded += 1
                elif verdict.kind == "vacuous":
                    coverage.vacuous += 1
                elif verdict.kind == "satisfied":
                    coverage.holds += 1
                else:
                    self.found = Found(state, verdict, state.events)
                    return []
                continue
            below: list[_Prefix] | None = None
            if parent is not None and _can_still_place(mission, state, 1):
                below = []
                parent.append(_Prefix(state, below))
            after = successors(self.executor, state, (), every=self.every, counts=coverage)
            stack.extend((s, below) for s in reversed(after))
        return top


def _can_still_place(mission: Mission, state: ExecState, remaining: int) -> bool:
    env = mission.envelope
    if env is None:
        return False
    steps_left = env.last - max(env.first, state.step + 1) + 1
    return steps_left > 0 and steps_left * len(env.agents) >= remaining
