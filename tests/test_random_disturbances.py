"""The random disturbance source (``disturbances.random``): the documented draw, seeds, the
widened envelope, and runs end to end with the project's planner."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import random
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from syncguard.executor import (
    ExecState,
    Executor,
    random_disturbances,
    random_run_mission,
    random_run_seed,
    run_random,
)
from syncguard.model import (
    Distribution,
    DisturbanceError,
    DisturbanceEvent,
    Mission,
    RandomKind,
    RandomModel,
    check_event,
)
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import parse_scenario

EXAMPLES = Path("/work/shared/examples")
E2 = EXAMPLES / "e2_rendezvous_alg1.yaml"

FREE = """\
format: syncguard/1
name: random-free
horizon: 6
graph:
  grid: {width: 4, height: 3}
  regions:
    base: ["0,0"]
agents:
  A: {kind: uav, start: "0,0", energy: {capacity: 8, move_cost: 1, wait_cost: 0}}
  B: {kind: uav, start: "3,0"}
  G: {kind: ugv, start: "0,2"}
sync:
  A: [{at: base}]
tasks:
  - {id: s1, at: ["3,2"]}
  - {id: s2, at: ["2,1"]}
disturbances:
  random:
    uav: {probability: 0.4, radius: {uniform: [0, 2]}, energy_loss: {weights: [0.5, 0.3, 0.2]}}
    ugv: {probability: 0.3, steps: [2, 5]}
"""
"""Agents of both kinds, one with energy, no recharge partner: no event can disable another
agent's step, so no event is ever dropped."""

E2_RANDOM = """\
  random:
    uav: {probability: 0.5, radius: {uniform: [0, 2]}, energy_loss: {weights: [0.5, 0.3, 0.2]}}
    ugv: {probability: 0.4}
"""


def with_random(path: Path, section: str) -> str:
    """The example's text with a ``random:`` section under its ``disturbances:`` (the shared
    file is read, never written)."""
    text = path.read_text(encoding="utf-8")
    if "\ndisturbances:\n" not in text:
        text = text.replace("\ncheck:\n", "\ndisturbances:\ncheck:\n")
    return text.replace("\ndisturbances:\n", "\ndisturbances:\n" + section, 1)


@cache
def free_mission() -> Mission:
    return parse_scenario(FREE, "free.yaml").mission


@cache
def e2_mission() -> Mission:
    return parse_scenario(with_random(E2, E2_RANDOM), "e2.yaml").mission


@cache
def planner_for(mission: Mission) -> CachingPlanner:
    return CachingPlanner(mission)


@cache
def at_probability(mission: Mission, p: float) -> Mission:
    """``mission`` with every kind's probability set to ``p`` (one object per ``p``, so the
    planner caches work across examples)."""
    model = mission.random_model
    assert model is not None
    kinds = tuple(dataclasses.replace(k, probability=p) for k in model.kinds)
    return dataclasses.replace(mission, random_model=RandomModel(kinds))


def executor_for(mission: Mission) -> Executor:
    return Executor(random_run_mission(mission), planner_for(mission))


def events_of(run_records: tuple[object, ...]) -> list[DisturbanceEvent]:
    return [d.event for r in run_records for d in r.disturbances]  # type: ignore[attr-defined]


# -- the reference: the documented semantics, written out independently ---------------------------


def reference_events(
    executor: Executor, state: ExecState, model: RandomModel, rng: random.Random
) -> tuple[DisturbanceEvent, ...]:
    """The events of the next step as the docs define them. The agents a disturbance can hit
    are found without :meth:`Executor.intended`: those the undisturbed step does not lose."""
    m = executor.mission
    k = state.step + 1
    undisturbed = executor.step(state, ())
    out: list[DisturbanceEvent] = []
    for i, agent in enumerate(m.agents):
        if agent.name in undisturbed.lost:
            continue
        intended = undisturbed.realized[-1][i]
        entry = next((e for e in model.kinds if e.kind == agent.kind), None)
        if entry is None or not entry.first <= k <= entry.last:
            continue
        u_hit, u_radius, u_loss, u_node = (rng.random() for _ in range(4))
        if not u_hit < entry.probability:
            continue
        r = entry.radius.draw(u_radius)
        loss = 0 if intended.energy is None else entry.energy_loss.draw(u_loss)
        candidates = m.graph.within_hops(intended.node, r, agent.nodes)
        node = candidates[math.floor(u_node * len(candidates))]
        if node == intended.node and loss == 0:
            continue
        event = DisturbanceEvent(k, agent.name, None if node == intended.node else node, loss)
        try:
            executor.check_events(state, (*out, event))
        except DisturbanceError:
            continue
        out.append(event)
    return tuple(out)


def drive(
    mission: Mission, seed: int, run: int
) -> list[tuple[ExecState, tuple[DisturbanceEvent, ...]]]:
    """Run ``mission`` with its random source, checking every step against the reference;
    the states reached and each step's events."""
    model = mission.random_model
    assert model is not None
    executor = executor_for(mission)
    source = random_disturbances(model, seed, run)
    rng = random.Random(random_run_seed(seed, run))
    state = executor.init()
    steps = []
    while not state.finished:
        got = source(executor, state)
        assert got == reference_events(executor, state, model, rng), (seed, run, state.step + 1)
        steps.append((state, got))
        state = executor.step(state, got)
    return steps


# -- seeds ----------------------------------------------------------------------------------------


def test_run_seed_is_the_documented_hash() -> None:
    digest = hashlib.sha256(b"syncguard-random/1:7:3").digest()
    assert random_run_seed(7, 3) == int.from_bytes(digest[:8], "big")
    assert len({random_run_seed(s, r) for s in range(5) for r in range(5)}) == 25


def test_same_seed_and_run_give_the_same_run() -> None:
    mission = e2_mission()
    planner = planner_for(mission)
    runs = [run_random(mission, planner, 11, r) for r in range(12)]
    again = [run_random(mission, planner, 11, r) for r in range(12)]
    assert [events_of(a.records) for a in runs] == [events_of(b.records) for b in again]
    assert [a.outcome for a in runs] == [b.outcome for b in again]
    # the runs of a seed differ from each other, and from another seed's
    assert len({json.dumps([str(e) for e in events_of(a.records)]) for a in runs}) > 3
    other = [events_of(run_random(mission, planner, 12, r).records) for r in range(12)]
    assert other != [events_of(a.records) for a in runs]


_CHILD = """
import json, sys
from syncguard.executor import run_random
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import parse_scenario
mission = parse_scenario(sys.stdin.read()).mission
planner = CachingPlanner(mission)
print(json.dumps([
    [[e.step, e.agent, e.to, e.energy_loss] for r in run_random(mission, planner, 5, n).records
     for e in (d.event for d in r.disturbances)]
    for n in range(6)
]))
"""


def test_runs_are_the_same_in_another_process() -> None:
    text = with_random(E2, E2_RANDOM)
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    done = subprocess.run(
        [sys.executable, "-c", _CHILD],
        input=text,
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    mission = parse_scenario(text).mission
    planner = CachingPlanner(mission)
    here = [
        [
            [e.step, e.agent, e.to, e.energy_loss]
            for e in events_of(run_random(mission, planner, 5, n).records)
        ]
        for n in range(6)
    ]
    assert json.loads(done.stdout) == here


# -- the draw -------------------------------------------------------------------------------------

SLOW = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SLOW
@given(seed=st.integers(0, 2**32 - 1), run=st.integers(0, 10_000))
def test_the_source_draws_as_documented_without_partners(seed: int, run: int) -> None:
    drive(free_mission(), seed, run)


@SLOW
@given(seed=st.integers(0, 2**32 - 1), run=st.integers(0, 10_000))
def test_the_source_draws_as_documented_with_a_recharge_partner(seed: int, run: int) -> None:
    # e2: the UAV recharges on the UGV, so a UGV pushed away can disable the UAV's step and
    # the UAV's event is dropped (its four numbers still drawn)
    mission = e2_mission()
    steps = drive(mission, seed, run)
    driven = [e for _, events in steps for e in events]
    assert events_of(run_random(mission, planner_for(mission), seed, run).records) == driven


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    run=st.integers(0, 10_000),
    low=st.floats(0, 1),
    high=st.floats(0, 1),
    driver=st.sampled_from(["low", "high"]),
)
def test_from_the_same_states_a_lower_probability_gives_a_subset(
    seed: int, run: int, low: float, high: float, driver: str
) -> None:
    # the four numbers of an agent and step do not depend on the probability: fed the same
    # states, the source at the lower probability gives a subset of the higher one's events
    low, high = min(low, high), max(low, high)
    mission = free_mission()
    model = mission.random_model
    assert model is not None

    def at(p: float) -> RandomModel:
        return RandomModel(tuple(dataclasses.replace(k, probability=p) for k in model.kinds))

    executor = executor_for(mission)
    source_low = random_disturbances(at(low), seed, run)
    source_high = random_disturbances(at(high), seed, run)
    state = executor.init()
    while not state.finished:
        events_low = source_low(executor, state)
        events_high = source_high(executor, state)
        assert set(events_low) <= set(events_high)
        state = executor.step(state, events_low if driver == "low" else events_high)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    run=st.integers(0, 10_000),
    low=st.sampled_from([0.0, 0.1, 0.3, 0.6, 1.0]),
    high=st.sampled_from([0.0, 0.1, 0.3, 0.6, 1.0]),
)
def test_runs_at_two_probabilities_agree_until_the_first_event(
    seed: int, run: int, low: float, high: float
) -> None:
    # over whole runs: identical until the higher probability's first event; at that step the
    # lower probability's events are a subset. (After it the runs' states differ, and so do
    # which agents draw and where they are pushed: no subset is promised for the rest.)
    low, high = min(low, high), max(low, high)
    base = free_mission()
    lo_mission, hi_mission = at_probability(base, low), at_probability(base, high)
    lo = run_random(lo_mission, planner_for(lo_mission), seed, run).records
    hi = run_random(hi_mission, planner_for(hi_mission), seed, run).records
    first = next((r.step for r in hi if r.disturbances), None)
    for a, b in zip(lo, hi, strict=True):
        if first is not None and a.step == first:
            assert {d.event for d in a.disturbances} <= {d.event for d in b.disturbances}
            break
        assert a.disturbances == () and a.realized == b.realized
    if high == low:
        assert lo == hi


# -- distributions: inverse CDF against exact counts ----------------------------------------------

GRID = 2**10
"""u = j / 1024 for j = 0..1023: dyadic numbers, so every product and comparison is exact."""


def counts(dist: Distribution) -> dict[int, int]:
    out: dict[int, int] = {}
    for j in range(GRID):
        value = dist.draw(j / GRID)
        out[value] = out.get(value, 0) + 1
    return out


def test_fixed_is_always_its_value() -> None:
    assert counts(Distribution.fixed(3)) == {3: GRID}
    assert Distribution.fixed(3).max_value == 3


def test_uniform_counts() -> None:
    # lo + floor(u * 3): value v for ceil(v * 1024 / 3) <= j < ceil((v + 1) * 1024 / 3)
    def bound(v: int) -> int:
        return -(-v * GRID // 3)

    expected = {2 + v: bound(v + 1) - bound(v) for v in range(3)}
    assert counts(Distribution.uniform(2, 4)) == expected == {2: 342, 3: 341, 4: 341}
    # every value equally likely over a grid that the range divides
    assert counts(Distribution.uniform(0, 3)) == {v: GRID // 4 for v in range(4)}
    # clamped: the largest u never gives hi + 1
    assert Distribution.uniform(0, 250_000).draw(math.nextafter(1.0, 0.0)) == 250_000
    assert Distribution.uniform(5, 9).max_value == 9


def test_weights_counts() -> None:
    # weights 5, 3, 2: value 0 for u < 1/2, value 1 for 1/2 <= u < 4/5, value 2 for u >= 4/5
    # (the smallest i with cumulative / sum > u: u = 1/2 exactly gives 1)
    dist = Distribution.weighted([5, 3, 2])
    assert counts(dist) == {0: 512, 1: 820 - 512, 2: GRID - 820}
    assert dist.draw(0.5) == 1 and dist.draw(math.nextafter(0.5, 0.0)) == 0
    assert counts(Distribution.weighted([0.25, 0.25, 0.5])) == {0: 256, 1: 256, 2: 512}
    # a scale changes nothing
    assert counts(Distribution.weighted([0.5, 0.3, 0.2])) == counts(dist)


def test_zero_weights_are_never_drawn() -> None:
    dist = Distribution.weighted([0, 1, 0, 3, 0])
    assert counts(dist) == {1: 256, 3: 768}
    assert (dist.min_value, dist.max_value) == (1, 3)
    assert dist.draw(math.nextafter(1.0, 0.0)) == 3


def test_huge_weights_do_not_overflow() -> None:
    dist = Distribution.weighted([1e308, 1e308, 1e308])  # the sum is beyond a float
    assert counts(Distribution.weighted([1, 1, 1])) == counts(dist)


def test_draw_needs_a_number_in_the_unit_interval() -> None:
    for u in (-0.1, 1.0, math.nan):
        with pytest.raises(ValueError):
            Distribution.uniform(0, 2).draw(u)


def test_within_hops_is_in_node_order() -> None:
    # the candidates' order decides which node u_node picks: graph node order, every time
    mission = free_mission()
    nodes = mission.graph.within_hops("1,1", 1, mission.agent("A").nodes)
    assert nodes == ("1,0", "0,1", "1,1", "2,1", "1,2")
    assert nodes == tuple(sorted(nodes, key=mission.graph.index))


# -- edge probabilities ---------------------------------------------------------------------------


def test_probability_zero_gives_no_event() -> None:
    mission = at_probability(e2_mission(), 0.0)
    planner = planner_for(mission)
    for r in range(20):
        assert events_of(run_random(mission, planner, 3, r).records) == []


def test_probability_one_with_radius_and_loss_zero_gives_no_event() -> None:
    base = e2_mission()
    kinds = tuple(
        RandomKind(k.kind, 1.0, k.first, k.last, Distribution.fixed(0), Distribution.fixed(0))
        for k in base.random_model.kinds  # type: ignore[union-attr]
    )
    mission = dataclasses.replace(base, random_model=RandomModel(kinds))
    assert random_run_mission(mission).envelope.radius == 0  # type: ignore[union-attr]
    for r in range(10):
        assert events_of(run_random(mission, planner_for(mission), 3, r).records) == []


def test_probability_one_disturbs_every_step() -> None:
    mission = at_probability(free_mission(), 1.0)
    steps = drive(mission, 1, 0)
    assert any(events for _, events in steps)


def test_an_event_can_drain_an_agent_which_then_aborts() -> None:
    # a loss above the battery: the executor turns it into an abort, and the agent, lost,
    # draws nothing more
    base = e2_mission()
    uav = RandomKind("uav", 1.0, 1, 6, Distribution.fixed(0), Distribution.fixed(20))
    mission = dataclasses.replace(base, random_model=RandomModel((uav,)))
    result = run_random(mission, planner_for(mission), 0, 0)
    assert events_of(result.records) == [DisturbanceEvent(1, "A", None, 20)]
    reasons = [(a.step, a.agent, a.reason) for a in result.outcome.aborts]
    assert (1, "A", "disturbance drained its energy at step 1") in reasons
    assert result.outcome.aborted


# -- the widened envelope -------------------------------------------------------------------------


def test_random_run_mission_widens_the_envelope() -> None:
    mission = free_mission()
    derived = random_run_mission(mission)
    assert derived.envelope is not None
    assert dataclasses.astuple(derived.envelope) == (("A", "B", "G"), 1, 6, 2, 2, 3 * 6)
    # the derived mission is the same object each time (planner caches are shared) and is a
    # whole mission: the fields Mission recomputes are recomputed
    assert random_run_mission(mission) is derived
    assert derived.random_model is mission.random_model
    assert derived.agent_names == mission.agent_names and derived.index("G") == 2
    assert [s.id for s in derived.all_sites] == ["s1", "s2"]
    assert derived.site_added_at("s2") == 0 and dict(derived.sync) == dict(mission.sync)
    e2 = random_run_mission(e2_mission())
    assert e2.envelope is not None and e2.envelope.agents == ("G", "A")  # scenario order
    # only the listed kinds' agents
    only = at_probability(e2_mission(), 0.5)
    uav_only = dataclasses.replace(
        only,
        random_model=RandomModel(only.random_model.kinds[:1]),  # type: ignore[union-attr]
    )
    assert random_run_mission(uav_only).envelope.agents == ("A",)  # type: ignore[union-attr]


def test_random_run_mission_needs_a_random_model() -> None:
    mission = dataclasses.replace(free_mission(), random_model=None)
    with pytest.raises(ValueError, match="no random disturbance model"):
        random_run_mission(mission)
    with pytest.raises(ValueError, match="no random disturbance model"):
        run_random(mission, planner_for(mission), 0, 0)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), run=st.integers(0, 10_000))
def test_every_event_the_source_can_produce_passes_check_event(seed: int, run: int) -> None:
    # each event on its own (before the drop rule), at probability 1 so every draw makes one
    for base in (free_mission(), e2_mission()):
        mission = at_probability(base, 1.0)
        derived = random_run_mission(mission)
        executor = executor_for(mission)
        source = random_disturbances(mission.random_model, seed, run)  # type: ignore[arg-type]
        state = executor.init()
        while not state.finished:
            intended = executor.intended(state)
            events = source(executor, state)
            for event in events:
                check_event(derived, event, intended[event.agent])
            state = executor.step(state, events)


def test_the_scenario_envelope_alone_would_refuse_random_events() -> None:
    mission = e2_mission()  # its envelope: G only, steps 1..2, radius 1, no loss
    executor = Executor(mission, planner_for(mission))
    state = executor.init()
    source = random_disturbances(at_probability(mission, 1.0).random_model, 0, 0)  # type: ignore[arg-type]
    wide = executor_for(mission)
    events = source(wide, state)
    assert any(e.agent == "A" for e in events)
    with pytest.raises(DisturbanceError):
        executor.check_events(state, events)


# -- Executor.intended ----------------------------------------------------------------------------


def test_intended_is_what_disturbance_options_considers() -> None:
    mission = at_probability(free_mission(), 1.0)
    executor = executor_for(mission)
    state = executor.init()
    while not state.finished:
        intended = executor.intended(state)
        options = executor.disturbance_options(state)
        assert list(options) == [a for a in intended if a in options]
        assert set(options) <= set(intended)
        undisturbed = executor.step(state, ())
        assert list(intended) == [a for a in mission.agent_names if a not in undisturbed.lost]
        for name, x in intended.items():
            assert undisturbed.realized[-1][mission.index(name)] == x
            for event in options[name]:
                assert event.step == state.step + 1
        state = executor.step(state, ())
    assert executor.intended(state) == {}


def test_intended_leaves_out_a_lost_agent() -> None:
    base = e2_mission()
    uav = RandomKind("uav", 1.0, 1, 1, Distribution.fixed(0), Distribution.fixed(20))
    mission = dataclasses.replace(base, random_model=RandomModel((uav,)))
    executor = executor_for(mission)
    state = executor.init()
    assert list(executor.intended(state)) == ["G", "A"]
    state = executor.step(state, (DisturbanceEvent(1, "A", None, 20),))
    assert "A" in state.lost
    assert list(executor.intended(state)) == ["G"]


# -- end to end on the shared example -------------------------------------------------------------


def test_end_to_end_on_the_shared_rendezvous_example() -> None:
    mission = e2_mission()
    assert [a.kind for a in mission.agents] == ["ugv", "uav"] and mission.agent("A").energy
    planner = CachingPlanner(mission)
    results = [run_random(mission, planner, 2024, r) for r in range(30)]
    for result in results:
        assert result.mission_name == "example-rendezvous"
        assert [r.step for r in result.records] == list(range(mission.horizon + 1))
        for record in result.records:
            for applied in record.disturbances:
                event = applied.event
                assert 1 <= event.step <= mission.horizon
                assert event.energy_loss <= 2 and (event.agent == "A" or event.energy_loss == 0)
    outcomes = {r.outcome.task_time is not None for r in results}
    assert outcomes == {True, False}  # some runs finish the task, some do not
    assert any(events_of(r.records) for r in results)
    # the scenario's own verification envelope is untouched
    assert mission.envelope is not None and mission.envelope.agents == ("G",)
