"""A trace decodes into values and back without loss, and what the schema cannot say is a
located error (the one decoder: :func:`syncguard.verifier.trace.parse_trace`)."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncguard.executor import StepRecord
from syncguard.model import AgentPlan, JointPlan, TraceError
from syncguard.verifier.trace import parse_trace, read_json, records_from_data

ROOT = Path(__file__).resolve().parent.parent
CHECKED_IN = sorted(
    p
    for d in (
        "tests/data/golden/traces",
        "case_studies/fig2_demo/traces",
        "case_studies/uav_ugv_road/traces",
    )
    for p in (ROOT / d).glob("*.trace.json")
)


def _load(path: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(path.read_text("utf-8"))
    return data


def test_there_are_checked_in_traces() -> None:
    assert len(CHECKED_IN) >= 20


@pytest.mark.parametrize("path", CHECKED_IN, ids=lambda p: p.name)
def test_checked_in_trace_round_trips_byte_for_byte(path: Path) -> None:
    text = path.read_text("utf-8")
    trace = parse_trace(json.loads(text), str(path))
    assert all(isinstance(r, StepRecord) for r in trace.records)
    assert all(r.plan is None or isinstance(r.plan, JointPlan) for r in trace.records)
    assert all(p is None or isinstance(p, AgentPlan) for r in trace.records for p in r.eigen)
    assert json.dumps(trace.to_data(), indent=1) + "\n" == text
    assert parse_trace(trace.to_data()) == trace


SAMPLE = CHECKED_IN[0]


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_a_per_agent_map_missing_an_agent_is_located(data: st.DataObject) -> None:
    doc = _load(SAMPLE)
    steps = doc["steps"]
    i = data.draw(st.integers(0, len(steps) - 1), label="step")
    field = data.draw(st.sampled_from(["realized", "intended", "eigen", "beliefs"]), label="field")
    agent = data.draw(st.sampled_from(doc["agents"]), label="agent")
    del steps[i][field][agent]
    if not steps[i][field]:
        steps[i][field]["someone"] = copy.deepcopy(_load(SAMPLE)["steps"][i][field][agent])
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    assert err.value.messages[0].startswith(f"t.json: steps[{i}].{field}: has agents ")


def test_a_ragged_joint_plan_is_located() -> None:
    doc = _load(SAMPLE)
    i = next(i for i, s in enumerate(doc["steps"]) if s["plan"] is not None)
    plan = doc["steps"][i]["plan"]["agents"]
    first = next(iter(plan))
    if len(plan[first]) > 1:
        plan[first].pop()
    else:
        plan[first].append(plan[first][0])
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    assert f"t.json: steps[{i}].plan: " in err.value.messages[0]
    assert len(doc["agents"]) == 1 or "cover the same steps" in err.value.messages[0]


def test_an_empty_agent_plan_is_located() -> None:
    doc = _load(SAMPLE)
    i, agent = next(
        (i, a) for i, s in enumerate(doc["steps"]) for a, p in s["eigen"].items() if p is not None
    )
    doc["steps"][i]["eigen"][agent]["states"] = []
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    assert list(err.value.messages) == [
        f"t.json: steps[{i}].eigen.{agent}: a plan needs at least one state"
    ]


def test_run_record_steps_decode_with_the_same_decoder() -> None:
    doc = _load(SAMPLE)
    records = records_from_data(doc["steps"], tuple(doc["agents"]), "run.json")
    assert records == parse_trace(doc).records


def test_plan_found_without_a_plan_is_located() -> None:
    doc = _load(SAMPLE)
    i = next(i for i, s in enumerate(doc["steps"]) if s["planner"]["plan_found"])
    doc["steps"][i]["plan"] = None
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    assert list(err.value.messages) == [
        f"t.json: steps[{i}].plan: is null, but planner.plan_found is true"
    ]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ({"name": "sync", "agent": None}, "property sync needs an agent"),
        ({"name": "theorem2", "agent": "U"}, "property theorem2 takes no agent"),
        ({"name": "recoverability", "max_steps": None}, "recoverability needs max_steps"),
        ({"name": "sync", "agent": "U", "max_steps": 3}, "property sync takes no max_steps"),
        ({"name": "plan", "assume": "none"}, "property plan has no hypothesis to drop"),
    ],
)
def test_a_property_the_verifier_would_not_check_is_located(
    edit: dict[str, Any], message: str
) -> None:
    doc = _load(SAMPLE)
    doc["property"].update({"agent": None, "max_steps": None, "until_sync": False})
    doc["property"].update({"assume": None} if edit.get("name") != "sync" else {})
    doc["property"].update(edit)
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    assert err.value.messages[0].startswith(f"t.json: property: {message}")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 5000 + "]" * 5000, "nested too deeply"),
        ('{"seed": ' + "7" * 5000 + "}", "Exceeds the limit"),
        ('{"format": "syncguard-trace/1", "x": "\\ud800"}', "lone surrogate"),
    ],
)
def test_hostile_json_is_bad_input_not_a_crash(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "t.json"
    path.write_text(text, "utf-8")
    with pytest.raises(TraceError) as err:
        read_json(str(path))
    assert message in err.value.messages[0]


@pytest.mark.parametrize("where", ["agents", "violation", "key"])
def test_a_control_character_anywhere_in_a_trace_is_refused(where: str) -> None:
    doc = _load(SAMPLE)
    if where == "agents":
        doc["agents"][0] += "\x1b[2J"
    elif where == "violation":
        doc["violation"]["what"] = "ok\u202eko"
    else:
        step = doc["steps"][0]["realized"]
        first = next(iter(step))
        step[first + "\x07"] = step.pop(first)
    with pytest.raises(TraceError) as err:
        parse_trace(doc, "t.json")
    message = err.value.messages[0]
    assert "control character" in message
    assert "\x1b" not in message and "\u202e" not in message and "\x07" not in message
