"""Bounds on every number of the scenario format (hardening).

A capacity of 10^30, an energy loss of 10^21 or a seed of 2^64 used to validate and then keep
``plan``/``verify`` busy for minutes at many GB (or wrap around silently); NaN and infinite
coordinates used to validate and then break the SVG map and the HTML viewer. Every number is now
bounded at validate time, with a located message (``FILE:LINE:COL: field: message``) and exit 2.
See the "Limits" section of docs/scenario-format.md.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from syncguard.cli.main import run
from syncguard.scenario import parse_scenario, scenario_json_schema
from syncguard.scenario.schema import (
    MAX_COORDINATE,
    MAX_ENERGY,
    MAX_ENERGY_STEPS,
    MAX_EVENTS,
    MAX_GRID_NODES,
    MAX_HORIZON,
    MAX_RADIUS,
    MAX_RECOVERY_STEPS,
    MAX_REPLAN_EVERY,
    MAX_SEED,
)

ROOT = Path(__file__).parent.parent

# Every number of the format is a placeholder @name@ here; DEFAULTS makes a valid scenario.
TEMPLATE = """\
format: syncguard/1
name: bounds
horizon: @horizon@
graph:
  nodes: {a: [@x@, @y@], b: [1, 0]}
  edges: [[a, b]]
  regions: {base: [a]}
agents:
  U:
    kind: uav
    start: a
    energy:
      capacity: @capacity@
      initial: @initial@
      move_cost: @move_cost@
      wait_cost: @wait_cost@
      recharge: {rate: @rate@, at: base}
sync:
  U: [{at: base}]
tasks:
  - {id: t, at: [b]}
task_updates:
  - {step: @update_step@, add: [{id: u, at: [a]}]}
planner: {replan_every: @replan_every@, seed: @seed@}
disturbances:
  envelope:
    agents: [U]
    steps: [@first@, @last@]
    radius: @radius@
    energy_loss: @energy_loss@
    max_events: @max_events@
  schedule:
    - {step: @event_step@, agent: U, energy_loss: @event_loss@}
check:
  - {property: recoverability, max_steps: @max_steps@, from: @from@}
"""

DEFAULTS: dict[str, object] = {
    "horizon": 2,
    "x": 0,
    "y": 0,
    "capacity": 2,
    "initial": 2,
    "move_cost": 1,
    "wait_cost": 0,
    "rate": 1,
    "update_step": 1,
    "replan_every": 1,
    "seed": 0,
    "first": 1,
    "last": 2,
    "radius": 1,
    "energy_loss": 1,
    "max_events": 1,
    "event_step": 1,
    "event_loss": 1,
    "max_steps": 1,
    "from": 0,
}

FIELDS = {
    "horizon": "horizon",
    "x": "graph.nodes.a[0]",
    "y": "graph.nodes.a[1]",
    "capacity": "agents.U.energy.capacity",
    "initial": "agents.U.energy.initial",
    "move_cost": "agents.U.energy.move_cost",
    "wait_cost": "agents.U.energy.wait_cost",
    "rate": "agents.U.energy.recharge.rate",
    "update_step": "task_updates[0].step",
    "replan_every": "planner.replan_every",
    "seed": "planner.seed",
    "first": "disturbances.envelope.steps[0]",
    "last": "disturbances.envelope.steps[1]",
    "radius": "disturbances.envelope.radius",
    "energy_loss": "disturbances.envelope.energy_loss",
    "max_events": "disturbances.envelope.max_events",
    "event_step": "disturbances.schedule[0].step",
    "event_loss": "disturbances.schedule[0].energy_loss",
    "max_steps": "check[0].max_steps",
    "from": "check[0].from",
}

PLACEHOLDER = re.compile(r"@(\w+)@")


def yaml_scalar(value: object) -> str:
    """``value`` written as YAML does (``.nan``, ``1.0e+20``, ...)."""
    if isinstance(value, str):
        return value
    return yaml.safe_dump(value).split("\n")[0]


def scenario(**values: object) -> str:
    merged = {**DEFAULTS, **values}
    return PLACEHOLDER.sub(lambda m: yaml_scalar(merged[m.group(1)]), TEMPLATE)


def position(name: str, **values: object) -> tuple[int, int]:
    """Line and column (1-based) of placeholder ``name`` in ``scenario(**values)``."""
    merged = {**DEFAULTS, **values}
    match = re.search(f"@{name}@", TEMPLATE)
    assert match is not None
    before = PLACEHOLDER.sub(lambda m: yaml_scalar(merged[m.group(1)]), TEMPLATE[: match.start()])
    line = before.count("\n") + 1
    return line, len(before) - (before.rfind("\n") + 1) + 1


def validate(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, text: str, name: str = "s.yaml"
) -> tuple[int, str, str]:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    code = run(["validate", str(path)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err.replace(str(path), "FILE")


@dataclass(frozen=True)
class Limit:
    """A number at ``name`` whose largest (or smallest) accepted value is ``at``; ``extra`` are
    the other values the scenario needs around it (e.g. a capacity for an initial level)."""

    name: str
    at: int | float
    past: int | float
    message: str
    extra: tuple[tuple[str, object], ...] = ()


LIMITS = [
    Limit("horizon", MAX_HORIZON, MAX_HORIZON + 1, f"must be <= {MAX_HORIZON}"),
    Limit("capacity", MAX_ENERGY, MAX_ENERGY + 1, f"must be <= {MAX_ENERGY}"),
    Limit(
        "initial",
        MAX_ENERGY,
        MAX_ENERGY + 1,
        f"must be <= {MAX_ENERGY}",
        (("capacity", MAX_ENERGY),),
    ),
    Limit("move_cost", MAX_ENERGY, MAX_ENERGY + 1, f"must be <= {MAX_ENERGY}"),
    Limit("wait_cost", MAX_ENERGY, MAX_ENERGY + 1, f"must be <= {MAX_ENERGY}"),
    Limit("rate", MAX_ENERGY, MAX_ENERGY + 1, f"must be <= {MAX_ENERGY}"),
    Limit("energy_loss", MAX_ENERGY, MAX_ENERGY + 1, f"must be <= {MAX_ENERGY}"),
    Limit(
        "event_loss",
        MAX_ENERGY,
        MAX_ENERGY + 1,
        f"must be <= {MAX_ENERGY}",
        (("energy_loss", MAX_ENERGY),),
    ),
    Limit("radius", MAX_RADIUS, MAX_RADIUS + 1, f"must be <= {MAX_RADIUS}"),
    Limit("max_events", MAX_EVENTS, MAX_EVENTS + 1, f"must be <= {MAX_EVENTS}"),
    Limit("seed", MAX_SEED, MAX_SEED + 1, f"must be <= {MAX_SEED}"),
    Limit("replan_every", MAX_REPLAN_EVERY, MAX_REPLAN_EVERY + 1, f"must be <= {MAX_REPLAN_EVERY}"),
    Limit(
        "max_steps", MAX_RECOVERY_STEPS, MAX_RECOVERY_STEPS + 1, f"must be <= {MAX_RECOVERY_STEPS}"
    ),
    Limit("x", MAX_COORDINATE, MAX_COORDINATE + 1, f"must be <= {MAX_COORDINATE}"),
    Limit("y", -MAX_COORDINATE, -MAX_COORDINATE - 1, f"must be >= -{MAX_COORDINATE}"),
    Limit("x", float(MAX_COORDINATE), MAX_COORDINATE + 0.5, f"must be <= {MAX_COORDINATE}"),
    Limit("y", -float(MAX_COORDINATE), -1e300, f"must be >= -{MAX_COORDINATE}"),
]
LIMIT_IDS = [f"{lim.name}={lim.past}" for lim in LIMITS]


def test_the_template_is_valid(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = validate(capsys, tmp_path, scenario())
    assert (code, err) == (0, ""), err
    assert ": ok" in out


@pytest.mark.parametrize("limit", LIMITS, ids=LIMIT_IDS)
def test_the_limit_validates_and_one_past_it_is_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, limit: Limit
) -> None:
    extra = dict(limit.extra)
    code, _, err = validate(capsys, tmp_path, scenario(**extra, **{limit.name: limit.at}))
    assert (code, err) == (0, ""), err

    past = {**extra, limit.name: limit.past}
    code, out, err = validate(capsys, tmp_path, scenario(**past))
    assert code == 2
    assert "Traceback" not in out + err
    line, column = position(limit.name, **past)
    # one problem, located at the value (no second message about the same value)
    assert err.strip() == (
        f"FILE:{line}:{column}: {FIELDS[limit.name]}: {limit.message}, not {limit.past!r}"
    )


@pytest.mark.parametrize(
    ("written", "shown"),
    [
        (".nan", ".nan"),
        (".NaN", ".nan"),
        (".inf", ".inf"),
        ("+.inf", ".inf"),
        (".Inf", ".inf"),
        ("-.inf", "-.inf"),
        ("-.INF", "-.inf"),
        ("1.0e+400", ".inf"),  # overflows to infinity when read
    ],
)
@pytest.mark.parametrize("name", ["x", "y"])
def test_non_finite_coordinates_are_refused(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str, written: str, shown: str
) -> None:
    code, out, err = validate(capsys, tmp_path, scenario(**{name: written}))
    assert code == 2
    assert "Traceback" not in out + err
    line, column = position(name, **{name: written})
    assert (
        err.strip() == f"FILE:{line}:{column}: {FIELDS[name]}: must be a finite number, not {shown}"
    )


def test_an_integer_coordinate_too_big_for_a_float(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    big = 10**400  # no float holds it: refused by range, not as "not a number"
    code, _, err = validate(capsys, tmp_path, scenario(x=big))
    assert code == 2
    line, column = position("x", x=big)
    assert (
        err.strip()
        == f"FILE:{line}:{column}: graph.nodes.a[0]: must be <= {MAX_COORDINATE}, not {big}"
    )


def test_every_bad_coordinate_of_a_file_is_reported(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    text = scenario().replace("b: [1, 0]", "b: [.nan, -.inf], c: [1.0e+10, 0]")
    code, _, err = validate(capsys, tmp_path, text)
    assert code == 2
    assert re.findall(r"^FILE:5:\d+: (\S+): (.*)$", err, re.M) == [
        ("graph.nodes.b[0]", "must be a finite number, not .nan"),
        ("graph.nodes.b[1]", "must be a finite number, not -.inf"),
        ("graph.nodes.c[0]", f"must be <= {MAX_COORDINATE}, not 10000000000.0"),
    ]


# -- the joint rule: energy levels × steps ------------------------------------------------------
JOINT = """\
format: syncguard/1
name: joint
horizon: {horizon}
graph:
  nodes: {{a: [0, 0], b: [1, 0]}}
  edges: [[a, b]]
agents:
  U: {{kind: uav, start: a, energy: {{capacity: {u}}}}}
  V: {{kind: uav, start: b, energy: {{capacity: {v}}}}}
  W: {{kind: ugv, start: b}}
"""


def test_energy_levels_times_steps_at_the_limit(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    horizon = MAX_HORIZON - 1  # horizon + 1 = 10 000 steps
    u = MAX_ENERGY_STEPS // (horizon + 1) - 1
    text = JOINT.format(horizon=horizon, u=u, v=1)
    assert (u + 1) * (horizon + 1) == MAX_ENERGY_STEPS
    code, _, err = validate(capsys, tmp_path, text)
    assert (code, err) == (0, ""), err
    # at the limit a scenario is a mission, and its numbers are what the file says
    mission = parse_scenario(text, "joint.yaml").mission
    assert [a.energy.capacity for a in mission.agents if a.energy] == [u, 1]


def test_energy_levels_times_steps_past_the_limit_one_agent(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    horizon = MAX_HORIZON - 1
    u = MAX_ENERGY_STEPS // (horizon + 1) + 1
    code, out, err = validate(capsys, tmp_path, JOINT.format(horizon=horizon, u=u, v=0))
    assert code == 2
    assert "Traceback" not in out + err
    total = u * (horizon + 1)
    assert err.strip() == (
        f"FILE:8:47: agents.U.energy.capacity: capacity {u} × (horizon {horizon} + 1) = {total} "
        f"energy levels to plan over, more than the limit of {MAX_ENERGY_STEPS} "
        "(lower the capacity or the horizon)"
    )


def test_energy_levels_times_steps_past_the_limit_summed_over_agents(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    horizon = MAX_HORIZON - 1
    u = MAX_ENERGY_STEPS // (horizon + 1)  # at the limit alone
    code, _, err = validate(capsys, tmp_path, JOINT.format(horizon=horizon, u=u, v=1))
    assert code == 2
    own = horizon + 1
    assert err.strip() == (
        f"FILE:9:47: agents.V.energy.capacity: capacity 1 × (horizon {horizon} + 1) = {own} "
        f"energy levels to plan over, {u * own + own} with the agents before it, more than the "
        f"limit of {MAX_ENERGY_STEPS} (lower the capacity or the horizon)"
    )


def test_a_capacity_past_its_own_limit_gets_one_message(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    huge = 10**30
    code, _, err = validate(capsys, tmp_path, JOINT.format(horizon=MAX_HORIZON, u=huge, v=1))
    assert code == 2
    assert (
        err.strip() == f"FILE:8:47: agents.U.energy.capacity: must be <= {MAX_ENERGY}, not {huge}"
    )


# -- grids ----------------------------------------------------------------------------------------
GRID = """\
format: syncguard/1
name: grid
horizon: 1
graph: {{grid: {{width: {width}, height: {height}}}}}
agents: {{A: {{kind: a, start: '0,0'}}}}
"""


def test_a_grid_side_past_the_node_limit(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, _, err = validate(capsys, tmp_path, GRID.format(width=MAX_GRID_NODES + 1, height=1))
    assert code == 2
    assert err.strip() == (
        f"FILE:4:23: graph.grid.width: must be <= {MAX_GRID_NODES}, not {MAX_GRID_NODES + 1}"
    )
    code, _, err = validate(capsys, tmp_path, GRID.format(width=1, height=10**40))
    assert code == 2
    assert err.strip() == f"FILE:4:34: graph.grid.height: must be <= {MAX_GRID_NODES}, not {10**40}"


def test_a_grid_at_the_node_limit(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = validate(capsys, tmp_path, GRID.format(width=500, height=500))
    assert (code, err) == (0, ""), err
    code, _, err = validate(capsys, tmp_path, GRID.format(width=501, height=500))
    assert code == 2
    assert err.strip() == (
        f"FILE:4:15: graph.grid: a 501x500 grid is too large (at most {MAX_GRID_NODES} nodes)"
    )


# -- steps are bounded by the horizon ------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("update_step", "step {v} is outside 1..2"),
        ("event_step", "step {v} is outside 1..2"),
        ("last", "step {v} is outside 1..2"),
        ("from", "from {v} is outside 0..2"),
    ],
)
def test_huge_steps_are_refused_by_the_horizon_rule(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str, message: str
) -> None:
    huge = 10**30
    code, out, err = validate(capsys, tmp_path, scenario(**{name: huge}))
    assert code == 2
    assert "Traceback" not in out + err
    line, column = position(name, **{name: huge})
    assert f"FILE:{line}:{column}: {FIELDS[name]}: {message.format(v=huge)}" in err


# -- the JSON Schema and the descriptions say the same ------------------------------------------
def test_the_json_schema_has_the_limits() -> None:
    defs = scenario_json_schema()["$defs"]
    energy = defs["EnergySpec"]["properties"]
    for key in ("capacity", "move_cost", "wait_cost"):
        assert energy[key]["maximum"] == MAX_ENERGY, key
        assert str(MAX_ENERGY) in energy[key]["description"], key
    assert str(MAX_ENERGY_STEPS) in energy["capacity"]["description"]
    assert defs["RechargeSpec"]["properties"]["rate"]["maximum"] == MAX_ENERGY
    envelope = defs["EnvelopeSpec"]["properties"]
    assert envelope["radius"]["maximum"] == MAX_RADIUS
    assert envelope["energy_loss"]["maximum"] == MAX_ENERGY
    assert envelope["max_events"]["maximum"] == MAX_EVENTS
    assert defs["EventSpec"]["properties"]["energy_loss"]["maximum"] == MAX_ENERGY
    planner = defs["PlannerSpec"]["properties"]
    assert planner["seed"]["maximum"] == MAX_SEED
    assert planner["replan_every"]["maximum"] == MAX_REPLAN_EVERY
    grid = defs["GridSpec"]["properties"]
    assert grid["width"]["maximum"] == grid["height"]["maximum"] == MAX_GRID_NODES
    nodes = defs["GraphSpec"]["properties"]["nodes"]["anyOf"][0]
    (coordinates,) = nodes["patternProperties"].values()
    assert coordinates["items"] == {
        "type": "number",
        "minimum": -MAX_COORDINATE,
        "maximum": MAX_COORDINATE,
    }
    assert "finite" in defs["GraphSpec"]["properties"]["nodes"]["description"]


def test_the_bundled_scenarios_are_far_from_the_limits() -> None:
    sources = [
        *(ROOT / "case_studies").glob("*/scenario*.yaml"),
        *(ROOT / "tests" / "data" / "examples").glob("*.yaml"),
        *(ROOT / "tests" / "data" / "verifier").glob("*.yaml"),
        ROOT / "docs" / "examples" / "first_mission.yaml",
    ]
    assert len(sources) >= 7
    for path in sources:
        mission = parse_scenario(path.read_text(encoding="utf-8"), str(path)).mission
        levels = sum(a.energy.capacity for a in mission.agents if a.energy) * (mission.horizon + 1)
        assert levels * 10 <= MAX_ENERGY_STEPS, path


# -- property: any number gives exit 0 or a located exit 2, never an exception ------------------
RANGES: dict[str, tuple[float, float]] = {
    "horizon": (1, MAX_HORIZON),
    "x": (-MAX_COORDINATE, MAX_COORDINATE),
    "y": (-MAX_COORDINATE, MAX_COORDINATE),
    "capacity": (0, MAX_ENERGY),
    "initial": (0, MAX_ENERGY),
    "move_cost": (0, MAX_ENERGY),
    "wait_cost": (0, MAX_ENERGY),
    "rate": (0, MAX_ENERGY),
    "update_step": (1, MAX_HORIZON),
    "replan_every": (1, MAX_REPLAN_EVERY),
    "seed": (0, MAX_SEED),
    "first": (1, MAX_HORIZON),
    "last": (1, MAX_HORIZON),
    "radius": (0, MAX_RADIUS),
    "energy_loss": (0, MAX_ENERGY),
    "max_events": (0, MAX_EVENTS),
    "event_step": (1, MAX_HORIZON),
    "event_loss": (0, MAX_ENERGY),
    "max_steps": (1, MAX_RECOVERY_STEPS),
    "from": (0, MAX_HORIZON),
}
assert set(RANGES) == set(DEFAULTS) == set(FIELDS)

NUMBERS = st.one_of(
    st.integers(-3, 12),
    st.integers(-(10**12), 10**12),
    st.integers(-(10**40), 10**40),
    st.sampled_from(
        [
            MAX_ENERGY,
            MAX_ENERGY + 1,
            MAX_HORIZON,
            MAX_HORIZON + 1,
            MAX_SEED + 1,
            MAX_COORDINATE + 1,
            2**63,
            -(2**63) - 1,
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
)


def in_range(name: str, value: object) -> bool:
    """Whether ``value`` is a number ``name`` accepts on its own (integers are strict)."""
    low, high = RANGES[name]
    if isinstance(value, float) and name in ("x", "y"):
        return math.isfinite(value) and low <= value <= high
    return isinstance(value, int) and low <= value <= high


@settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(values=st.dictionaries(st.sampled_from(sorted(DEFAULTS)), NUMBERS, min_size=1, max_size=3))
def test_random_numbers_validate_or_are_located(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, values: dict[str, object]
) -> None:
    code, out, err = validate(capsys, tmp_path, scenario(**values), "random.yaml")
    assert code in (0, 2), out + err
    assert "Traceback" not in out + err and "internal error" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert lines
        for line in lines:
            assert re.match(r"^FILE:\d+:\d+: \S+: \S", line), line
    outside = [name for name, value in values.items() if not in_range(name, value)]
    if code == 0:
        assert not outside, (outside, values)
    if len(outside) == 1:  # (two bad numbers may hide each other: a bad horizon, no step checks)
        name = outside[0]
        line, column = position(name, **values)
        assert f"FILE:{line}:{column}: {FIELDS[name]}: " in err, (name, values, err)


def test_positions_to_plan_over_are_bounded(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Nodes × (horizon + 1), summed over the agents: a big grid with a long horizon is refused
    at the agent that passes the limit, before any planning; one just under it validates."""
    from syncguard.scenario.schema import MAX_POSITION_STEPS

    def scenario(width: int, horizon: int, agents: int) -> Path:
        names = ", ".join(f'A{i}: {{kind: uav, start: "0,0"}}' for i in range(agents))
        path = tmp_path / f"g{width}-{horizon}-{agents}.yaml"
        path.write_text(
            "format: syncguard/1\nname: big\n"
            f"horizon: {horizon}\ngraph: {{grid: {{width: {width}, height: 100}}}}\n"
            f"agents: {{{names}}}\ntasks: [{{id: t, at: ['1,0']}}]\n",
            encoding="utf-8",
        )
        return path

    # 1000 nodes × 1000 steps = 1,000,000 per agent
    assert MAX_POSITION_STEPS == 2_000_000
    assert run(["validate", str(scenario(10, 999, 2))]) == 0, capsys.readouterr().err
    capsys.readouterr()
    path = scenario(10, 999, 3)
    assert run(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert (
        f"{path}:5:" in err
        and "agents.A2: 1000 nodes × (horizon 999 + 1) = 1000000 positions" in err
    )
    assert "3000000 with the agents before it, more than the limit of 2000000" in err
