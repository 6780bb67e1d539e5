"""The units of work of a ``verify`` run, and the bookkeeping that turns their results into
verdicts, whatever runs them (worker processes of :mod:`syncguard.verifier.isolate`, or a Dask
cluster: :mod:`syncguard.verifier.cluster`).

A check is one unit (``begin``) unless the search decides it and its envelope leaves subtrees
(:func:`~syncguard.verifier.search.split`): then ``begin`` makes the undisturbed pass and
lists the subtrees, and each subtree still needed is a ``part``, handed out in the search's
order with the cap :func:`~syncguard.verifier.search.cap_of` gives at that moment. When the
parts decide the search, :func:`~syncguard.verifier.check.conclude_check` makes the verdict
from data alone. Which parts ran where, in which order, and with which caps changes neither
the verdict nor a count (:func:`~syncguard.verifier.search.counted`), so every output byte is
the same for any number of workers.
"""

from __future__ import annotations

import heapq
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Literal

from syncguard.scenario import CheckEntry, Scenario, load_scenario
from syncguard.verifier.check import (
    Begun,
    CheckedPart,
    CheckJob,
    begin_check,
    check_group,
    conclude_check,
)
from syncguard.verifier.properties import planned_by
from syncguard.verifier.search import FoldedTailRead, SearchCounts, Subtree, groups
from syncguard.verifier.verdict import CheckContext, Coverage, Verdict

TEST_SLEEP_ENV = "SYNCGUARD_TEST_SLEEP"
"""Environment variable of the test-only sleep hook (seconds, in the worker, before a check's
first unit)."""


@dataclass(frozen=True)
class Task:
    """One check for the workers: the scenario file (with the hash the parent loaded), the
    ``check:`` entry, and the budget."""

    path: str
    sha256: str
    entry: CheckEntry
    budget_seconds: float | None = None


@dataclass(frozen=True)
class CheckFailure:
    """A check that gave no verdict because of a bug (an exception in the worker, or the worker
    died). Never a verdict: the command reports it as an internal error."""

    message: str
    details: str = ""
    seconds: float = 0.0


Outcome = Verdict | CheckFailure
"""What a check gives: its verdict, or the failure of a buggy check."""


@dataclass(frozen=True)
class Done:
    """A finished check of a pool's ``run_all``.

    Attributes
    ----------
    index
        The check's position in the work given.
    outcome
        Its verdict (``unknown`` if the budget ran out), or the failure of a buggy check.
    seconds
        Wall time from the moment the check was given a worker (including that worker's
        start-up when one was started for it) to its outcome: the time a person waited.
    """

    index: int
    outcome: Outcome
    seconds: float


@dataclass(frozen=True)
class Unit:
    """One unit of work: the first of check ``job``, or one group of its subtrees.
    ``budget_seconds`` is what is left of the check's budget when the unit is handed out;
    ``scenario`` is the loaded scenario when the worker cannot read the file (a cluster), else
    ``None``."""

    job: int
    task: Task
    fold: bool = True
    subtrees: tuple[tuple[Subtree, int], ...] = ()
    """A group's subtrees still needed, each with its cap (none: the check's first unit)."""
    budget_seconds: float | None = None
    scenario: Scenario | None = None


Answer = (
    tuple[Literal["verdict"], Verdict]
    | tuple[Literal["begun"], Begun]
    | tuple[Literal["parts"], tuple[CheckedPart, ...]]
    | tuple[Literal["refold"]]
)
"""What a unit gives: a verdict of the whole check, the subtrees, a group's results, or the
news that the check must be made again without folded tails."""


def run_unit(
    unit: Unit,
    scenarios: dict[tuple[str, str], Scenario],
    on_progress: Callable[[SearchCounts], None] | None = None,
) -> Answer:
    """Run ``unit`` in this process (a worker): load (or reuse) the scenario, then make the
    unit. The budget counts from now: loading counts too."""
    received = time.monotonic()
    sleep = os.environ.get(TEST_SLEEP_ENV)
    if sleep and not unit.subtrees:
        time.sleep(float(sleep))
    scenario = unit.scenario or _scenario(unit.task, scenarios)
    budget = unit.budget_seconds
    entry = unit.task.entry
    job = CheckJob(
        scenario,
        entry.spec,
        entry.expect,
        entry.location,
        budget,
        received,
        whole_budget=unit.task.budget_seconds,
    )
    if budget is not None and time.monotonic() - received >= budget:
        return ("verdict", budget_verdict(scenario, unit.task, time.monotonic() - received))
    try:
        if not unit.subtrees:
            begun = begin_check(job, fold=unit.fold, on_progress=on_progress)
            return ("verdict", begun) if isinstance(begun, Verdict) else ("begun", begun)
        parts = check_group(job, unit.subtrees, fold=unit.fold, on_progress=on_progress)
    except FoldedTailRead:
        return ("refold",)
    return ("verdict", parts) if isinstance(parts, Verdict) else ("parts", parts)


def _scenario(task: Task, scenarios: dict[tuple[str, str], Scenario]) -> Scenario:
    key = (task.path, task.sha256)
    scenario = scenarios.get(key)
    if scenario is None:
        scenario = load_scenario(task.path)
        if scenario.sha256 != task.sha256:
            raise RuntimeError(f"{task.path} changed while it was being verified")
        scenarios.clear()
        scenarios[key] = scenario
    return scenario


def budget_verdict(scenario: Scenario, task: Task, seconds: float) -> Verdict:
    """The ``unknown`` verdict of a check that was stopped when its budget ran out."""
    entry = task.entry
    mission = planned_by(scenario.mission, entry.spec.algorithm)
    ctx = CheckContext.of(
        scenario, entry.spec, mission, expect=entry.expect, location=entry.location
    )
    reason = f"budget of {task.budget_seconds:g} s exhausted"
    return Verdict(ctx, "unknown", reason, Coverage("explicit", complete=False), seconds=seconds)


@dataclass
class JobState:
    """Where one check stands: its units handed out and running, its subtrees' results, its
    clock (from its first hand-over) and its progress."""

    index: int
    scenario: Scenario
    task: Task
    fold: bool = True
    begun: Begun | None = None
    groups: tuple[tuple[Subtree, ...], ...] = ()
    """The groups of the begun search's subtrees: the units after the first."""
    parts: dict[int, CheckedPart] = field(default_factory=dict)
    given: float | None = None
    """When the check was first given a worker (``time.monotonic()``)."""
    handed: float | None = None
    """When its first unit was handed to a worker: its budget runs from here."""
    running: set[int] = field(default_factory=set)
    """Unit keys (:attr:`Jobs.key`) of its units being run."""
    progress: dict[int, tuple[int, int]] = field(default_factory=dict)
    outcome: Outcome | None = None

    def deadline(self, grace: float) -> float | None:
        """When the check's units are killed if it has no outcome yet."""
        budget = self.task.budget_seconds
        if budget is None or self.handed is None:
            return None
        return self.handed + budget + grace

    def left(self, now: float) -> float | None:
        """What is left of the budget at ``now``."""
        budget = self.task.budget_seconds
        if budget is None:
            return None
        return budget if self.handed is None else max(0.0, budget - (now - self.handed))


class Jobs:
    """The units of a list of checks and their results: what to hand out next, and the
    outcome of each check once its units decide it.

    Units are handed out in order of (check, subtree): a check's subtrees before later
    checks' first units, so checks finish roughly in their order while every worker is
    busy. A part is handed out with the cap it needs at that moment, and not at all once it
    is no longer needed.
    """

    def __init__(self, work: list[tuple[Scenario, Task]], *, ship_scenario: bool = False) -> None:
        self.jobs = [JobState(i, sc, task) for i, (sc, task) in enumerate(work)]
        self.ship_scenario = ship_scenario
        self._queue: list[tuple[int, int, int]] = [(i, -1, 0) for i in range(len(work))]
        self._generation = [0] * len(work)  # a restarted check's old units are stale
        self._done: list[Done | None] = [None] * len(work)
        self.units: dict[int, tuple[Unit, int]] = {}
        """Units being run, by key: the unit and the generation of its check."""
        self._next_key = 0

    @property
    def pending(self) -> bool:
        """Whether some unit waits to be handed out."""
        self._drop_stale()
        return bool(self._queue)

    def done(self) -> bool:
        return all(j.outcome is not None for j in self.jobs)

    def _drop_stale(self) -> None:
        while self._queue:
            job, index, generation = self._queue[0]
            state = self.jobs[job]
            if state.outcome is not None or generation != self._generation[job]:
                heapq.heappop(self._queue)
                continue
            if index >= 0 and not self._needed(state, index):
                heapq.heappop(self._queue)
                continue
            return

    def _needed(self, state: JobState, group: int) -> tuple[tuple[Subtree, int], ...]:
        """The subtrees of group ``group`` still needed, with their caps now."""
        assert state.begun is not None
        out = []
        for subtree in state.groups[group]:
            cap = state.begun.cap(subtree, state.parts)
            if cap is not None:
                out.append((subtree, cap))
        return tuple(out)

    def waiting(self) -> int:
        """How many units wait to be handed out (at most: some may turn out not needed)."""
        self._drop_stale()
        return len(self._queue)

    def abandon(self, job: int, failure: CheckFailure) -> tuple[JobState | None, set[int]]:
        """Check ``job`` fails before any of its units ran (no worker could start)."""
        state = self.jobs[job]
        if state.outcome is not None:
            return None, set()
        return self._finish(state, failure)

    def next_job(self) -> int | None:
        """The check whose unit :meth:`take` would hand out next."""
        return self._queue[0][0] if self.pending else None

    def take(self, now: float) -> tuple[int, Unit]:
        """Hand out the next unit (there must be one: :attr:`pending`); its key and the unit."""
        self._drop_stale()
        job, index, generation = heapq.heappop(self._queue)
        state = self.jobs[job]
        if state.given is None:
            state.given = now
        if state.handed is None:
            state.handed = now
        subtrees = self._needed(state, index) if index >= 0 else ()
        unit = Unit(
            job,
            state.task,
            fold=state.fold,
            subtrees=subtrees,
            budget_seconds=state.left(now),
            scenario=state.scenario if self.ship_scenario else None,
        )
        key = self._next_key
        self._next_key += 1
        self.units[key] = (unit, generation)
        state.running.add(key)
        return key, unit

    def given_at(self, job: int, now: float) -> None:
        """Note that check ``job`` was given a worker (one started for it) at ``now``."""
        if self.jobs[job].given is None:
            self.jobs[job].given = now

    def progress(self, key: int, runs: int, states: int) -> tuple[int, int, int] | None:
        """Note a unit's progress; the check's (index, runs, states) all units together."""
        entry = self.units.get(key)
        if entry is None:
            return None
        state = self.jobs[entry[0].job]
        state.progress[key] = (runs, states)
        return (
            state.index,
            sum(r for r, _ in state.progress.values()),
            sum(s for _, s in state.progress.values()),
        )

    def answer(self, key: int, answer: Answer | CheckFailure) -> tuple[JobState | None, set[int]]:
        """Take a unit's answer. Returns the check if it now has its outcome, and the keys
        of units to stop (units of that check still running: they are no longer needed; or
        of a check made again)."""
        unit, generation = self.units.pop(key)
        state = self.jobs[unit.job]
        state.running.discard(key)
        if state.outcome is not None or generation != self._generation[unit.job]:
            return None, set()
        if isinstance(answer, CheckFailure):
            return self._finish(state, answer)
        if answer[0] == "verdict":
            return self._finish(state, answer[1])
        if answer[0] == "refold":
            # folded tails are read: the whole check again, every optimal plan on its own
            stop = set(state.running)
            self._generation[unit.job] += 1
            state.fold, state.begun, state.parts, state.progress = False, None, {}, {}
            state.groups = ()
            heapq.heappush(self._queue, (unit.job, -1, self._generation[unit.job]))
            return None, stop
        if answer[0] == "begun":
            begun = answer[1]
            state.begun = begun
            state.groups = groups(begun.split.subtrees)
            for g in range(len(state.groups)):
                heapq.heappush(self._queue, (unit.job, g, generation))
            return None, set()
        assert state.begun is not None
        for part in answer[1]:
            state.parts[part.part.index] = part
        if not state.begun.complete(state.parts):
            return None, set()
        verdict = conclude_check(self._job_of(state), state.begun, state.parts)
        return self._finish(state, verdict)

    def _job_of(self, state: JobState) -> CheckJob:
        entry = state.task.entry
        started = time.monotonic() if state.handed is None else state.handed
        budget = state.task.budget_seconds
        return CheckJob(state.scenario, entry.spec, entry.expect, entry.location, budget, started)

    def _finish(self, state: JobState, outcome: Outcome) -> tuple[JobState, set[int]]:
        if isinstance(outcome, Verdict) and state.handed is not None:
            outcome = replace(outcome, seconds=time.monotonic() - state.handed)
        state.outcome = outcome
        stop = set(state.running)
        return state, stop

    def fail(self, key: int, failure: CheckFailure) -> tuple[JobState | None, set[int]]:
        """A unit's worker died or could not start: its check fails."""
        return self.answer(key, failure)

    def expire(self, job: int, now: float) -> tuple[JobState | None, set[int]]:
        """Check ``job``'s budget ran out: ``unknown``, and every unit of it to stop."""
        state = self.jobs[job]
        if state.outcome is not None:
            return None, set()
        seconds = now - (state.handed if state.handed is not None else now)
        return self._finish(state, budget_verdict(state.scenario, state.task, seconds))

    def record(self, state: JobState | None, on_done: Callable[[Done], None] | None) -> None:
        """Keep the :class:`Done` of ``state`` if it has its outcome (and tell ``on_done``)."""
        if state is None or state.outcome is None:
            return
        given = state.given if state.given is not None else time.monotonic()
        result = Done(state.index, state.outcome, time.monotonic() - given)
        self._done[state.index] = result
        if on_done is not None:
            on_done(result)

    def results(self) -> list[Done]:
        """Every check's :class:`Done`, in the order of the work (all must be done)."""
        assert all(d is not None for d in self._done)
        return [d for d in self._done if d is not None]

    def forget(self, key: int) -> None:
        """A unit stopped without an answer (its worker was killed)."""
        entry = self.units.pop(key, None)
        if entry is not None:
            self.jobs[entry[0].job].running.discard(key)


__all__ = [
    "TEST_SLEEP_ENV",
    "Answer",
    "CheckFailure",
    "Done",
    "JobState",
    "Jobs",
    "Outcome",
    "Task",
    "Unit",
    "budget_verdict",
    "run_unit",
]
