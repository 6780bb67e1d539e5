"""Statistical model checking (``syncguard estimate``): the probability that a run of the
mission under its random disturbance model (``disturbances.random:``) meets an event, from
independent seeded runs.

Run ``r`` (0, 1, 2, …) of base seed ``s`` is the executor's run with the scenario's own planner
and the random source seeded by ``(s, r)`` (:func:`syncguard.executor.run_random`): a fact of
the scenario, computed the same in any process. The runs are read in index order, and every
stopping rule looks only at the first ``n`` of them, so the estimate — and every output byte —
is the same whatever the number of workers (extra runs a worker finished past the stopping
point are dropped).

Events (``of``), each judged on one run as :mod:`syncguard.verifier.properties` judges it:

- ``task`` — Theorem 2's conclusion: every site of ``Ξ_0`` visited by the realized trajectory
  by the horizon (its hypothesis not assumed);
- ``sync`` — Lemma 1's conclusion for ``agent``: in sync at ``k*_i`` of the plan made at 0;
- ``satisfaction`` — Lemma 2's conclusion for ``agent``: on ``X̂'`` at ``k'_i``;
- ``recoverable`` — every disturbance of the run (of ``agent``, or of anyone) was recoverable,
  within ``max_steps`` steps when given;
- ``conditions`` — Theorem 2's conditions 2–3 held in the run (its hypothesis not excluded).

A run whose judgement is vacuous (the step the event speaks of does not exist, e.g. no ``k*_i``
in the plan) does not meet the event; when every run is vacuous the estimate is ``vacuous``.

Stopping rules: a fixed number of runs; ``width`` — the first multiple of
:data:`WIDTH_CHECK_EVERY` runs whose interval is at most that wide; ``at_least``/``at_most`` —
Wald's SPRT (:class:`~syncguard.verifier.statistics.Sprt`) on "P ≥ θ" (on the complement for
``at_most``), looked at after every run. Sequential rules stop at ``max_runs`` undecided.
"""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

from syncguard.executor import run_random
from syncguard.executor.records import Run
from syncguard.model import Mission
from syncguard.model.estimation import (
    DEFAULT_MAX_RUNS,
    DEFAULT_RUNS,
    EVENTS,
    EVENTS_WITH_AGENT,
    MAX_RUNS,
    EstimateEvent,
    Question,
)
from syncguard.model.properties import PropertySpec
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import Scenario, load_scenario, parse_scenario
from syncguard.verifier.cluster import ClusterPool, ClusterRuns
from syncguard.verifier.properties import disturbances_between, judge
from syncguard.verifier.runpool import RunPool
from syncguard.verifier.statistics import Interval, Sprt, proportion_interval

__all__ = [
    "DEFAULT_MAX_RUNS",
    "DEFAULT_RUNS",
    "EVENTS",
    "EVENTS_WITH_AGENT",
    "MAX_RUNS",
    "Estimate",
    "EstimateEvent",
    "Question",
    "RunOutcome",
    "estimate",
]

StoppedBy = Literal["runs", "width", "sprt", "max-runs"]
EstimateStatus = Literal["estimated", "holds", "violated", "unknown", "vacuous"]
"""``estimated``: no threshold was asked; ``holds``/``violated``: the SPRT decided the
threshold; ``unknown``: a sequential rule reached ``max_runs`` undecided, or was interrupted
by its budget; ``vacuous``: every run was vacuous."""

WIDTH_CHECK_EVERY = 10
"""The width rule looks at the interval after every this many runs (an exact interval costs a
root search; looking after every run would cost more than a small mission's runs)."""


@dataclass(frozen=True)
class RunOutcome:
    """One seeded run, as the estimate (and the Fig. 3 plot) sees it."""

    run: int
    met: bool
    vacuous: bool
    aborted: bool
    task_time: int | None
    conditions_held: bool
    disturbances: int


def _property(name: str, agent: str | None, *, assume: str | None) -> PropertySpec:
    return PropertySpec(name, agent=agent, assume=assume)  # type: ignore[arg-type]


def judge_run(mission: Mission, question: Question, result: Run, run: int) -> RunOutcome:
    """Whether the run ``result`` meets the question's event (docs/estimate.md)."""
    records = result.records
    conditions = judge(mission, _property("theorem2", None, assume=None), records, final=True)
    vacuous = False
    if question.event == "recoverable":
        found = disturbances_between(records, 1, mission.horizon, question.agent)
        met = all(
            n is not None and (question.max_steps is None or n <= question.max_steps)
            for _, _, n in found
        )
    elif question.event == "conditions":
        vacuous = conditions.kind == "vacuous"
        met = conditions.kind not in ("excluded", "vacuous")
    else:
        name = "theorem2" if question.event == "task" else question.event
        judged = judge(mission, _property(name, question.agent, assume="none"), records, final=True)
        vacuous = judged.kind == "vacuous"
        met = judged.kind == "satisfied"
    return RunOutcome(
        run=run,
        met=met,
        vacuous=vacuous,
        aborted=result.outcome.aborted,
        task_time=result.outcome.task_time,
        conditions_held=conditions.kind != "excluded",
        disturbances=sum(len(r.disturbances) for r in records),
    )


_PLANNERS: weakref.WeakKeyDictionary[Mission, CachingPlanner] = weakref.WeakKeyDictionary()


def run_one(mission: Mission, question: Question, run: int) -> RunOutcome:
    """Run number ``run`` of the question's seed, judged. Planner answers are cached per
    mission within a process: every run asks the same first question, and 𝒪 is a function of
    its problem."""
    planner = _PLANNERS.get(mission)
    if planner is None:
        planner = _PLANNERS[mission] = CachingPlanner(mission)
    return judge_run(mission, question, run_random(mission, planner, question.seed, run), run)


@dataclass(frozen=True)
class Estimate:
    """The outcome of an estimate: the runs it used (the first ``runs`` seeds' runs), how many
    met the event, the interval, and what stopped it."""

    question: Question
    runs: int
    successes: int
    vacuous: int
    aborted: int
    interval: Interval | None
    status: EstimateStatus
    stopped_by: StoppedBy
    reason: str
    log_ratio: float | None = None
    outcomes: tuple[RunOutcome, ...] = field(default=(), repr=False)

    @property
    def probability(self) -> float | None:
        return None if self.runs == 0 else self.successes / self.runs


class _Tally:
    """The runs in index order, and the stopping rule looked at after each new one."""

    def __init__(self, question: Question) -> None:
        self.question = question
        self.outcomes: list[RunOutcome] = []
        self.successes = 0
        self.decision: Literal["width", "sprt"] | None = None
        self.sprt = Sprt(*question.sprt_parameters()) if question.threshold is not None else None

    def add(self, outcome: RunOutcome) -> bool:
        """Take the next run (in index order); ``True`` once the rule has stopped."""
        q = self.question
        self.outcomes.append(outcome)
        self.successes += outcome.met
        n = len(self.outcomes)
        if self.sprt is not None:
            good = self.successes if q.direction == "at_least" else n - self.successes
            if self.sprt.decide(good, n) is not None:
                self.decision = "sprt"
        elif (
            q.width is not None and n % WIDTH_CHECK_EVERY == 0 and self._interval().width <= q.width
        ):
            self.decision = "width"
        return self.decision is not None or n >= q.limit

    def _interval(self) -> Interval:
        q = self.question
        return proportion_interval(
            self.successes, len(self.outcomes), confidence=q.confidence, method=q.method
        )

    def result(self) -> Estimate:
        q = self.question
        n = len(self.outcomes)
        vacuous = sum(o.vacuous for o in self.outcomes)
        aborted = sum(o.aborted for o in self.outcomes)
        interval = self._interval() if n else None
        log_ratio = None
        status: EstimateStatus
        stopped: StoppedBy
        if n and vacuous == n:
            status, stopped, reason = "vacuous", "runs", "every run was vacuous"
        elif self.sprt is not None:
            good = self.successes if q.direction == "at_least" else n - self.successes
            log_ratio = self.sprt.log_ratio(good, n)
            decided = self.sprt.decide(good, n)
            theta = f"{q.threshold:g}"
            if decided is None:
                status, stopped = "unknown", "max-runs"
                reason = f"undecided after {n} runs (the SPRT needs more; raise --max-runs)"
            else:
                # for at_most the test ran on the complement: "at least" there is "at most" here
                holds = decided == "at_least"
                status, stopped = ("holds" if holds else "violated"), "sprt"
                sign = {"at_least": (">=", "<"), "at_most": ("<=", ">")}[q.direction]
                reason = (
                    f"SPRT decided P {sign[0] if holds else sign[1]} {theta} after {n} runs "
                    f"(indifference ±{q.indifference:g}, α = {q.alpha:g}, β = {q.beta:g})"
                )
        elif q.width is not None:
            if self.decision == "width":
                status, stopped = "estimated", "width"
                reason = f"interval width <= {q.width:g} after {n} runs"
            else:
                status, stopped = "unknown", "max-runs"
                reason = f"interval still wider than {q.width:g} after {n} runs"
        else:
            status, stopped, reason = "estimated", "runs", f"{n} runs"
        return Estimate(
            question=q,
            runs=n,
            successes=self.successes,
            vacuous=vacuous,
            aborted=aborted,
            interval=interval,
            status=status,
            stopped_by=stopped,
            reason=reason,
            log_ratio=log_ratio,
            outcomes=tuple(self.outcomes),
        )


IN_PROCESS_SECONDS = 2.0
"""With several workers, runs are made in this process first, until this long has passed (or
the question is answered); the rest go to the workers. A worker takes about this long to
start, so a small mission never waits for one, and a big one loses at most one run's overlap."""

_MISSION: Mission | None = None


def _init_worker(path: str) -> None:
    global _MISSION
    _MISSION = load_scenario(path).mission


def _work(job: tuple[Question, int]) -> RunOutcome:
    assert _MISSION is not None
    return run_one(_MISSION, *job)


_REMOTE_MISSIONS: dict[tuple[str, str], Mission] = {}


def remote_run(text: str, path: str, job: tuple[Question, int]) -> RunOutcome:
    """One run on a Dask cluster's worker (:class:`~syncguard.verifier.cluster.ClusterRuns`):
    the scenario is parsed from its text once per worker process."""
    key = (path, text)
    mission = _REMOTE_MISSIONS.get(key)
    if mission is None:
        mission = _REMOTE_MISSIONS[key] = parse_scenario(text, path).mission
    return run_one(mission, *job)


def estimate(
    scenario: Scenario,
    question: Question,
    *,
    jobs: int = 1,
    on_run: Callable[[int, int], None] | None = None,
    cluster: ClusterPool | None = None,
) -> Estimate:
    """Estimate the question's probability on ``scenario`` (which has a random model).

    Parameters
    ----------
    jobs
        Worker processes (1: run in this process).
    cluster
        A connected Dask cluster to run on instead of local workers (``jobs`` is then
        ignored); the estimate is the same.
    on_run
        Called with (runs taken in index order, successes) as the tally grows (progress).

    Returns
    -------
    Estimate
        The same for any ``jobs``.

    Raises
    ------
    ValueError
        If the scenario has no random disturbance model, or the question is malformed.
    KeyboardInterrupt
        On Ctrl-C, after every worker was killed.
    """
    if scenario.mission.random_model is None:
        raise ValueError("the scenario has no random disturbance model (disturbances.random)")
    problems = question.problems()
    if problems:
        raise ValueError("; ".join(problems))
    tally = _Tally(question)
    limit = question.limit
    first = 0  # the runs made in this process
    if cluster is None:
        # Runs in this process until starting workers pays: a small mission's run takes
        # milliseconds and a worker seconds to start (imports, a cold planner cache).
        until = time.monotonic() + IN_PROCESS_SECONDS if jobs > 1 else math.inf
        while first < limit:
            stop = tally.add(run_one(scenario.mission, question, first))
            first += 1
            if stop:
                return tally.result()
            if on_run is not None:
                on_run(len(tally.outcomes), tally.successes)
            if time.monotonic() >= until:
                break
        if first == limit:
            return tally.result()
    waiting: dict[int, RunOutcome] = {}

    def got(index: int, outcome: RunOutcome) -> bool:
        waiting[first + index] = outcome
        while len(tally.outcomes) in waiting:  # the next run in index order has arrived
            if tally.add(waiting.pop(len(tally.outcomes))):
                return True
            if on_run is not None:
                on_run(len(tally.outcomes), tally.successes)
        return False

    grid = _LazyGrid(question, first, limit)
    if cluster is not None:
        ClusterRuns(cluster, scenario, remote_run).run(grid, got)
    else:
        RunPool(scenario.path, min(jobs, limit - first), _init_worker, _work).run(grid, got)
    return tally.result()


class _LazyGrid(Sequence[tuple[Question, int]]):
    """The jobs ``(question, first) … (question, limit − 1)`` without building the list (a
    sequential rule may stop after a few of a million)."""

    def __init__(self, question: Question, first: int, limit: int) -> None:
        self._question = question
        self._first = first
        self._limit = limit

    def __len__(self) -> int:
        return self._limit - self._first

    def __getitem__(self, index: int) -> tuple[Question, int]:  # type: ignore[override]
        if not 0 <= index < len(self):
            raise IndexError(index)
        return self._question, self._first + index
