"""The ``disturbances.random:`` section of the scenario format: the forms that load, the model
they build, and located errors (exit 2) for every bad form."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

from syncguard.cli.main import run
from syncguard.model import Distribution, ModelError, RandomKind, RandomModel, ScenarioError
from syncguard.scenario import parse_scenario, scenario_json_schema
from syncguard.scenario.schema import MAX_ENERGY, MAX_RADIUS, MAX_WEIGHTS

HEAD = """\
format: syncguard/1
name: random-format
horizon: 6
graph:
  nodes: {r0: [0, 0], r1: [1, 0], r2: [2, 0], r3: [3, 0], u1: [1, 1], u2: [2, 1]}
  edges: [[r0, r1], [r1, r2], [r2, r3], [r1, u1], [u1, u2], [u2, r2]]
  regions:
    road: [r0, r1, r2, r3]
agents:
  G: {kind: ugv, start: r3, nodes: road}
  A: {kind: uav, start: r0, energy: {capacity: 4, move_cost: 1, wait_cost: 0}}
  B: {kind: uav, start: r1}
tasks:
  - {id: watch, at: [u2], kinds: [uav]}
disturbances:
"""
"""A scenario up to ``disturbances:`` (line 16); the section under test follows from line 17."""

FIRST = HEAD.count("\n") + 1  # the line the section under test starts at


def scenario(section: str) -> str:
    return HEAD + section


def validate(capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str) -> tuple[int, str]:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    code = run(["validate", str(path)])
    captured = capsys.readouterr()
    return code, captured.err.replace(str(path), "FILE")


def problems(text: str) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "FILE")
    return [str(p) for p in info.value.problems]


# -- valid forms --------------------------------------------------------------------------------


def test_every_form_loads_and_builds_the_model() -> None:
    mission = parse_scenario(
        scenario(
            """\
  random:
    uav:
      probability: 0.05
      steps: [2, 5]
      radius: {uniform: [0, 2]}
      energy_loss: {weights: [0.5, 0.3, 0.2]}
    ugv:
      probability: 1
      radius: {weights: [0, 1, 0, 3]}
      energy_loss: 0
"""
        )
    ).mission
    assert mission.envelope is None  # random: needs no envelope
    model = mission.random_model
    assert model is not None
    uav, ugv = model.kinds
    assert uav == RandomKind(
        "uav", 0.05, 2, 5, Distribution.uniform(0, 2), Distribution.weighted([0.5, 0.3, 0.2])
    )
    assert ugv.kind == "ugv" and (ugv.first, ugv.last) == (1, 6)  # default window [1, H]
    assert ugv.probability == 1.0 and isinstance(ugv.probability, float)
    assert ugv.radius == Distribution.weighted([0, 1, 0, 3])
    assert (ugv.radius.min_value, ugv.radius.max_value) == (1, 3)
    assert ugv.energy_loss == Distribution.fixed(0)
    assert model.of("uav") is uav and model.of("base") is None
    assert (model.first, model.last, model.max_radius, model.max_energy_loss) == (1, 6, 3, 2)


def test_defaults_and_whole_numbers() -> None:
    mission = parse_scenario(scenario("  random:\n    uav: {probability: 0}\n")).mission
    assert mission.random_model == RandomModel(
        (RandomKind("uav", 0.0, 1, 6, Distribution.fixed(1), Distribution.fixed(0)),)
    )
    # a whole number N, and uniform [N, N], are the fixed distribution N
    text = "  random:\n    uav: {probability: 0.5, radius: 3, energy_loss: {uniform: [2, 2]}}\n"
    kind = parse_scenario(scenario(text)).mission.random_model.kinds[0]  # type: ignore[union-attr]
    assert kind.radius == Distribution.fixed(3) and kind.energy_loss == Distribution.fixed(2)


def test_random_sits_beside_envelope_and_schedule() -> None:
    text = scenario(
        """\
  envelope: {agents: [G], steps: [1, 2], radius: 1, energy_loss: 0, max_events: 1}
  schedule:
    - {step: 1, agent: G, to: r2}
  random:
    uav: {probability: 0.2, radius: {uniform: [1, 4]}, energy_loss: 3}
"""
    )
    mission = parse_scenario(text).mission
    assert mission.envelope is not None and mission.envelope.agents == ("G",)
    assert len(mission.schedule) == 1
    # the envelope does not bound the random model (radius 4 > 1, loss 3 > 0, other agents)
    assert mission.random_model is not None and mission.random_model.max_radius == 4


def test_the_limits_are_accepted() -> None:
    text = (
        "  random:\n    uav:\n      probability: 1.0\n      steps: [6, 6]\n"
        f"      radius: {MAX_RADIUS}\n      energy_loss: {{uniform: [0, {MAX_ENERGY}]}}\n"
        f"    ugv: {{probability: 0.0, radius: {{weights: [{', '.join(['1'] * MAX_WEIGHTS)}]}}}}\n"
    )
    model = parse_scenario(scenario(text)).mission.random_model
    assert model is not None
    assert model.max_radius == MAX_RADIUS and model.max_energy_loss == MAX_ENERGY
    assert model.kinds[1].radius.max_value == MAX_WEIGHTS - 1


def test_json_schema_accepts_the_forms_and_refuses_bad_shapes() -> None:
    validator = jsonschema.Draft202012Validator(scenario_json_schema())
    good = yaml.safe_load(
        scenario(
            "  random:\n    uav: {probability: 0.1, radius: 2, energy_loss: {weights: [1, 2]}}\n"
            "    ugv: {probability: 1, radius: {uniform: [0, 3]}}\n"
        )
    )
    assert [e.message for e in validator.iter_errors(good)] == []
    for bad in (
        {"probability": 2},
        {"probability": 0.5, "radius": "x"},
        {"probability": 0.5, "radius": MAX_RADIUS + 1},
        {"probability": 0.5, "energy_loss": {"uniform": [0, 1], "weights": [1]}},
        {"probability": 0.5, "energy_loss": {"weights": [-1]}},
        {"probability": 0.5, "radius": {"uniform": [1]}},
        {"probability": 0.5, "colour": "red"},
        {"radius": 1},
    ):
        document: dict[str, Any] = yaml.safe_load(
            scenario("  random:\n    uav: {probability: 0}\n")
        )
        document["disturbances"]["random"]["uav"] = bad
        assert list(validator.iter_errors(document)), bad


# -- located errors -----------------------------------------------------------------------------

# (section under test, expected problems as "LINE:COL: field: message" relative to FIRST)
BAD = {
    "unknown-kind-close": (
        "  random:\n    uva: {probability: 0.1}\n",
        ["1:5: disturbances.random.uva: unknown kind 'uva': no agent has it (did you mean 'uav'?)"],
    ),
    "unknown-kind-far": (
        "  random:\n    boat: {probability: 0.1}\n",
        [
            "1:5: disturbances.random.boat: unknown kind 'boat': no agent has it "
            "(the agents' kinds: ugv, uav)"
        ],
    ),
    "step-zero": (
        "  random:\n    uav: {probability: 0.1, steps: [0, 3]}\n",
        [
            "1:37: disturbances.random.uav.steps[0]: step 0 is outside 1..6 "
            "(disturbances happen at steps 1..horizon)"
        ],
    ),
    "step-past-horizon": (
        "  random:\n    uav: {probability: 0.1, steps: [2, 9]}\n",
        [
            "1:40: disturbances.random.uav.steps[1]: step 9 is outside 1..6 "
            "(disturbances happen at steps 1..horizon)"
        ],
    ),
    "first-after-last": (
        "  random:\n    uav: {probability: 0.1, steps: [5, 2]}\n",
        ["1:36: disturbances.random.uav.steps: first step 5 is after last step 2"],
    ),
    "uniform-lo-above-hi": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {uniform: [3, 1]}\n",
        ["3:25: disturbances.random.uav.radius.uniform: lo 3 is above hi 1 (write [lo, hi])"],
    ),
    "weights-all-zero": (
        "  random:\n    uav:\n      probability: 0.1\n      energy_loss: {weights: [0, 0.0]}\n",
        [
            "3:30: disturbances.random.uav.energy_loss.weights: the weights are all 0 "
            "(at least one must be > 0)"
        ],
    ),
    "weight-negative": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {weights: [1, -2]}\n",
        ["3:29: disturbances.random.uav.radius.weights[1]: must be >= 0, not -2"],
    ),
    "weight-nan": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {weights: [.nan, 1]}\n",
        ["3:26: disturbances.random.uav.radius.weights[0]: must be a finite number, not .nan"],
    ),
    "weight-inf": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {weights: [1, .inf]}\n",
        ["3:29: disturbances.random.uav.radius.weights[1]: must be a finite number, not .inf"],
    ),
    "weights-empty": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {weights: []}\n",
        ["3:25: disturbances.random.uav.radius.weights: needs at least 1 item(s), has 0"],
    ),
    "too-many-weights": (
        "  random:\n    uav:\n      probability: 0.1\n"
        f"      radius: {{weights: [{', '.join(['1'] * (MAX_WEIGHTS + 1))}]}}\n",
        [
            "3:25: disturbances.random.uav.radius.weights: allows at most "
            f"{MAX_WEIGHTS} item(s), has {MAX_WEIGHTS + 1}"
        ],
    ),
    "loss-without-energy-fixed": (
        "  random:\n    ugv: {probability: 0.1, energy_loss: 1}\n",
        [
            "1:42: disturbances.random.ugv.energy_loss: energy_loss needs agents with energy: "
            "no agent of kind 'ugv' has energy"
        ],
    ),
    "loss-without-energy-weights": (
        "  random:\n    ugv: {probability: 0.1, energy_loss: {weights: [0, 1]}}\n",
        [
            "1:42: disturbances.random.ugv.energy_loss: energy_loss needs agents with energy: "
            "no agent of kind 'ugv' has energy"
        ],
    ),
    "probability-above-one": (
        "  random:\n    uav: {probability: 1.5}\n",
        ["1:24: disturbances.random.uav.probability: must be <= 1, not 1.5"],
    ),
    "probability-negative": (
        "  random:\n    uav: {probability: -1}\n",
        ["1:24: disturbances.random.uav.probability: must be >= 0, not -1"],
    ),
    "probability-nan": (
        "  random:\n    uav: {probability: .nan}\n",
        ["1:24: disturbances.random.uav.probability: must be a finite number, not .nan"],
    ),
    "probability-inf": (
        "  random:\n    uav: {probability: .inf}\n",
        ["1:24: disturbances.random.uav.probability: must be a finite number, not .inf"],
    ),
    "probability-boolean": (
        "  random:\n    uav: {probability: true}\n",
        ["1:24: disturbances.random.uav.probability: must be a number, not a boolean (true)"],
    ),
    "probability-string": (
        "  random:\n    uav: {probability: '0.5'}\n",
        ["1:24: disturbances.random.uav.probability: must be a number, not a string ('0.5')"],
    ),
    "probability-missing": (
        "  random:\n    uav: {radius: 1}\n",
        ["1:10: disturbances.random.uav.probability: missing required key 'probability'"],
    ),
    "radius-too-large": (
        f"  random:\n    uav: {{probability: 0.1, radius: {MAX_RADIUS + 1}}}\n",
        [f"1:37: disturbances.random.uav.radius: must be <= {MAX_RADIUS}, not {MAX_RADIUS + 1}"],
    ),
    "radius-negative": (
        "  random:\n    uav: {probability: 0.1, radius: -1}\n",
        ["1:37: disturbances.random.uav.radius: must be >= 0, not -1"],
    ),
    "loss-too-large": (
        "  random:\n"
        f"    uav: {{probability: 0.1, energy_loss: {{uniform: [0, {MAX_ENERGY + 1}]}}}}\n",
        [
            f"1:56: disturbances.random.uav.energy_loss.uniform[1]: must be <= {MAX_ENERGY}, "
            f"not {MAX_ENERGY + 1}"
        ],
    ),
    "radius-string": (
        "  random:\n    uav: {probability: 0.1, radius: wide}\n",
        [
            "1:37: disturbances.random.uav.radius: must be a whole number N, {uniform: [lo, hi]} "
            "or {weights: [w0, w1, ...]}, not a string ('wide')"
        ],
    ),
    "radius-float": (
        "  random:\n    uav: {probability: 0.1, radius: 1.5}\n",
        [
            "1:37: disturbances.random.uav.radius: must be a whole number N, {uniform: [lo, hi]} "
            "or {weights: [w0, w1, ...]}, not a number (1.5)"
        ],
    ),
    "uniform-and-weights": (
        "  random:\n    uav:\n      probability: 0.1\n"
        "      radius: {uniform: [0, 1], weights: [1, 1]}\n",
        ["3:33: disturbances.random.uav.radius.weights: give either uniform or weights, not both"],
    ),
    "neither-form": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {}\n",
        ["3:7: disturbances.random.uav.radius: needs uniform: [lo, hi] or weights: [w0, w1, ...]"],
    ),
    "uniform-one-value": (
        "  random:\n    uav:\n      probability: 0.1\n      radius: {uniform: [2]}\n",
        ["3:25: disturbances.random.uav.radius.uniform: needs at least 2 item(s), has 1"],
    ),
    "unknown-key": (
        "  random:\n    uav: {probabilty: 0.1}\n",
        [
            "1:11: disturbances.random.uav.probabilty: unknown key 'probabilty' "
            "(did you mean 'probability'?)",
            "1:10: disturbances.random.uav.probability: missing required key 'probability'",
        ],
    ),
    "unknown-form": (
        "  random:\n    uav: {probability: 0.1, radius: {normal: [0, 1]}}\n",
        [
            "1:38: disturbances.random.uav.radius.normal: unknown key 'normal' "
            "(allowed: uniform, weights)"
        ],
    ),
    "empty-section": (
        "  random: {}\n",
        ["0:11: disturbances.random: needs at least 1 item(s), has 0"],
    ),
}


def _absolute(expected: str) -> str:
    line, rest = expected.split(":", 1)
    return f"FILE:{FIRST + int(line)}:{rest}"


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_forms_are_located(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, case: str
) -> None:
    section, expected = BAD[case]
    code, err = validate(capsys, tmp_path, scenario(section))
    assert code == 2
    assert "Traceback" not in err
    assert sorted(err.strip().splitlines()) == sorted(_absolute(e) for e in expected)


def test_every_problem_of_the_section_is_reported_at_once() -> None:
    found = problems(
        scenario(
            """\
  random:
    uva: {probability: 0.1}
    ugv: {probability: .nan, steps: [0, 7], radius: {uniform: [3, 1]}, energy_loss: 1}
    uav: {probability: 1, steps: [5, 2], radius: {weights: [0, 0]}}
"""
        )
    )
    fields = [p.split(": ")[1] for p in found]
    assert fields == [
        "disturbances.random.uva",
        "disturbances.random.ugv.probability",
        "disturbances.random.ugv.steps[0]",
        "disturbances.random.ugv.radius.uniform",
        "disturbances.random.ugv.energy_loss",
        "disturbances.random.uav.steps",
        "disturbances.random.uav.radius.weights",
    ]


def test_no_second_problem_from_a_broken_value() -> None:
    # a broken loss is not also "needs agents with energy"; a broken window not also "first
    # after last"; a kind is not "unknown" while some agent's kind is itself broken
    assert problems(scenario("  random:\n    ugv: {probability: 0.1, energy_loss: -1}\n")) == [
        f"FILE:{FIRST + 1}:42: disturbances.random.ugv.energy_loss: must be >= 0, not -1"
    ]
    text = scenario("  random:\n    uav: {probability: 0.1, steps: [5, true]}\n")
    assert [p.split(": ")[1] for p in problems(text)] == ["disturbances.random.uav.steps[1]"]
    text = scenario("  random:\n    boat: {probability: 0.1}\n").replace(
        "B: {kind: uav", "B: {kind: [uav]"
    )
    assert [p.split(": ")[1] for p in problems(text)] == ["agents.B.kind"]


def test_loss_is_fine_where_some_agent_of_the_kind_has_energy() -> None:
    # uav: A has energy, B has none (B's loss is then always 0); a loss of 0, or weights that
    # can only give 0, need no energy at all
    text = scenario(
        "  random:\n    uav: {probability: 0.1, energy_loss: 2}\n"
        "    ugv: {probability: 0.1, energy_loss: {weights: [1, 0, 0]}}\n"
    )
    model = parse_scenario(text).mission.random_model
    assert model is not None and model.kinds[1].energy_loss.max_value == 0


def test_existing_messages_are_unchanged() -> None:
    text = scenario(
        """\
  envelope: {agents: [G, G], steps: [5, 2]}
  schedule:
    - {step: 1, agent: G, to: r2}
"""
    )
    assert problems(text) == [
        f"FILE:{FIRST}:26: disturbances.envelope.agents[1]: agent 'G' is listed twice",
        f"FILE:{FIRST}:37: disturbances.envelope.steps: first step 5 is after last step 2",
    ]
    # a schedule still needs an envelope, random: or not
    text = scenario(
        "  random:\n    ugv: {probability: 0.1}\n  schedule:\n    - {step: 1, agent: G, to: r2}\n"
    )
    assert problems(text) == [
        f"FILE:{FIRST + 2}:3: disturbances.schedule: a schedule needs disturbances.envelope "
        "(events must lie inside it)"
    ]


# -- the model's own checks ---------------------------------------------------------------------


def test_the_model_refuses_what_validation_refuses() -> None:
    with pytest.raises(ModelError):
        Distribution.uniform(3, 1)
    with pytest.raises(ModelError):
        Distribution.weighted([0, 0])
    with pytest.raises(ModelError):
        Distribution.weighted([1, math.nan])
    with pytest.raises(ModelError):
        Distribution.weighted([1, -1])
    with pytest.raises(ModelError):
        Distribution.weighted([])
    with pytest.raises(ModelError):
        RandomKind("uav", 1.5, 1, 2)
    with pytest.raises(ModelError):
        RandomKind("uav", math.nan, 1, 2)
    with pytest.raises(ModelError):
        RandomKind("uav", 0.5, 3, 2)
    with pytest.raises(ModelError):
        RandomModel((RandomKind("uav", 0.5, 1, 2), RandomKind("uav", 0.1, 1, 2)))
    mission = parse_scenario(scenario("  random:\n    uav: {probability: 0}\n")).mission
    from dataclasses import replace

    with pytest.raises(ModelError, match="no agent has kind 'boat'"):
        replace(mission, random_model=RandomModel((RandomKind("boat", 0.5, 1, 2),)))
    with pytest.raises(ModelError, match="past the horizon"):
        replace(mission, random_model=RandomModel((RandomKind("uav", 0.5, 1, 7),)))
