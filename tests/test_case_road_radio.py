"""The road mission with radio links (``case_studies/uav_ugv_road/scenario_radio.yaml``) against
the co-location mission on the same map (``scenario.yaml``): the same mission but for the sync
rules, and what the radio links change in the run of the scheduled gust (case_studies/README.md,
"Radio links instead of co-location")."""

from __future__ import annotations

from pathlib import Path

import pytest

from syncguard.executor import run
from syncguard.model import InRange, Relay
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import load_scenario

HERE = Path(__file__).parents[1] / "case_studies" / "uav_ugv_road"
COLOCATION = HERE / "scenario.yaml"
RADIO = HERE / "scenario_radio.yaml"
UAVS = ("A0", "A1", "A2", "A3")


def test_the_radio_mission_differs_only_in_its_sync_rules() -> None:
    a, b = load_scenario(COLOCATION), load_scenario(RADIO)
    ma, mb = a.mission, b.mission
    assert (ma.graph.nodes, ma.graph.edges, ma.graph.regions) == (
        mb.graph.nodes,
        mb.graph.edges,
        mb.graph.regions,
    )
    assert ma.agents == mb.agents and ma.tasks == mb.tasks and ma.horizon == mb.horizon
    assert ma.envelope == mb.envelope and ma.schedule == mb.schedule
    assert ma.planner == mb.planner
    assert [c.spec for c in a.checks] == [c.spec for c in b.checks]
    for uav in UAVS:
        (clause,) = mb.sync[uav]
        assert isinstance(clause, Relay)
        assert (clause.metres, clause.ground_name, clause.max_relays) == (2.0, "depot", None)
    assert not any(isinstance(c, InRange | Relay) for rule in ma.sync.values() for c in rule)


def _uav_sync_steps(records: object) -> int:
    return sum(sum(1 for a in UAVS if a in r.synced) for r in records)  # type: ignore[attr-defined]


@pytest.mark.slow
def test_radio_links_sync_more_often_and_finish_sooner() -> None:
    """The scheduled gust's run on both missions: with radio links the UAVs are in sync at 133
    of their 164 agent-steps (co-location: 115) and the road is covered at step 10 (14)."""
    found = {}
    for path in (COLOCATION, RADIO):
        mission = load_scenario(path).mission
        result = run(mission, CachingPlanner(mission))
        found[path.name] = (result.outcome.task_time, _uav_sync_steps(result.records))
        assert not result.outcome.aborted
    assert found == {"scenario.yaml": (14, 115), "scenario_radio.yaml": (10, 133)}
