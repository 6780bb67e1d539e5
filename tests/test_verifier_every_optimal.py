"""``plans: every-optimal`` (docs/design.md §5, "Plan quantifier"): the verifier against the
independent explicit checker (tests/explicit_checker.py, which lists the optimal plans by the
exhaustive planner of tests/bruteforce_planner.py and the shortest recovery paths by brute
force over the agent's own transitions).

- Random tiny scenarios (``draw_scenario`` of test_verifier_differential.py, with H ≤ 3 and at
  most 2 agents so that the choices stay few enough to list): every property checked with
  ``plans: every-optimal`` by ``syncguard.verifier.check`` and by the checker must get the same
  status, and every violated verdict's trace must replay. A check the verifier answers
  ``unknown`` (more optimal plans than it lists, or its time budget) or the checker ``too-many``
  is skipped, and the skips must stay a small minority. The quantifiers must nest:
  ``own`` violated ⇒ ``every-optimal`` violated; ``every-optimal`` holds ⇒ ``own`` holds or is
  vacuous (the own runs may all be excluded); ``every-optimal`` vacuous ⇒ ``own`` vacuous.
- Hand-made scenarios (tests/data/verifier/eo_*.yaml, the reasoning in each file's header):
  ``own`` holds and ``every-optimal`` is violated, once by another optimal plan and once by
  another shortest recovery path; the counterexample trace replays and records that choice.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from explicit_checker import Spec, System, check_explicit, with_algorithm
from syncguard.executor import StepRecord
from syncguard.scenario import Scenario, load_scenario
from syncguard.verifier import PropertySpec, Verdict, check, replay
from test_verifier_differential import Drawn, draw_scenario

DATA = Path(__file__).parent / "data" / "verifier"

EXAMPLES = 500
"""Hypothesis examples; about a third repeat an earlier scenario and are checked only once."""
HORIZONS = (2, 3, 3)
MAX_AGENTS = 2
BUDGET_SECONDS = 60.0
"""The verifier's budget per check: a safety net (an unknown verdict is a skip, counted)."""


def _spec_args(spec: Spec) -> tuple[object, ...]:
    return (spec.name, spec.agent, spec.from_step, spec.assume, spec.max_steps, spec.until_sync)


def _unknown_kind(verdict: Verdict) -> str | None:
    """Why the verifier gave up: ``too many`` choices to list, or ``time``; ``None`` if the
    reason is neither (a problem)."""
    if "time budget" in verdict.reason:
        return "time"
    if "optimal plans" in verdict.reason or "recovery paths" in verdict.reason:
        return "too many"
    return None


def compare_every_optimal(
    drawn: Drawn,
    tally: Counter[str],
    seen: set[object],
    slow: list[list[object]] | None = None,
    budget_seconds: float = BUDGET_SECONDS,
) -> list[str]:
    """Check every property of ``drawn`` under ``plans: every-optimal`` by the verifier and by
    the explicit checker (and under ``own`` by the verifier, for the inclusions); the
    problems found (empty: none). ``tally`` counts what was checked, skipped and found;
    ``slow`` gets ``[verifier seconds, checker seconds, check]`` of every check;
    ``budget_seconds`` is the verifier's budget per every-optimal check."""
    scenario = drawn.scenario
    mission = scenario.mission
    systems: dict[str, object] = {}
    problems: list[str] = []
    for spec in drawn.specs:
        key = (scenario.text, spec)
        if key in seen:
            tally["repeated checks (not counted)"] += 1
            continue
        seen.add(key)
        seen.add(scenario.text)
        tally["checks"] += 1
        where = f"{spec} on {mission!r}"
        own = check(scenario, PropertySpec(*_spec_args(spec)))  # type: ignore[arg-type]
        every_spec = PropertySpec(*_spec_args(spec), plans="every-optimal")  # type: ignore[arg-type]
        started = time.monotonic()
        every = check(scenario, every_spec, budget_seconds=budget_seconds)
        timing: list[object] = [time.monotonic() - started, 0.0, where]
        if slow is not None:
            slow.append(timing)
        if every.status == "violated":
            assert every.trace is not None
            confirmed = replay(every.trace, mission, scenario.sha256)
            if not confirmed.confirmed:
                problems.append(f"{where}: trace not confirmed: {confirmed.problems}")
        # the quantifiers nest (the verifier against itself)
        if own.status == "violated" and every.status not in ("violated", "unknown"):
            problems.append(f"{where}: own violated, every-optimal {every.status}")
        if every.status == "vacuous" and own.status != "vacuous":
            problems.append(f"{where}: every-optimal vacuous, own {own.status}")
        if every.status == "holds" and own.status == "vacuous":
            tally["every-optimal holds, own vacuous"] += 1
        if every.status == "unknown":
            why = _unknown_kind(every)
            if why is None:
                problems.append(f"{where}: unknown for another reason: {every.reason}")
            tally[f"skipped: verifier unknown ({why})"] += 1
            continue
        started = time.monotonic()
        mine = check_explicit(mission, dataclasses.replace(spec, plans="every-optimal"), systems)
        timing[1] = time.monotonic() - started
        if mine.status == "too-many":
            tally["skipped: checker too many"] += 1
            continue
        tally[f"every-optimal {every.status}"] += 1
        if own.status != every.status:
            tally[f"own {own.status} -> every-optimal {every.status}"] += 1
        if every.status != mine.status:
            problems.append(
                f"{where}: verifier {every.status} ({every.reason}); explicit {mine.status} "
                f"{dict(mine.kinds)} {mine.reasons} {mine.violating_events}"
            )
    return problems


SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def test_random_scenarios_agree_under_every_optimal() -> None:
    tally: Counter[str] = Counter()
    seen: set[object] = set()
    problems: list[str] = []
    slow: list[list[object]] = []

    @SETTINGS
    @given(st.data())
    def one(data: st.DataObject) -> None:
        drawn = draw_scenario(data, horizons=HORIZONS, max_agents=MAX_AGENTS)
        problems.extend(compare_every_optimal(drawn, tally, seen, slow))

    started = time.monotonic()
    one()
    tally["scenarios"] = sum(1 for key in seen if isinstance(key, str))
    print(f"\nevery-optimal: {dict(sorted(tally.items()))} in {time.monotonic() - started:.0f} s")
    times = [(float(v), float(c), str(w)) for v, c, w in slow]  # type: ignore[arg-type]
    verifier, checker = sum(v for v, _, _ in times), sum(c for _, c, _ in times)
    print(f"every-optimal checks: verifier {verifier:.0f} s, explicit checker {checker:.0f} s")
    for v, c, where in sorted(times, key=lambda x: -x[0] - x[1])[:5]:
        print(f"  slowest: verifier {v:.1f} s, checker {c:.1f} s: {where}")
    assert problems == []
    skipped = sum(n for what, n in tally.items() if what.startswith("skipped"))
    assert skipped < 0.2 * tally["checks"], tally
    for status in ("holds", "violated", "vacuous"):
        assert tally[f"every-optimal {status}"] >= 30, tally
    # the quantifier matters on this sample: own holds where another choice violates
    assert tally["own holds -> every-optimal violated"] >= 5, tally


# -- hand-made scenarios ---------------------------------------------------------------------


def _checked(scenario: Scenario, spec: PropertySpec) -> Verdict:
    """The verifier's verdict, its trace replayed, and the explicit checker's status equal."""
    verdict = check(scenario, spec)
    if verdict.status == "violated":
        assert verdict.trace is not None
        confirmed = replay(verdict.trace, scenario.mission, scenario.sha256)
        assert confirmed.confirmed, confirmed.problems
    mine = check_explicit(scenario.mission, Spec(*_spec_args(spec), plans=spec.plans))  # type: ignore[arg-type]
    assert mine.status == verdict.status, (mine.status, mine.kinds, mine.reasons)
    return verdict


def _own_run(scenario: Scenario, verdict: Verdict) -> tuple[StepRecord, ...]:
    """The run of syncguard's own choices under the trace's disturbance events."""
    assert verdict.trace is not None
    system = System(with_algorithm(scenario.mission, "alg3"))
    records = system.run(verdict.trace.events)
    assert records is not None
    return records


def _nodes(states: tuple[object, ...]) -> list[str]:
    return [s.node for s in states]  # type: ignore[attr-defined]


EO_FILES = sorted(DATA.glob("eo_*.yaml"))


@pytest.mark.parametrize("path", EO_FILES, ids=[p.stem for p in EO_FILES])
def test_eo_scenarios_expects(path: Path) -> None:
    scenario = load_scenario(path)
    for entry in scenario.checks:
        assert _checked(scenario, entry.spec).status == entry.expect, entry.spec.label()


def test_another_optimal_plan_misses_the_sync() -> None:
    scenario = load_scenario(DATA / "eo_early_depot_plans.yaml")
    own = _checked(scenario, PropertySpec("sync", "U"))
    every = _checked(scenario, PropertySpec("sync", "U", plans="every-optimal"))
    assert (own.status, every.status) == ("holds", "violated")
    assert every.trace is not None and every.violation is not None
    assert (every.violation.step, every.violation.agent) == (2, "U")
    trace = every.trace.records
    mine = _own_run(scenario, every)
    # the same push ahead onto the depot at step 1, and the same recovery ...
    assert [(e.step, e.agent, e.to) for e in every.trace.events] == [(1, "U", "d")]
    assert trace[1].recoveries == mine[1].recoveries
    assert trace[1].synced == mine[1].synced == ("U", "V")
    # ... but the new plan of step 1 is another optimal one: it leaves the depot at k* = 2
    assert trace[1].plan != mine[1].plan
    assert trace[1].plan is not None and mine[1].plan is not None
    assert _nodes(mine[1].plan.project("U").states) == ["d", "d", "s", "s"]
    assert _nodes(trace[1].plan.project("U").states) == ["d", "s", "d", "d"]
    assert mine[2].realized[0].node == "d" and "U" in mine[2].synced
    assert trace[2].realized[0].node == "s" and "U" not in trace[2].synced


def test_another_recovery_path_passes_a_depot() -> None:
    scenario = load_scenario(DATA / "eo_recovery_through_depot.yaml")
    own = _checked(scenario, PropertySpec("sync", "U"))
    every = _checked(scenario, PropertySpec("sync", "U", plans="every-optimal"))
    assert (own.status, every.status) == ("holds", "violated")
    assert every.trace is not None and every.violation is not None
    assert (every.violation.step, every.violation.agent) == (3, "U")
    trace = every.trace.records
    mine = _own_run(scenario, every)
    # the same plan at step 0 and the same push onto p at step 1 ...
    assert trace[0].plan == mine[0].plan
    assert [(e.step, e.agent, e.to) for e in every.trace.events] == [(1, "U", "p")]
    # ... but the other shortest recovery path, through the depot z
    (theirs,), (ours,) = trace[1].recoveries, mine[1].recoveries
    assert theirs.n_star == ours.n_star == 2
    assert _nodes(ours.path) == ["p", "y", "t"]
    assert _nodes(theirs.path) == ["p", "z", "t"]
    assert "U" in trace[2].synced and "U" not in mine[2].synced
    assert trace[3].realized[0].node == "S" and mine[3].realized[0].node == "t"
