"""``plans: every-optimal`` on scenarios with range links and relays: the verifier against the
explicit checker (tests/explicit_checker.py), whose optimal plans come from the exhaustive
planner of tests/bruteforce_planner.py and whose sync test is that planner's own
``sync_by_hand`` (Euclidean distance, breadth-first search over the graph and over the
agents' communication graph; no model code).

The scenarios are ``draw_scenario(range_sync=True)`` of test_verifier_differential.py at
H ≤ 3 (every sync rule's first clause a range link or a relay, mostly three agents so that
relays pass through a third one); the comparison is ``compare_every_optimal`` of
test_verifier_every_optimal.py: equal statuses, every violated trace replayed, the quantifiers
nested (own violated ⇒ every-optimal violated). The plan steps at which a range link or a relay
alone decides a sync are counted, so that the sample is known to exercise them.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from explicit_checker import System
from syncguard.model import InRange, Relay
from test_verifier_differential import draw_scenario
from test_verifier_differential_range import _decided_by_range
from test_verifier_every_optimal import SETTINGS, compare_every_optimal

EXAMPLES = 70
HORIZONS = (2, 3)
BUDGET_SECONDS = 15.0
"""The verifier's budget per every-optimal check: a safety net, as in
test_verifier_every_optimal.py (an unknown verdict is a skip, counted), kept short here since
the suite's time is spent where a check is decided."""


def test_range_scenarios_agree_under_every_optimal() -> None:
    tally: Counter[str] = Counter()
    seen: set[object] = set()
    problems: list[str] = []

    @settings(SETTINGS, max_examples=EXAMPLES)
    @given(st.data())
    def one(data: st.DataObject) -> None:
        drawn = draw_scenario(data, horizons=HORIZONS, range_sync=True)
        mission = drawn.scenario.mission
        if drawn.scenario.text in seen:
            return
        clauses = [c for rule in mission.sync.values() for c in rule]
        if any(isinstance(c, InRange) for c in clauses):
            tally["scenarios with range links"] += 1
        if any(isinstance(c, Relay) for c in clauses):
            tally["scenarios with relays"] += 1
        problems.extend(compare_every_optimal(drawn, tally, seen, budget_seconds=BUDGET_SECONDS))
        _decided_by_range(mission, {"own": System(mission)}, tally)

    started = time.monotonic()
    one()
    tally["scenarios"] = sum(1 for key in seen if isinstance(key, str))
    print(f"\nevery-optimal range/relay: {dict(sorted(tally.items()))}")
    print(f"in {time.monotonic() - started:.0f} s")
    assert problems == []
    skipped = sum(n for what, n in tally.items() if what.startswith("skipped"))
    assert skipped < 0.2 * tally["checks"], tally
    assert tally["scenarios with range links"] >= 15, tally
    assert tally["scenarios with relays"] >= 20, tally
    assert tally["plan steps in sync by range only"] >= 10, tally
    assert tally["plan steps in sync by relay only"] >= 30, tally
    for status in ("holds", "violated"):
        assert tally[f"every-optimal {status}"] >= 15, tally
    # the quantifier matters on this sample too: own holds where another optimal plan violates
    assert tally["own holds -> every-optimal violated"] >= 1, tally
