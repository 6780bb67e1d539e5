"""Where a run's disturbances come from: a fixed list, seeded random draws in the envelope, or
the scenario's random disturbance model (``disturbances.random``)."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import random
import weakref
from collections.abc import Callable, Iterable

from syncguard.executor.loop import ExecState, Executor
from syncguard.executor.protocol import Planner
from syncguard.executor.records import Run
from syncguard.model import (
    DisturbanceError,
    DisturbanceEvent,
    Envelope,
    Mission,
    RandomKind,
    RandomModel,
)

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


RANDOM_SEED_DOMAIN = "syncguard-random/1"
"""The prefix of the text hashed into a run's seed (:func:`random_run_seed`)."""


def random_run_seed(seed: int, run: int) -> int:
    """The seed of ``random.Random`` for run number ``run`` (0, 1, 2, ...) of base seed
    ``seed``: the first 8 bytes, big-endian, of the SHA-256 of
    ``"syncguard-random/1:{seed}:{run}"`` (UTF-8). The same in every Python version and
    process (no ``hash()``; ``random.Random`` seeded by an integer and its ``random()`` are
    stable across versions)."""
    text = f"{RANDOM_SEED_DOMAIN}:{seed}:{run}".encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "big")


def random_disturbances(model: RandomModel, seed: int, run: int) -> Source:
    """The events of run ``run`` of base seed ``seed`` under the random disturbance model.

    The run draws from one ``random.Random(random_run_seed(seed, run))``. At each step
    ``k = 1..H``, for each agent in scenario order that (a) has a kind with an entry in
    ``model``, (b) is not lost and takes its planned step (:meth:`Executor.intended`: not
    stuck for want of energy, not out of energy) and (c) whose kind's window ``first..last``
    contains ``k``, four floats are drawn in this order, always all four whether or not an
    event happens (so runs at different probabilities use the same numbers): ``u_hit``,
    ``u_radius``, ``u_loss``, ``u_node``. Then:

    - the event happens iff ``u_hit < probability``;
    - the radius is ``r = radius.draw(u_radius)`` and the loss ``l = energy_loss.draw(u_loss)``
      (inverse CDF, :meth:`~syncguard.model.Distribution.draw`); ``l = 0`` for an agent with
      no energy dimension;
    - the node is ``candidates[floor(u_node * len(candidates))]`` (clamped to the last), where
      ``candidates = mission.graph.within_hops(intended.node, r, agent.nodes)``: the nodes
      within ``r`` hops of the intended node along the agent's own nodes, in graph node order;
    - if the node is the intended node and ``l == 0`` there is no event; otherwise the event is
      ``DisturbanceEvent(k, agent, None if node == intended.node else node, l)``;
    - if :meth:`Executor.check_events` refuses the step's events so far with this one
      (a partner pushed away earlier in the step can disable this agent's step), the event
      is dropped (its four numbers are still used).

    A loss may drain an agent below 0: the executor aborts it ("disturbance drained its
    energy"). Every event lies outside the scenario's envelope, in general: run the source on
    :func:`random_run_mission`'s mission, whose envelope admits them all (:func:`run_random`
    does both).
    """
    rng = random.Random(random_run_seed(seed, run))

    def source(executor: Executor, state: ExecState) -> tuple[DisturbanceEvent, ...]:
        m = executor.mission
        k = state.step + 1
        out: list[DisturbanceEvent] = []
        for name, intended in executor.intended(state).items():
            agent = m.agent(name)
            entry = model.of(agent.kind)
            if entry is None or not entry.covers(k):
                continue
            u_hit, u_radius, u_loss, u_node = rng.random(), rng.random(), rng.random(), rng.random()
            if not u_hit < entry.probability:
                continue
            event = _random_event(
                m, entry, k, name, intended.node, intended.energy, (u_radius, u_loss, u_node)
            )
            if event is None:
                continue
            try:
                executor.check_events(state, (*out, event))
            except DisturbanceError:
                continue
            out.append(event)
        return tuple(out)

    return source


def _random_event(
    mission: Mission,
    entry: RandomKind,
    step: int,
    agent: str,
    node: str,
    energy: int | None,
    draws: tuple[float, float, float],
) -> DisturbanceEvent | None:
    """The event of one hit (``None``: it changes nothing)."""
    u_radius, u_loss, u_node = draws
    radius = entry.radius.draw(u_radius)
    loss = entry.energy_loss.draw(u_loss) if energy is not None else 0
    candidates = mission.graph.within_hops(node, radius, mission.agent(agent).nodes)
    if not candidates:  # pragma: no cover - the intended node is always among the agent's
        return None
    to = candidates[min(math.floor(u_node * len(candidates)), len(candidates) - 1)]
    if to == node and loss == 0:
        return None
    return DisturbanceEvent(step, agent, None if to == node else to, loss)


_RUN_MISSIONS: weakref.WeakKeyDictionary[Mission, Mission] = weakref.WeakKeyDictionary()


def random_run_mission(mission: Mission) -> Mission:
    """The mission runs under its random disturbance model use: ``mission`` with its envelope
    replaced by one that admits every event :func:`random_disturbances` can produce (the
    executor checks each event against the envelope):
    ``Envelope(agents=<every agent of a kind in the model, scenario order>,
    first=<least window first>, last=<largest window last>, radius=<largest radius any
    distribution can give>, energy_loss=<largest loss>, max_events=<those agents × H>)``.

    The same mission gives the same (cached) object, so planner caches keyed by the planning
    problem are shared across runs.

    Raises
    ------
    ValueError
        If ``mission`` has no random disturbance model.
    """
    found = _RUN_MISSIONS.get(mission)
    if found is not None:
        return found
    model = mission.random_model
    if model is None:
        raise ValueError(
            f"mission {mission.name!r} has no random disturbance model (disturbances.random)"
        )
    kinds = {k.kind for k in model.kinds}
    agents = tuple(a.name for a in mission.agents if a.kind in kinds)
    envelope = Envelope(
        agents=agents,
        first=model.first,
        last=model.last,
        radius=model.max_radius,
        energy_loss=model.max_energy_loss,
        max_events=len(agents) * mission.horizon,
    )
    derived = _RUN_MISSIONS[mission] = dataclasses.replace(mission, envelope=envelope)
    return derived


def run_random(mission: Mission, planner: Planner, seed: int, run: int) -> Run:
    """Run number ``run`` (0, 1, 2, ...) of base seed ``seed`` of ``mission`` under its random
    disturbance model: ``run_with(random_run_mission(mission), planner,
    random_disturbances(mission.random_model, seed, run))``. The run's records name the
    derived mission's envelope, not the scenario's.

    Raises
    ------
    ValueError
        If ``mission`` has no random disturbance model.
    TransitionError, PlanError
        As :meth:`Executor.step`.
    """
    derived = random_run_mission(mission)
    assert mission.random_model is not None  # random_run_mission checked it
    return run_with(derived, planner, random_disturbances(mission.random_model, seed, run))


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
