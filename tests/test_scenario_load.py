"""Good scenario files load into the right model Mission (docs/design.md §2, §6)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from syncguard.model import AtRegion, Mission, PlannerConfig, TaskSite, WithAgent
from syncguard.model.properties import PropertySpec
from syncguard.scenario import CheckEntry, Location, Scenario, load_scenario, parse_scenario

ROOT = Path(__file__).parent.parent
EXAMPLES = Path(__file__).parent / "data" / "examples"
CASE_STUDY = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
GOOD = sorted(EXAMPLES.glob("*.yaml")) + ([CASE_STUDY] if CASE_STUDY.exists() else [])


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_good_files_load(path: Path) -> None:
    scenario = load_scenario(path)
    assert isinstance(scenario, Scenario)
    assert isinstance(scenario.mission, Mission)
    assert scenario.path == str(path)
    assert scenario.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert scenario.text == path.read_text(encoding="utf-8")
    for check in scenario.checks:
        assert check.location.line >= 1 and check.location.column >= 1


def test_design_example_fig2() -> None:
    scenario = load_scenario(EXAMPLES / "design_fig2_demo.yaml")
    m = scenario.mission
    assert m.name == "fig2-demo"
    assert m.horizon == 12
    # grid: 6 x 3 nodes named "x,y", row-major, 4-neighbour edges
    assert len(m.graph.nodes) == 18
    assert m.graph.nodes[:7] == ("0,0", "1,0", "2,0", "3,0", "4,0", "5,0", "0,1")
    assert set(m.graph.neighbours("1,1")) == {"0,1", "2,1", "1,0", "1,2"}
    assert m.graph.region("depot") == frozenset({"0,1", "5,1"})
    assert len(m.graph.region("road")) == 6
    assert m.agent_names == ("G", "A1", "A2")
    g, a1, a2 = m.agents
    assert g.kind == "ugv" and g.start == "0,1" and g.nodes == m.graph.region("road")
    assert g.energy is None
    assert a1.nodes == frozenset(m.graph.nodes)  # nodes default to every node
    assert a1.energy is not None and a2.energy is not None
    assert (a1.energy.capacity, a1.energy.initial) == (6, 6)
    assert a2.energy.initial == 6  # initial defaults to capacity
    assert a1.energy.move_cost == 1 and a1.energy.wait_cost == 1
    recharge = a1.energy.recharge
    assert recharge is not None
    assert recharge.rate == 3
    assert recharge.at == frozenset({"0,1", "5,1"}) and recharge.at_region == "depot"
    assert recharge.with_agents == ("G",)
    assert m.sync_rule("A1") == (AtRegion("depot", frozenset({"0,1", "5,1"})), WithAgent("G"))
    assert m.always_in_sync("G")
    assert m.tasks == (
        TaskSite("s1", frozenset({"2,0"}), frozenset({"uav"})),
        TaskSite("s2", frozenset({"4,2"}), None),
    )
    (update,) = m.task_updates
    assert update.step == 6
    assert update.add == (TaskSite("s3", frozenset({"3,0"})),)
    assert update.remove == ("s1",)
    assert m.planner == PlannerConfig("alg3", "makespan", 1, 0)
    assert m.envelope is not None
    env = m.envelope
    assert (env.agents, env.first, env.last) == (("A1", "A2"), 1, 10)
    assert (env.radius, env.energy_loss, env.max_events) == (1, 0, 1)
    (event,) = m.schedule
    assert (event.step, event.agent, event.to, event.energy_loss) == (2, "A2", "2,2", 0)
    assert [c.spec.name for c in scenario.checks] == ["plan", "sync", "theorem2", "recoverability"]
    assert scenario.checks[1] == CheckEntry(
        PropertySpec("sync", agent="A2"),
        expect="holds",
        location=Location(scenario.checks[1].location.line, 5),
    )
    assert scenario.checks[3].spec.until_sync is True
    assert scenario.checks[3].spec.max_steps is None


def test_e1_line_depot() -> None:
    scenario = load_scenario(EXAMPLES / "e1_line_depot.yaml")
    m = scenario.mission
    assert m.graph.nodes == ("n0", "n1", "n2", "n3", "n4")
    assert m.graph.coords["n3"] == (3.0, 0.0)
    assert m.graph.neighbours("n2") == ("n1", "n3")
    assert m.agent("U").energy is None
    assert m.planner.replan_every == 1 and m.planner.seed == 0  # defaults
    assert m.envelope is not None and m.envelope.agents == ("U",)
    assert m.schedule == ()
    checks = scenario.checks
    assert len(checks) == 9
    assert checks[4] == CheckEntry(
        PropertySpec("satisfaction", "U", 0, "none", None, False),
        "violated",
        Location(checks[4].location.line, 5),
    )
    assert checks[8].spec.max_steps == 2 and not checks[8].spec.until_sync
    text = (EXAMPLES / "e1_line_depot.yaml").read_text(encoding="utf-8").splitlines()
    for check in checks:
        assert "property:" in text[check.location.line - 1]


def test_e2_rendezvous() -> None:
    m = load_scenario(EXAMPLES / "e2_rendezvous_alg1.yaml").mission
    assert m.planner.algorithm == "alg1"
    a = m.agent("A")
    assert a.energy is not None and a.energy.recharge is not None
    assert a.energy.recharge.at == frozenset() and a.energy.recharge.at_region is None
    assert a.recharge_partners == ("G",)
    assert m.agent("G").nodes == frozenset({"r0", "r1", "r2", "r3"})
    assert m.sync_rule("A") == (WithAgent("G"),)


def test_e3_no_energy_defaults() -> None:
    scenario = load_scenario(EXAMPLES / "e3_no_energy.yaml")
    m = scenario.mission
    energy = m.agent("U").energy
    assert energy is not None
    assert (energy.capacity, energy.initial, energy.move_cost, energy.wait_cost) == (2, 2, 1, 0)
    assert energy.recharge is None
    assert m.sync == {} and m.envelope is None and m.task_updates == ()
    assert m.planner == PlannerConfig()
    assert scenario.checks == (CheckEntry(PropertySpec("plan"), "violated", Location(13, 5)),)


MINIMAL = """\
format: syncguard/1
name: minimal
horizon: 3
graph:
  grid: {width: 2, height: 2}
agents:
  U: {kind: uav, start: "1,1", energy: {capacity: 5}}
check:
  - {property: recoverability, max_steps: 2, agent: U, from: 1}
"""


def test_minimal_defaults() -> None:
    scenario = parse_scenario(MINIMAL, "minimal.yaml")
    m = scenario.mission
    assert m.graph.nodes == ("0,0", "1,0", "0,1", "1,1")
    assert m.graph.regions == {}
    energy = m.agent("U").energy
    assert energy is not None
    assert (energy.initial, energy.move_cost, energy.wait_cost) == (5, 1, 0)
    assert m.tasks == () and m.schedule == () and m.envelope is None
    assert m.initial_state()[0].node == "1,1"
    (entry,) = scenario.checks
    check = entry.spec
    assert (check.name, check.agent, check.from_step, check.max_steps) == (
        "recoverability",
        "U",
        1,
        2,
    )
    assert entry.location == Location(9, 5)
    assert scenario.path == "minimal.yaml"
    assert scenario.sha256 == hashlib.sha256(MINIMAL.encode()).hexdigest()


def test_envelope_defaults_and_energy_schedule() -> None:
    text = MINIMAL.replace(
        "check:",
        "disturbances:\n"
        "  envelope: {agents: [U], steps: [1, 3], energy_loss: 2}\n"
        "  schedule: [{step: 2, agent: U, energy_loss: 2}]\n"
        "check:",
    )
    m = parse_scenario(text, "d.yaml").mission
    assert m.envelope is not None
    assert (m.envelope.radius, m.envelope.energy_loss, m.envelope.max_events) == (1, 2, 1)
    assert m.schedule[0].to is None and m.schedule[0].energy_loss == 2


def test_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + MINIMAL.encode())
    scenario = load_scenario(path)
    assert scenario.mission.name == "minimal"
    assert scenario.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()


def test_anchors_and_aliases_are_fine() -> None:
    text = MINIMAL.replace(
        'U: {kind: uav, start: "1,1", energy: {capacity: 5}}',
        'U: {kind: uav, start: "1,1", energy: &battery {capacity: 5}}\n'
        '  V: {kind: uav, start: "0,0", energy: *battery}',
    )
    m = parse_scenario(text, "alias.yaml").mission
    assert m.agent("V").energy == m.agent("U").energy


def test_task_update_removes_site_added_earlier() -> None:
    text = MINIMAL.replace(
        "check:",
        "tasks: [{id: a, at: ['0,0']}]\n"
        "task_updates:\n"
        "  - {step: 3, remove: [b]}\n"
        "  - {step: 1, add: [{id: b, at: ['1,0'], kinds: [uav]}], remove: [a]}\n"
        "check:",
    )
    m = parse_scenario(text, "u.yaml").mission
    assert [s.id for s in m.sites_at(0)] == ["a"]
    assert [s.id for s in m.sites_at(1)] == ["b"]
    assert m.sites_at(3) == ()
