"""Hand-made scenarios for every property of docs/design.md §5, with verdicts worked out by hand.

The scenarios and the reasoning behind each ``expect`` live in tests/data/verifier/*.yaml (the
comment at the top of each file); here every ``check:`` entry goes through the Python API and
through the independent explicit checker (tests/explicit_checker.py), and every violated
verdict's trace is replayed. The shared examples (tests/data/examples/e*.yaml, copies of
/work/shared/examples) are asserted the same way. late_loss_visit.yaml is the regression test
of a bug the explicit checker found (an agent lost for want of a new plan still satisfied the
site it stood on at that step).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from explicit_checker import Spec, check_explicit
from syncguard.scenario import CheckEntry, Scenario, load_scenario
from syncguard.verifier import PROPERTIES, PropertySpec, check, replay

DATA = Path(__file__).parent / "data"
HAND = sorted((DATA / "verifier").glob("*.yaml"))
EXAMPLES = sorted((DATA / "examples").glob("e*.yaml"))


def _entries(paths: list[Path]) -> list[tuple[Path, int]]:
    return [(p, i) for p in paths for i in range(len(load_scenario(p).checks))]


def _id(entry: tuple[Path, int]) -> str:
    path, i = entry
    c = load_scenario(path).checks[i].spec
    parts = [path.stem, c.name]
    if c.agent:
        parts.append(c.agent)
    if c.from_step:
        parts.append(f"from{c.from_step}")
    if c.assume:
        parts.append("assume-none")
    if c.max_steps is not None:
        parts.append(f"max{c.max_steps}")
    if c.until_sync:
        parts.append("until-sync")
    return "-".join(parts)


def _verify(scenario: Scenario, c: CheckEntry) -> str:
    verdict = check(scenario, c.spec, expect=c.expect)
    if verdict.status == "violated":
        assert verdict.trace is not None and verdict.violation is not None
        assert replay(verdict.trace, scenario.mission, scenario.sha256).confirmed
    return verdict.status


def _explicit(scenario: Scenario, c: CheckEntry) -> str:
    p = c.spec
    spec = Spec(p.name, p.agent, p.from_step, p.assume, p.max_steps, p.until_sync, p.plans)
    return check_explicit(scenario.mission, spec).status


HAND_ENTRIES = _entries(HAND)
EXAMPLE_ENTRIES = _entries(EXAMPLES)


@pytest.mark.parametrize("entry", HAND_ENTRIES, ids=[_id(e) for e in HAND_ENTRIES])
def test_hand_made_expects(entry: tuple[Path, int]) -> None:
    path, i = entry
    scenario = load_scenario(path)
    c = scenario.checks[i]
    assert _verify(scenario, c) == c.expect
    assert _explicit(scenario, c) == c.expect


def test_every_property_holds_and_is_violated_somewhere() -> None:
    seen = {(c.spec.name, c.expect) for p in HAND for c in load_scenario(p).checks}
    for name in PROPERTIES:
        assert (name, "holds") in seen, name
        assert (name, "violated") in seen, name
    # Dropping the hypothesis finds a violation where the hypothesis made the property hold.
    pairs = {
        (p.stem, c.spec.name, c.spec.agent, c.spec.from_step, c.spec.assume, c.expect)
        for p in HAND
        for c in load_scenario(p).checks
    }
    dropped = [
        x
        for x in pairs
        if x[4] == "none" and x[5] == "violated" and (*x[:4], None, "holds") in pairs
    ]
    assert {x[1] for x in dropped} >= {"sync", "satisfaction", "theorem2"}


@pytest.mark.parametrize("entry", EXAMPLE_ENTRIES, ids=[_id(e) for e in EXAMPLE_ENTRIES])
def test_shared_examples(entry: tuple[Path, int]) -> None:
    path, i = entry
    scenario = load_scenario(path)
    c = scenario.checks[i]
    assert _verify(scenario, c) == c.expect
    assert _explicit(scenario, c) == c.expect


def test_late_loss_site_is_confirmed_by_the_executor() -> None:
    """The run the verifier calls a counterexample: the executor confirms s1 at step 2."""
    scenario = load_scenario(DATA / "verifier" / "late_loss_visit.yaml")
    verdict = check(scenario, PropertySpec("theorem2", assume="none"))
    assert verdict.status == "holds", verdict.reason
