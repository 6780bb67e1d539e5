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

import contextlib
import itertools
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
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
    solver_calls: int = 0
    """Distinct planning problems the part's planner was asked (first asked in this part)."""
    cache_hits: int = 0
    """Planning calls its planner answered from its cache."""
    unknown: int = 0
    """Planning calls the solver could not answer."""

    def add(self, other: SearchCounts) -> None:
        """Add ``other``'s counts to these (the counts of two disjoint parts of a search)."""
        self.runs += other.runs
        self.states += other.states
        self.excluded += other.excluded
        self.vacuous += other.vacuous
        self.holds += other.holds
        for events, runs in other.sequences_by_events.items():
            self.sequences_by_events[events] = self.sequences_by_events.get(events, 0) + runs
        self.choice_points += other.choice_points
        self.choices += other.choices
        self.merged += other.merged
        self.solver_calls += other.solver_calls
        self.cache_hits += other.cache_hits
        self.unknown += other.unknown

    def branched(self, branches: int) -> None:
        if branches > 1:
            self.choice_points += 1
            self.choices += branches


def sum_counts(parts: Iterable[SearchCounts]) -> SearchCounts:
    """The counts of disjoint parts of a search, added up."""
    total = SearchCounts()
    for part in parts:
        total.add(part)
    return total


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


@dataclass(frozen=True)
class Subtree:
    """The runs whose first disturbance is ``events`` (one or more events at the same step)
    right after ``prefix``, a state of the undisturbed pass: one unit of work of a split
    search. ``index`` is its place in the order of :func:`split`; ``folded`` says that
    ``prefix``'s plan stood for several optimal plans (``plans: every-optimal`` with free
    tails folded), so a part must check the folded tails as the whole search would."""

    index: int
    prefix: ExecState
    events: tuple[DisturbanceEvent, ...]
    folded: bool = False


@dataclass(frozen=True)
class Split:
    """The undisturbed pass of a search and the subtrees it leaves: a violation found there
    (no subtree is then needed), its counts, and the subtrees in the search's order."""

    found: Found | None
    counts: SearchCounts
    subtrees: tuple[Subtree, ...]


@dataclass(frozen=True)
class PartResult:
    """What one subtree gave (:func:`explore_subtree`): its first violating run (fewest
    events, then depth first) among runs of at most ``cap`` events, or ``None``, and the
    counts of each pass it made (by number of events). A pass is exhaustive unless it found
    that run, and the passes come in order, so the counts of a pass do not depend on the
    cap the subtree was given, nor on anything outside the subtree."""

    index: int
    cap: int
    found: Found | None
    passes: dict[int, SearchCounts]


def max_events_of(mission: Mission, spec: PropertySpec) -> int:
    """How many events a run of ``spec``'s search may have (0 under perfect execution)."""
    env = mission.envelope
    return env.max_events if (env is not None and spec.disturbed) else 0


def split(
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    *,
    deadline: float | None = None,
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> Split:
    """The undisturbed pass (every run with no event) and the subtrees of the disturbed runs,
    by their first disturbance.

    The subtrees are listed in the depth-first order of the tree of all sequences (at a
    state: no event first, then :func:`event_combinations`): below a state of the
    undisturbed pass, the subtrees of its descendants come before its own, since its
    no-event child holds them; its own come in the order of the combinations. In that tree a
    subtree is a contiguous block, so the first violating run of the whole search (fewest
    events, then depth first) is the first, by (events, index), of the subtrees' own first
    violating runs (:func:`first_found`).

    Raises
    ------
    BudgetExceeded
        When ``deadline`` passes.
    """
    search = _Search(Executor(mission, planner), planner, spec, deadline, on_progress)
    every = spec.plans == "every-optimal"
    roots = search.executor.init_branches() if every else (search.executor.init(),)
    max_events = max_events_of(mission, spec)
    with search.pass_of(0):
        search.coverage.branched(len(roots))
        forest = search.walk(roots, 0, collect=max_events > 0)
    if search.found is not None:
        return Split(search.found, search.coverage, ())
    folded: set[object] = getattr(planner, "folded", set())
    subtrees: list[Subtree] = []

    def visit(node: _Prefix) -> None:
        for below in node.below:
            visit(below)
        state = node.state
        for combo in event_combinations(search.executor, state, max_events):
            subtrees.append(Subtree(len(subtrees), state, combo, state.plan in folded))

    for node in forest:
        visit(node)
    return Split(None, search.coverage, tuple(subtrees))


def explore_subtree(
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    subtree: Subtree,
    *,
    cap: int | None = None,
    deadline: float | None = None,
    on_progress: Callable[[SearchCounts], None] | None = None,
    seen: set[object] | None = None,
) -> PartResult:
    """Every run of ``subtree`` with at most ``cap`` events (default: the envelope's
    ``max_events``), in passes of exactly ``len(subtree.events)``, …, ``cap`` events, each
    depth first, until the first violating run. ``planner`` must be the subtree's own (its
    counts are the subtree's). States are merged (:func:`merge_key`) with those of ``seen``:
    the keys of the earlier subtrees of its group (:func:`groups`), which it extends; the
    group is fixed by the split, and an earlier subtree was explored at least as far as any
    pass of this one that counts, so what the subtree covers and counts does not depend on
    which subtrees ran where, or when.

    Raises
    ------
    BudgetExceeded
        When ``deadline`` passes.
    FoldedTailRead
        As the whole search would raise it.
    """
    search = _Search(Executor(mission, planner), planner, spec, deadline, on_progress)
    if seen is not None:
        search.seen = seen
    if subtree.folded and subtree.prefix.plan is not None:
        folded: set[object] | None = getattr(planner, "folded", None)
        if folded is not None:
            folded.add(subtree.prefix.plan)
    size = len(subtree.events)
    top = max_events_of(mission, spec) if cap is None else cap
    with search.pass_of(size):
        try:
            seeds = successors(
                search.executor,
                subtree.prefix,
                subtree.events,
                every=search.every,
                counts=search.coverage,
            )
        except DisturbanceError:
            # this combination cannot happen (e.g. it disables a step)
            return PartResult(subtree.index, top, None, search.passes)
        forest = search.walk(seeds, size, collect=size < top)
    for exact in range(size + 1, top + 1):
        if search.found is not None:
            break
        with search.pass_of(exact):
            forest = search.extend(forest, exact, collect=exact < top)
    return PartResult(subtree.index, top, search.found, search.passes)


GROUP_SIZE = 1
"""How many consecutive subtrees of a split search make one unit of work, sharing their
merged states (states are never merged across groups, so this number — not the number of
workers — decides the counts). 1, each subtree alone, is the finest split: on the road
mission's Theorem 2 (216 subtrees), groups of 7 merged 13 % fewer states away but took longer
on 2 workers (242 s against 218 s), the heavy subtrees of early disturbances coming last in
fewer, longer units (benchmarks/RESULTS.md)."""


def groups(subtrees: Sequence[Subtree]) -> tuple[tuple[Subtree, ...], ...]:
    """``subtrees`` cut into runs of :data:`GROUP_SIZE` consecutive ones (the last may be
    shorter)."""
    size = max(1, GROUP_SIZE)
    return tuple(tuple(subtrees[i : i + size]) for i in range(0, len(subtrees), size))


def first_found(results: Iterable[PartResult]) -> PartResult | None:
    """The subtree result holding the search's first violating run: fewest events, then the
    subtree's index (``None`` if no subtree has one)."""
    best: PartResult | None = None
    for r in results:
        if r.found is not None and (
            best is None
            or best.found is None
            or (len(r.found.events), r.index) < (len(best.found.events), best.index)
        ):
            best = r
    return best


def cap_of(subtree: Subtree, best: PartResult | None, max_events: int) -> int:
    """The most events per run ``subtree`` must still be explored with, given the first
    violating run found so far (``best``): every pass below that run's number of events
    ``n`` (a run with fewer events would come first), and pass ``n`` itself only before the
    subtree that holds it (an earlier subtree's run would come first). Below
    ``len(subtree.events)`` the subtree is not needed at all."""
    if best is None or best.found is None:
        return max_events
    n = len(best.found.events)
    return n if subtree.index < best.index else n - 1


def complete(subtrees: Sequence[Subtree], results: dict[int, PartResult], max_events: int) -> bool:
    """Whether ``results`` decide the search: every subtree still needed (its cap of
    :func:`cap_of` at least its first events) has a result made with at least that cap (or
    one that stopped at a violating run, which has at least as many events as the first
    one)."""
    best = first_found(results.values())
    for t in subtrees:
        cap = cap_of(t, best, max_events)
        if cap < len(t.events):
            continue
        r = results.get(t.index)
        if r is None or (r.cap < cap and r.found is None):
            return False
    return True


def counted(
    split_: Split, results: dict[int, PartResult], max_events: int
) -> tuple[Found | None, SearchCounts]:
    """The search's first violating run and its counts: the undisturbed pass's, every
    subtree's passes below that run's number of events ``n``, and pass ``n`` of the subtrees
    up to the one that holds the run (everything, when no run violates): what the search
    made in the order of one process, whichever subtrees ran, with which caps, and where.

    Raises
    ------
    ValueError
        When ``results`` do not decide the search (:func:`complete`).
    """
    if split_.found is not None:
        return split_.found, split_.counts
    if not complete(split_.subtrees, results, max_events):
        raise ValueError("the subtrees' results do not decide the search yet")
    best = first_found(results.values())
    total = sum_counts([split_.counts])
    for r in results.values():
        # the run's own subtree counts its pass n up to the run
        last = max_events if r is best else cap_of(split_.subtrees[r.index], best, max_events)
        for exact, counts in r.passes.items():
            if exact <= last:
                total.add(counts)
    return (None if best is None else best.found), total


def explore(
    mission: Mission,
    spec: PropertySpec,
    new_planner: Callable[[], CachingPlanner],
    *,
    deadline: float | None = None,
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> tuple[Found | None, SearchCounts]:
    """Explore every run of ``mission`` (disturbance sequences of the envelope, or only the
    undisturbed run when ``spec`` assumes perfect execution) and judge each.

    The undisturbed pass first, then the subtrees of :func:`split` one after the other, in
    their order (those of a group sharing their merged states), each with a planner of its
    own (from ``new_planner``, so its counts are its own) and the cap :func:`cap_of` gives at
    that point, skipping those no longer needed: the counts are those of :func:`counted`, the
    same as when the groups run on several workers.

    Returns
    -------
    (Found | None, SearchCounts)
        The first violating run found (fewest events first), and what was covered.

    Raises
    ------
    BudgetExceeded
        When ``deadline`` (a ``time.monotonic()`` value) passes.
    """
    top = max_events_of(mission, spec)
    split_ = split(mission, spec, new_planner(), deadline=deadline, on_progress=on_progress)
    results: dict[int, PartResult] = {}
    if split_.found is None:
        for group in groups(split_.subtrees):
            seen: set[object] = set()
            for subtree in group:
                cap = cap_of(subtree, first_found(results.values()), top)
                if cap >= len(subtree.events):
                    results[subtree.index] = explore_subtree(
                        mission,
                        spec,
                        new_planner(),
                        subtree,
                        cap=cap,
                        deadline=deadline,
                        on_progress=on_progress,
                        seen=seen,
                    )
    return counted(split_, results, top)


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
        planner: CachingPlanner,
        spec: PropertySpec,
        deadline: float | None,
        on_progress: Callable[[SearchCounts], None] | None,
    ) -> None:
        self.executor = executor
        self.planner = planner
        self.mission = executor.mission
        self.spec = spec
        self.every = spec.plans == "every-optimal"
        self.deadline = deadline
        self.on_progress = on_progress
        self.passes: dict[int, SearchCounts] = {}
        self.coverage = SearchCounts()
        """The counts of the pass being made (:meth:`pass_of`)."""
        self.found: Found | None = None
        # the key holds the number of events, so keys of different passes never meet
        self.seen: set[object] = set()

    @contextlib.contextmanager
    def pass_of(self, exact: int) -> Iterator[None]:
        """Count what the block does as pass ``exact``, the planner's new problems included."""
        self.coverage = counts = self.passes.setdefault(exact, SearchCounts())
        planner = self.planner
        before = (planner.solver_calls, planner.hits, planner.unknown)
        try:
            yield
        finally:
            counts.solver_calls += planner.solver_calls - before[0]
            counts.cache_hits += planner.hits - before[1]
            counts.unknown += planner.unknown - before[2]

    def total(self) -> SearchCounts:
        """The counts of every pass so far (what progress shows)."""
        return sum_counts(self.passes.values())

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
                self.on_progress(self.total())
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
