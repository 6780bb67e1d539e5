"""State merging in the explicit search under ``plans: own``, and passes that do not walk the
lower passes again (``syncguard.verifier.search.explore``), change no verdict and no trace.

- On random tiny scenarios (envelopes with up to 3 events), the verdict and the trace's bytes
  (all but its coverage block, which counts the work done) are the same with merging and with
  merging turned off (every state its own key, as tests/test_every_optimal_reductions.py
  does).
- The search agrees with a reference, the search as it once was (every pass walked again
  from the roots, depth first): the same run found; with merging off, the same runs counted.
- The search split by first disturbance gives the same run and every count whichever order
  its subtrees are explored in and whatever caps they are given (at least the needed one):
  what workers taking the subtrees in any order give.
- By hand: two different disturbance sequences reach states with one key, and the search
  counts the merge.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from syncguard.executor import ExecState, Executor
from syncguard.model import (
    Agent,
    DisturbanceError,
    DisturbanceEvent,
    Energy,
    Envelope,
    Graph,
    Mission,
    PlannerConfig,
    TaskSite,
)
from syncguard.planner import CachingPlanner
from syncguard.scenario import Scenario, load_scenario
from syncguard.verifier import PropertySpec, check, replay, search
from syncguard.verifier.properties import PENDING, judge
from test_verifier_differential import draw_scenario

ROOT = Path(__file__).resolve().parent.parent
_counter = itertools.count()
SEARCHED = ("theorem1", "sync", "satisfaction", "theorem2")  # the properties explore() judges


def _unique_key(mission: object, spec: object, state: ExecState) -> object:
    return next(_counter)  # never equal: nothing merges


def _with_events(drawn_mission: Mission, data: st.DataObject) -> Mission:
    """The drawn mission with ``max_events`` raised to 2 or 3 now and then (the drawn
    envelopes stop at 2)."""
    env = drawn_mission.envelope
    if env is None:
        return drawn_mission
    max_events = data.draw(st.sampled_from((env.max_events, 2, 3)), label="max_events")
    return dataclasses.replace(
        drawn_mission, envelope=dataclasses.replace(env, max_events=max_events)
    )


def _scenario(mission: Mission) -> Scenario:
    text = repr(mission)
    return Scenario(mission, (), "<generated>", hashlib.sha256(text.encode()).hexdigest(), text)


def _specs(drawn: object) -> list[PropertySpec]:
    return [
        PropertySpec(s.name, s.agent, s.from_step, s.assume)
        for s in drawn.specs  # type: ignore[attr-defined]
        if s.name in SEARCHED
    ]


def _outcome(scenario: Scenario, spec: PropertySpec) -> tuple[str, str, str | None]:
    """Status, reason and the trace's JSON without its coverage block."""
    verdict = check(scenario, spec, budget_seconds=120)
    trace = None
    if verdict.trace is not None:
        confirmed = replay(verdict.trace, scenario.mission)
        assert confirmed.confirmed, confirmed.problems
        data = verdict.trace.to_data()
        verdict_block = data["verdict"]
        assert isinstance(verdict_block, dict)
        del verdict_block["coverage"]  # counts the work done: merged states are not explored
        trace = json.dumps(data, indent=1, ensure_ascii=False)
    return verdict.status, verdict.reason if verdict.status == "violated" else "", trace


SETTINGS = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@SETTINGS
@given(st.data())
def test_merging_changes_no_verdict_and_no_trace(data: st.DataObject) -> None:
    drawn = draw_scenario(data, horizons=(2, 3, 4, 4, 5))
    scenario = _scenario(_with_events(drawn.scenario.mission, data))
    for spec in _specs(drawn):
        merged = _outcome(scenario, spec)
        with pytest.MonkeyPatch.context() as m:
            m.setattr(search, "merge_key", _unique_key)
            unmerged = _outcome(scenario, spec)
        if "unknown" in (merged[0], unmerged[0]):
            continue
        assert merged == unmerged, spec


# -- the search as it was: every pass from the roots ----------------------------------------


def _reference(
    mission: Mission, spec: PropertySpec, key: object
) -> tuple[search.Found | None, search.SearchCounts]:
    """The search before passes kept their prefixes: pass ``exact`` walks every sequence of at
    most ``exact`` events from the root again, depth first, merging a state whose ``key`` (a
    function like ``merge_key``; its judgement added) was seen in the same pass."""
    executor = Executor(mission, CachingPlanner(mission))
    counts = search.SearchCounts()
    env = mission.envelope
    max_events = env.max_events if (env is not None and spec.disturbed) else 0
    for exact in range(max_events + 1):
        stack = [executor.init()]
        seen: set[object] = set()
        while stack:
            state = stack.pop()
            used = len(state.events)
            verdict = judge(mission, spec, state.records, final=state.finished)
            k = (key(mission, spec, state), verdict.kind)  # type: ignore[operator]
            if k in seen:
                counts.merged += used == exact
                continue
            seen.add(k)
            counts.states += 1
            if verdict != PENDING or state.finished:
                if used != exact:
                    continue
                counts.runs += 1
                counts.sequences_by_events[exact] = counts.sequences_by_events.get(exact, 0) + 1
                if verdict.kind == "excluded":
                    counts.excluded += 1
                elif verdict.kind == "vacuous":
                    counts.vacuous += 1
                elif verdict.kind == "satisfied":
                    counts.holds += 1
                else:
                    return search.Found(state, verdict, state.events), counts
                continue
            remaining = exact - used
            if remaining and not search._can_still_place(mission, state, remaining):
                continue
            children = []
            if remaining:
                for combo in search.event_combinations(executor, state, remaining):
                    try:
                        children.append(executor.step(state, combo))
                    except DisturbanceError:
                        continue
            children[:0] = [executor.step(state, ())]
            stack.extend(reversed(children))
    return None, counts


def _summary(found: search.Found | None, counts: search.SearchCounts) -> tuple[object, ...]:
    run = None if found is None else (found.state.records, found.events, found.judgement)
    by_events = sorted(counts.sequences_by_events.items())
    return run, counts.runs, by_events, counts.holds, counts.excluded, counts.vacuous, counts.merged


@SETTINGS
@given(st.data())
def test_the_search_is_the_reference_without_walking_again(data: st.DataObject) -> None:
    drawn = draw_scenario(data, horizons=(2, 3, 4, 4, 5))
    mission = _with_events(drawn.scenario.mission, data)
    for spec in _specs(drawn):
        mine = search.explore(mission, spec, lambda: CachingPlanner(mission))
        reference = _reference(mission, spec, _unique_key)
        # the same run found, merged or not
        assert _summary(*mine)[0] == _summary(*reference)[0], spec
        with pytest.MonkeyPatch.context() as m:
            m.setattr(search, "merge_key", _unique_key)
            unmerged = search.explore(mission, spec, lambda: CachingPlanner(mission))
        # without merging, the same runs counted as the reference's (which merges nothing)
        assert _summary(*unmerged)[1:-1] == _summary(*reference)[1:-1], spec
        assert mine[1].states <= unmerged[1].states


def _parts_shuffled(
    mission: Mission, spec: PropertySpec, order: list[int], caps: list[int]
) -> tuple[search.Found | None, search.SearchCounts]:
    """The split search with its groups of subtrees explored in ``order`` (each group's
    subtrees in order, sharing their merged states, as a worker does), each subtree with a cap
    at least the one needed (the largest of that and a drawn one), and counted: what workers
    that take the groups in any order, at any time, give."""
    top = search.max_events_of(mission, spec)
    split = search.split(mission, spec, CachingPlanner(mission))
    results: dict[int, search.PartResult] = {}
    groups = search.groups(split.subtrees)
    extra = iter(caps + [0] * len(split.subtrees))
    if split.found is None and groups:
        pending = [groups[i % len(groups)] for i in order] + list(groups)
        done: set[int] = set()
        for group in pending:
            key = groups.index(group)
            if key in done:
                continue
            done.add(key)
            seen: set[object] = set()
            for subtree in group:
                need = search.cap_of(subtree, search.first_found(results.values()), top)
                cap = min(top, max(need, next(extra)))
                if need >= len(subtree.events):
                    results[subtree.index] = search.explore_subtree(
                        mission, spec, CachingPlanner(mission), subtree, cap=cap, seen=seen
                    )
    return search.counted(split, results, top)


@SETTINGS
@given(st.data())
def test_the_counts_do_not_depend_on_the_order_of_the_subtrees(data: st.DataObject) -> None:
    """Groups of subtrees explored in any order, with any cap at least the one needed, give
    the run and every count that the search in one process gives, for any size of group."""
    drawn = draw_scenario(data, horizons=(2, 3, 4, 4, 5))
    mission = _with_events(drawn.scenario.mission, data)
    size = data.draw(st.sampled_from((search.GROUP_SIZE, 1, 2, 3, 7)), label="group size")
    with pytest.MonkeyPatch.context() as m:
        m.setattr(search, "GROUP_SIZE", size)
        for spec in _specs(drawn):
            mine = search.explore(mission, spec, lambda: CachingPlanner(mission))
            order = data.draw(st.lists(st.integers(0, 200), max_size=12), label="order")
            caps = data.draw(st.lists(st.integers(0, 3), max_size=12), label="caps")
            shuffled = _parts_shuffled(mission, spec, order, caps)
            assert _summary(*shuffled) == _summary(*mine), spec
            assert shuffled[1] == mine[1], spec


# -- by hand ---------------------------------------------------------------------------------


def _line_mission() -> Mission:
    """U flies a line a–b–c–d–e to the site at e, always in sync, replanning every step; a
    gust may push it one hop at steps 1–3, at most twice. Pushed back at step 1, or pushed
    back at step 2, it stands at b after step 2 with the same energy and the same new plan:
    two sequences, one state."""
    nodes = ("a", "b", "c", "d", "e")
    edges = (("a", "b"), ("b", "c"), ("c", "d"), ("d", "e"))
    return Mission(
        name="line",
        horizon=7,
        graph=Graph(nodes, edges, {}, {}),
        agents=(Agent("U", "uav", "a", frozenset(nodes), Energy(9, 9, 1, 0)),),
        sync={},
        tasks=(TaskSite("far", frozenset({"e"}), None),),
        task_updates=(),
        planner=PlannerConfig("alg3", "makespan", 1, 0),
        envelope=Envelope(("U",), 1, 3, 1, 0, 2),
    )


def test_two_disturbance_sequences_meet_and_are_merged() -> None:
    mission = _line_mission()
    spec = PropertySpec("theorem1", assume="none")  # over the envelope
    executor = Executor(mission, CachingPlanner(mission))

    def run(events: tuple[DisturbanceEvent, ...], until: int) -> ExecState:
        state = executor.init()
        while state.step < until:
            k = state.step + 1
            state = executor.step(state, tuple(e for e in events if e.step == k))
        return state

    # a gust at step 1 (b → a) or at step 2 (c → b): U is one step behind either way
    early = run((DisturbanceEvent(1, "U", "a", 0),), 2)
    late = run((DisturbanceEvent(2, "U", "b", 0),), 2)
    assert early.events != late.events
    assert early.realized[1] != late.realized[1]
    assert search.merge_key(mission, spec, early) == search.merge_key(mission, spec, late)

    found, counts = search.explore(mission, spec, lambda: CachingPlanner(mission))
    assert counts.merged > 0
    unmerged_found, unmerged = _reference(mission, spec, _unique_key)
    assert _summary(found, counts)[0] == _summary(unmerged_found, unmerged)[0]
    assert counts.states < unmerged.states


def test_merging_saves_states_on_a_two_event_envelope() -> None:
    """The Fig. 2 demo's Theorem 1 over its envelope, with two events: no more states, the
    same counterexample. (Its equal states are in different subtrees, which the search, split
    by first disturbance, does not merge: docs/semantics.md.)"""
    sc = load_scenario(ROOT / "case_studies/fig2_demo/scenario.yaml")
    env = sc.mission.envelope
    assert env is not None
    mission = dataclasses.replace(sc.mission, envelope=dataclasses.replace(env, max_events=2))
    spec = PropertySpec("theorem1", assume="none")
    found, counts = search.explore(mission, spec, lambda: CachingPlanner(mission))
    unmerged_found, unmerged = _reference(mission, spec, _unique_key)
    assert found is not None and unmerged_found is not None
    assert (found.state.records, found.events) == (
        unmerged_found.state.records,
        unmerged_found.events,
    )
    assert counts.states <= unmerged.states
