"""The ``recoverability`` property (docs/design.md §5): every disturbance of the envelope, at
every step of the undisturbed run, is n-step recoverable within its bound.

Unlike the other properties it is not judged per run: :func:`survey` disturbs the undisturbed
run once at each step, by each event the envelope allows there, and records the least ``n*``
of each recovery (sub-steps 1–2 of §3 suffice: recovery happens before any replan).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from syncguard.executor import ExecState, Executor, StepRecord
from syncguard.model import DisturbanceError, DisturbanceEvent, Mission, next_sync_step
from syncguard.model.exceptions import BudgetExceeded
from syncguard.model.properties import PropertySpec
from syncguard.verifier.search import check_folded, merge_key
from syncguard.verifier.verdict import RecoveryRow, Violation


def recovery_bound(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], step: int, agent: str
) -> int | None:
    """The ``n`` a disturbance of ``agent`` at ``step`` must be recoverable within: ``max_steps``,
    or the steps to the agent's next sync in the plan held before ``step`` (``None``: no bound
    of its own, it must only be recoverable before the horizon)."""
    if spec.max_steps is not None:
        return spec.max_steps
    if mission.always_in_sync(agent):
        return None
    plan = records[step - 1].plan
    if plan is None:
        return None
    nxt = next_sync_step(mission, plan, agent, step)
    return None if nxt is None else nxt - step


def recovery_of(record: StepRecord, agent: str) -> int | None:
    """``n*`` of ``agent``'s recovery at this step, or ``None`` if it was unrecoverable (or
    lost)."""
    for r in record.recoveries:
        if r.agent == agent:
            return r.n_star
    return None


def undisturbed_run(executor: Executor) -> list[ExecState]:
    """Every state of the run with no disturbance, from the initial one to the last."""
    states = [executor.init()]
    executor.finish(states[0], on_step=states.append)
    return states


@dataclass(frozen=True)
class UndisturbedTree:
    """Every state of every undisturbed run under ``plans: every-optimal`` (depth first, the
    own run's states first), and how often the runs branched."""

    states: tuple[ExecState, ...]
    choice_points: int
    choices: int


def undisturbed_tree(
    executor: Executor, spec: PropertySpec, deadline: float | None
) -> UndisturbedTree:
    """The undisturbed runs of every choice of optimal plan (no disturbance, so no recovery
    to choose): a tree whose branches share their prefixes, a state equivalent to one already
    in it left out (:func:`~syncguard.verifier.search.merge_key`; what :func:`survey` reads
    of a state is among what the key compares).

    Raises
    ------
    BudgetExceeded
        When ``deadline`` passes, or a planning call has too many optimal plans.
    """
    roots = executor.init_branches()
    points, choices = (1, len(roots)) if len(roots) > 1 else (0, 0)
    out: list[ExecState] = []
    stack = list(reversed(roots))
    seen: set[object] = set()
    while stack:
        state = stack.pop()
        if deadline is not None and time.monotonic() > deadline:
            raise BudgetExceeded("time budget exhausted")
        key = merge_key(executor.mission, spec, state)
        if key in seen:
            continue
        seen.add(key)
        out.append(state)
        if state.finished:
            continue
        children = executor.branches(state, ())
        check_folded(executor, state, children)
        if len(children) > 1:
            points, choices = points + 1, choices + len(children)
        stack.extend(reversed(children))
    return UndisturbedTree(tuple(out), points, choices)


@dataclass(frozen=True)
class Survey:
    """What :func:`survey` found."""

    checked: int
    """How many disturbances could happen (and were checked)."""
    profile: tuple[RecoveryRow, ...]
    """Per agent and step, in scenario order then step order."""
    first_bad: tuple[ExecState, Violation] | None
    """The first disturbance not recoverable within its bound: the state after its step, and
    the violation (``None``: every one is)."""


@dataclass
class _Tally:
    bound: int | None
    worst_n_star: int = 0
    unrecoverable: list[str] = field(default_factory=list)


def survey(
    executor: Executor,
    spec: PropertySpec,
    states: Sequence[ExecState],
    deadline: float | None,
) -> Survey:
    """Disturb the run of ``states`` at each of its steps by each event the envelope allows
    (of ``spec.agent`` only, if it names one) and check each recovery against its bound.
    ``states`` may be a tree of runs (:func:`undisturbed_tree`): each unfinished state is
    disturbed at its next step.

    Raises
    ------
    BudgetExceeded
        When ``deadline`` (a ``time.monotonic()`` value) passes.
    """
    mission = executor.mission
    tallies: dict[tuple[str, int], _Tally] = {}
    checked = 0
    first_bad: tuple[ExecState, Violation] | None = None
    for before in states:
        if before.finished:
            continue
        k = before.step + 1
        for agent, options in executor.disturbance_options(before).items():
            if spec.agent is not None and agent != spec.agent:
                continue
            for event in options:
                if deadline is not None and time.monotonic() > deadline:
                    raise BudgetExceeded("time budget exhausted")
                try:  # sub-steps 1-2 suffice: recovery happens before any replan
                    _, recoveries, _ = executor.recoveries_after(before, (event,))
                except DisturbanceError:
                    continue
                checked += 1
                n_star = next((r.n_star for r in recoveries if r.agent == agent), None)
                bound = recovery_bound(mission, spec, before.records, k, agent)
                tally = tallies.setdefault((agent, k), _Tally(bound))
                if n_star is None:
                    tally.unrecoverable.append(event_text(event))
                else:
                    tally.worst_n_star = max(tally.worst_n_star, n_star)
                bad = n_star is None or (bound is not None and n_star > bound)
                if bad and first_bad is None:
                    what = (
                        f"{agent}'s disturbance at step {k} ({event_text(event)}) is "
                        + ("unrecoverable" if n_star is None else f"recovered in n* = {n_star}")
                        + ("" if bound is None else f", bound {bound}")
                    )
                    after = executor.step(before, (event,))
                    first_bad = (after, Violation(step=k, agent=agent, what=what))
    keys = sorted(tallies, key=lambda x: (mission.index(x[0]), x[1]))
    profile = tuple(
        RecoveryRow(
            agent=agent,
            step=k,
            bound=tallies[agent, k].bound,
            worst_n_star=tallies[agent, k].worst_n_star,
            unrecoverable=tuple(tallies[agent, k].unrecoverable),
        )
        for agent, k in keys
    )
    return Survey(checked, profile, first_bad)


def event_text(event: DisturbanceEvent) -> str:
    """A disturbance event in words (``to 1,0, energy -1``)."""
    parts = []
    if event.to is not None:
        parts.append(f"to {event.to}")
    if event.energy_loss:
        parts.append(f"energy -{event.energy_loss}")
    return ", ".join(parts) or "no change"


__all__ = [
    "Survey",
    "UndisturbedTree",
    "event_text",
    "recovery_bound",
    "recovery_of",
    "survey",
    "undisturbed_run",
    "undisturbed_tree",
]
