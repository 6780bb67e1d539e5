"""Property tests: generated valid scenarios load; a broken integer gives a located error."""

from __future__ import annotations

from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from syncguard.model import ScenarioError
from syncguard.scenario import parse_scenario
from syncguard.scenario.yaml_nodes import Path, format_path


@st.composite
def scenarios(draw: st.DrawFn) -> dict[str, Any]:
    """Small valid ``syncguard/1`` scenario documents (plain data)."""
    horizon = draw(st.integers(1, 8))
    graph: dict[str, Any]
    if draw(st.booleans()):
        width, height = draw(st.integers(1, 4)), draw(st.integers(1, 3))
        nodes = [f"{x},{y}" for y in range(height) for x in range(width)]
        graph = {"grid": {"width": width, "height": height}}
    else:
        count = draw(st.integers(1, 6))
        nodes = [f"n{i}" for i in range(count)]
        graph = {
            "nodes": {n: [i, draw(st.integers(-3, 3))] for i, n in enumerate(nodes)},
            "edges": [[nodes[i], nodes[i + 1]] for i in range(count - 1)],
        }
    region_nodes = st.lists(st.sampled_from(nodes), min_size=1, max_size=3, unique=True)
    regions = {f"r{i}": draw(region_nodes) for i in range(draw(st.integers(0, 2)))}
    if regions:
        graph["regions"] = regions
    names = [f"A{i}" for i in range(draw(st.integers(1, 3)))]
    agents: dict[str, Any] = {}
    allowed: dict[str, list[str]] = {}
    with_energy: list[str] = []
    for name in names:
        region = draw(st.sampled_from([None, *regions]))
        own = nodes if region is None else regions[region]
        allowed[name] = own
        agent: dict[str, Any] = {"kind": draw(st.sampled_from(["uav", "ugv"]))}
        agent["start"] = draw(st.sampled_from(own))
        if region is not None:
            agent["nodes"] = region
        if draw(st.booleans()):
            capacity = draw(st.integers(0, 9))
            energy: dict[str, Any] = {"capacity": capacity}
            if draw(st.booleans()):
                energy["initial"] = draw(st.integers(0, capacity))
            if draw(st.booleans()):
                energy["move_cost"] = draw(st.integers(0, 3))
            if draw(st.booleans()):
                energy["wait_cost"] = draw(st.integers(0, 3))
            others = [n for n in names if n != name]
            if bool(regions) and draw(st.booleans()):
                energy["recharge"] = {"rate": draw(st.integers(0, 4)), "at": next(iter(regions))}
            elif bool(others) and draw(st.booleans()):
                energy["recharge"] = {"rate": draw(st.integers(0, 4)), "with": others[:1]}
            agent["energy"] = energy
            with_energy.append(name)
        agents[name] = agent
    doc: dict[str, Any] = {
        "format": "syncguard/1",
        "name": draw(st.sampled_from(["t", "demo", "x-1"])),
        "horizon": horizon,
        "graph": graph,
        "agents": agents,
    }
    if len(names) > 1 and draw(st.booleans()):
        doc["sync"] = {
            names[1]: [{"with": names[0]}] + ([{"at": next(iter(regions))}] if regions else [])
        }
    tasks = [{"id": f"s{i}", "at": draw(region_nodes)} for i in range(draw(st.integers(0, 3)))]
    if tasks:
        doc["tasks"] = tasks
    if horizon >= 2 and draw(st.booleans()):
        update: dict[str, Any] = {"step": draw(st.integers(1, horizon))}
        update["add"] = [{"id": "late", "at": draw(region_nodes), "kinds": ["uav"]}]
        if tasks:
            update["remove"] = [tasks[0]["id"]]
        doc["task_updates"] = [update]
    if draw(st.booleans()):
        doc["planner"] = {
            "algorithm": draw(st.sampled_from(["alg1", "alg3"])),
            "objective": draw(st.sampled_from(["makespan", "energy"])),
            "replan_every": draw(st.integers(1, 3)),
            "seed": draw(st.integers(0, 99)),
        }
    if draw(st.booleans()):
        first = draw(st.integers(1, horizon))
        last = draw(st.integers(first, horizon))
        loss = draw(st.integers(0, 2))
        env_agents = draw(st.lists(st.sampled_from(names), min_size=1, unique=True))
        envelope = {
            "agents": env_agents,
            "steps": [first, last],
            "radius": draw(st.integers(0, 2)),
            "energy_loss": loss,
            "max_events": draw(st.integers(1, 3)),
        }
        dist: dict[str, Any] = {"envelope": envelope}
        who = env_agents[0]
        if draw(st.booleans()):
            event: dict[str, Any] = {"step": draw(st.integers(first, last)), "agent": who}
            event["to"] = draw(st.sampled_from(allowed[who]))
            if who in with_energy:
                event["energy_loss"] = draw(st.integers(0, loss))
            dist["schedule"] = [event]
        doc["disturbances"] = dist
    checks: list[dict[str, Any]] = [{"property": "plan", "expect": "holds"}]
    if draw(st.booleans()):
        checks.append(
            {"property": "sync", "agent": names[-1], "from": draw(st.integers(0, horizon))}
        )
    if draw(st.booleans()):
        checks.append({"property": "recoverability", "max_steps": draw(st.integers(1, 5))})
    else:
        checks.append({"property": "theorem2", "assume": "none", "expect": "violated"})
    doc["check"] = checks
    return doc


def int_paths(value: Any, path: Path = ()) -> list[Path]:
    """Paths of every integer (not boolean) leaf."""
    if isinstance(value, bool):
        return []
    if isinstance(value, int):
        return [path]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in int_paths(v, (*path, k))]
    if isinstance(value, list):
        return [p for i, v in enumerate(value) for p in int_paths(v, (*path, i))]
    return []


def set_path(doc: Any, path: Path, value: Any) -> None:
    for elem in path[:-1]:
        doc = doc[elem]
    doc[path[-1]] = value


SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(scenarios())
def test_valid_scenarios_load(doc: dict[str, Any]) -> None:
    scenario = parse_scenario(yaml.safe_dump(doc, sort_keys=False), "gen.yaml")
    mission = scenario.mission
    assert mission.horizon == doc["horizon"]
    assert mission.agent_names == tuple(doc["agents"])
    assert len(scenario.checks) == len(doc["check"])
    for name, spec in doc["agents"].items():
        assert mission.agent(name).start == spec["start"]


@SETTINGS
@given(scenarios(), st.data())
def test_integer_turned_string_is_located(doc: dict[str, Any], data: st.DataObject) -> None:
    paths = int_paths(doc)
    path = data.draw(st.sampled_from(paths))
    original: Any = doc
    for elem in path:
        original = original[elem]
    set_path(doc, path, str(original))
    text = yaml.safe_dump(doc, sort_keys=False)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "gen.yaml")
    field = format_path(path)
    matching = [p for p in info.value.problems if p.field == field]
    assert matching, f"no problem for {field}: {info.value}"
    problem = matching[0]
    assert "not a string" in problem.message
    assert 1 <= problem.line <= text.count("\n") + 1 and problem.column >= 1
    assert problem.file == "gen.yaml"
    assert str(original) in text.splitlines()[problem.line - 1]
