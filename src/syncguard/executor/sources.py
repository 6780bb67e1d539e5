"""Where a run's disturbances come from: a fixed list, or seeded random draws in the envelope."""

from __future__ import annotations

import random
from collections.abc import Callable, Iterable

from syncguard.executor.loop import ExecState, Executor
from syncguard.executor.protocol import Planner
from syncguard.executor.records import Run
from syncguard.model import DisturbanceError, DisturbanceEvent, Mission

Source = Callable[[Executor, ExecState], tuple[DisturbanceEvent, ...]]
"""Given the run so far, the events of the next step."""


def fixed(events: Iterable[DisturbanceEvent]) -> Source:
    """The events of a list (a scenario's ``schedule``), step by step."""
    listed = tuple(events)

    def source(_: Executor, state: ExecState) -> tuple[DisturbanceEvent, ...]:
        return tuple(e for e in listed if e.step == state.step + 1)

    return source


def random_level(level: float, seed: int) -> Source:
    """At each step, each agent the envelope covers is disturbed with probability ``level``
    (one of its allowed events, uniformly), while the envelope's ``max_events`` lasts.

    Raises
    ------
    ValueError
        If ``level`` is not in ``[0, 1]``.
    """
    if not 0.0 <= level <= 1.0:
        raise ValueError("the disturbance level must be between 0 and 1")
    rng = random.Random(seed)

    def source(executor: Executor, state: ExecState) -> tuple[DisturbanceEvent, ...]:
        env = executor.mission.envelope
        if env is None:
            return ()
        budget = env.max_events - len(state.events)
        out: list[DisturbanceEvent] = []
        for options in executor.disturbance_options(state).values():
            # two draws per candidate agent whether or not the budget is left: the same seed
            # gives the same draws for the same run prefix
            hit = rng.random() < level
            pick = options[rng.randrange(len(options))]
            if hit and len(out) < budget:
                try:  # an event can disable another agent's step (a partner pushed away)
                    executor.check_events(state, (*out, pick))
                except DisturbanceError:
                    continue
                out.append(pick)
        return tuple(out)

    return source


def run(
    mission: Mission,
    planner: Planner,
    disturbances: Iterable[DisturbanceEvent] | None = None,
) -> Run:
    """Run ``mission`` from step 0 to the horizon.

    Parameters
    ----------
    disturbances
        Events to apply; ``None`` takes the scenario's ``schedule``.

    Returns
    -------
    Run
        Every step's record and the outcome.

    Raises
    ------
    DisturbanceError, TransitionError, PlanError
        As :meth:`Executor.step`.
    """
    events = tuple(mission.schedule if disturbances is None else disturbances)
    for ev in events:
        if not 1 <= ev.step <= mission.horizon:
            raise DisturbanceError(f"disturbance at step {ev.step} is outside 1..{mission.horizon}")
    return run_with(mission, planner, fixed(events))


def run_with(mission: Mission, planner: Planner, source: Source) -> Run:
    """Run ``mission`` to the horizon with events from ``source``."""
    executor = Executor(mission, planner)
    state = executor.finish(executor.init(), lambda s: source(executor, s))
    return executor.to_run(state)
