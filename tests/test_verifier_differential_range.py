"""The verifier against the explicit checker (tests/explicit_checker.py) on random tiny
scenarios whose sync rules have range links (``within: X`` / ``within_hops: N``, ``of:``) and
relays (``relay: ..., ground:, max_relays:``): the generator of
tests/test_verifier_differential.py with ``range_sync=True`` (every rule's first clause a range
link or a relay, coordinates on every node), and its comparison — all six properties per
scenario, equal statuses, every violated verdict's trace replayed.

The checker judges range links and relays by its own code (Euclidean distance of the
coordinates, breadth-first search over the whole graph's edges, breadth-first search over the
agents' communication graph), not by ``Mission.in_sync``. The test also counts the plan steps
at which a range link or a relay decides an agent's sync (by that code: in sync with the rule,
not with its ``at:`` / ``with:`` clauses alone), so that the sample is known to exercise them.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import Counter
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from explicit_checker import System, in_sync_rule, joint_at
from syncguard.model import (
    Agent,
    AgentState,
    AtRegion,
    Graph,
    InRange,
    Mission,
    Relay,
    SyncClause,
    TaskSite,
)
from test_verifier_differential import compare, draw_scenario

EXAMPLES = 300

SETTINGS = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _plain(mission: Mission) -> Mission:
    """The mission without its range links and relays (a rule left empty stays empty of
    clauses, hence never in sync here: the rule is compared clause by clause below)."""
    sync = {
        name: tuple(c for c in rule if not isinstance(c, InRange | Relay))
        for name, rule in mission.sync.items()
    }
    return dataclasses.replace(mission, sync=sync)


def _decided_by_range(mission: Mission, systems: dict[str, System], tally: Counter[str]) -> None:
    """Count the steps of the undisturbed runs' initial plans at which an agent is in sync by
    its rule but not by the rule's ``at:`` / ``with:`` clauses (and the other way, which cannot
    happen: recorded so that the assertion below would see it)."""
    plain = _plain(mission)
    for system in systems.values():
        records = system.run((), upto=0)
        plan = None if records is None else records[0].plan
        if plan is None:
            continue
        for k in range(plan.start, plan.end + 1):
            joint = joint_at(plan, k)
            for name, rule in mission.sync.items():
                if not rule:
                    continue
                full = in_sync_rule(mission, name, joint)
                rest = any(not isinstance(c, InRange | Relay) for c in rule) and in_sync_rule(
                    plain, name, joint
                )
                if full and not rest:
                    kind = "relay" if any(isinstance(c, Relay) for c in rule) else "range"
                    tally[f"plan steps in sync by {kind} only"] += 1
                if rest and not full:
                    tally["impossible: in sync without range, not with"] += 1


def test_random_range_scenarios_agree() -> None:
    tally: Counter[str] = Counter()
    problems: list[str] = []

    @SETTINGS
    @given(st.data())
    def one(data: st.DataObject) -> None:
        drawn = draw_scenario(data, range_sync=True)
        mission = drawn.scenario.mission
        clauses = [c for rule in mission.sync.values() for c in rule]
        tally["scenarios"] += 1
        if any(isinstance(c, InRange) for c in clauses):
            tally["scenarios with range links"] += 1
        if any(isinstance(c, Relay) for c in clauses):
            tally["scenarios with relays"] += 1
        systems: dict[str, System] = {}
        found = compare(drawn, tally, systems)
        problems.extend(f"{mission!r}: {p}" for p in found)
        _decided_by_range(mission, systems, tally)

    started = time.monotonic()
    one()
    print(f"\nrange/relay differential: {dict(sorted(tally.items()))}")
    print(f"in {time.monotonic() - started:.0f} s")
    assert problems == []
    assert tally["scenarios"] >= 150, tally
    assert tally["scenarios with range links"] >= 40, tally
    assert tally["scenarios with relays"] >= 40, tally
    assert tally["plan steps in sync by range only"] >= 20, tally
    assert tally["plan steps in sync by relay only"] >= 20, tally
    assert tally["impossible: in sync without range, not with"] == 0, tally
    for status in ("holds", "violated"):
        assert sum(n for what, n in tally.items() if what.endswith(f" {status}")) >= 50, tally


def test_checker_counts_relays_on_a_chain() -> None:
    """The checker's own relay and range code on a line n0 - n1 - n2 - n3 (coordinates 0..3):
    B never in sync; C always in sync (no rule) unless told; ground region {n3}."""
    nodes = ("n0", "n1", "n2", "n3")
    graph = Graph(
        nodes,
        (("n0", "n1"), ("n1", "n2"), ("n2", "n3")),
        {v: (float(i), 0.0) for i, v in enumerate(nodes)},
        {"base": frozenset({"n3"})},
    )

    def mission(clause: SyncClause, c_grounded: bool = True) -> Mission:
        agents = tuple(Agent(a, "uav", "n0", frozenset(nodes)) for a in "ABC")
        never = (AtRegion("nowhere", frozenset()),)
        sync = {"A": (clause,), "B": never, **({} if c_grounded else {"C": never})}
        return Mission("chain", 2, graph, agents, sync, (TaskSite("s", frozenset({"n1"})),))

    def at(*where: str) -> tuple[AgentState, ...]:
        return tuple(AgentState(v) for v in where)

    joint = at("n0", "n1", "n2")
    assert not in_sync_rule(mission(Relay(hops=1, max_relays=0)), "A", joint)
    assert in_sync_rule(mission(Relay(hops=1, max_relays=1)), "A", joint)
    assert in_sync_rule(mission(Relay(metres=1.0)), "A", joint)
    assert not in_sync_rule(mission(Relay(metres=0.99)), "A", joint)
    # C is always in sync, so grounded wherever it stands; B is not, and on n1 it is 2 from n3
    assert not in_sync_rule(mission(Relay(hops=1, max_relays=0)), "A", at("n0", "n1", "n3"))
    ground = Relay(hops=2, ground_name="base", ground=frozenset({"n3"}), max_relays=0)
    assert in_sync_rule(mission(ground, False), "A", at("n0", "n1", "n0"))  # B: n1 - n3
    ground1 = Relay(hops=1, ground_name="base", ground=frozenset({"n3"}), max_relays=0)
    assert not in_sync_rule(mission(ground1, False), "A", at("n0", "n1", "n0"))
    assert in_sync_rule(mission(ground1, False), "A", at("n2", "n1", "n0"))  # A grounded
    assert in_sync_rule(mission(ground1), "A", at("n0", "n1", "n0"))  # C grounded, 0 hops
    assert in_sync_rule(mission(InRange("C", hops=2)), "A", at("n0", "n1", "n2"))
    assert not in_sync_rule(mission(InRange("C", hops=1)), "A", at("n0", "n1", "n2"))
    assert in_sync_rule(mission(InRange("C", metres=2.0)), "A", at("n0", "n1", "n2"))
    assert not in_sync_rule(mission(InRange("C", metres=1.5)), "A", at("n0", "n1", "n2"))
