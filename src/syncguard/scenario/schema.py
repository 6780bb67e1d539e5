"""Structure of the ``format: syncguard/1`` scenario file (docs/design.md §6) as pydantic v2 models.

These models check shape and types only (unknown keys, strict integers, ranges that need no
context). Everything that needs context — names that must exist, steps within the horizon,
disturbances within the envelope — is checked in :mod:`syncguard.scenario.loader`, with located
messages. The JSON Schema shipped with the package is generated from these models.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field
from pydantic_core import PydanticCustomError, PydanticKnownError

from syncguard.model.properties import PropertyName, Quantifier, Status

FORMAT = "syncguard/1"

NAME_PATTERN = "^[^\\x00-\\x1f\\x7f-\\x9f\\u202a-\\u202e\\u2066-\\u2069]+$"
"""A name holds no control character (C0, DEL, C1) and no bidirectional override: names are
printed to terminals, CI logs and pages, where such characters would act instead of show."""

Name = Annotated[str, Field(min_length=1, pattern=NAME_PATTERN)]
NonNegInt = Annotated[int, Field(ge=0)]
PosInt = Annotated[int, Field(ge=1)]

MAX_HORIZON = 10_000
"""The largest horizon a scenario may have: a plan holds H + 1 joint states and the planner
unrolls all of them, so a larger H is a mistake rather than a mission (and would keep every
command busy for hours before it could say so)."""

# -- bounds on the other numbers (docs/scenario-format.md, "Limits") ----------------------------
# Every number of the format is bounded, at validate time, so that no valid scenario can make a
# command loop or allocate without end. Each bound is far above any mission the planner can
# solve; most lose nothing at all (every larger value would mean the same as the bound).

MAX_GRID_NODES = 250_000
"""Largest grid accepted (width × height); bigger ones are almost surely typos. Each of width
and height is at most this too (the other is at least 1)."""

MAX_COORDINATE = 1_000_000_000
"""Largest magnitude of a node coordinate. Coordinates only place nodes on the map (SVG, PNG,
the HTML viewer): they must be finite (NaN and infinities break the drawing, and are not
JSON), and beyond 10^9 they are a mistake."""

MAX_ENERGY = 10_000
"""Largest energy amount in quanta: capacity, initial level, move and wait costs, recharge rate,
energy losses of disturbances. The verifier tries every loss from 0 to the envelope's
``energy_loss`` for each agent, step and node within the radius (each a run to explore), so
the loss bounds that work; capacities are bounded further by :data:`MAX_ENERGY_STEPS`."""

MAX_POSITION_STEPS = 2_000_000
"""Largest number of positions the planner unrolls before pruning: over the agents, the sum of
``(nodes the agent may enter) × (horizon + 1)``. The 25×25, 60-agent, H=40 benchmark family has
1.54 million and peaks at 2.8 GB; past this limit a planning call needs more memory than a
laptop has, built before any time limit applies."""
MAX_ENERGY_STEPS = 200_000
"""Largest number of energy levels the planner unrolls: over the agents with energy, the sum of
``capacity × (horizon + 1)``. The order encoding declares one Boolean per level and step (with
about four clauses each) at every planning call, built before the solver's time limit applies,
at about 6 KB each: at the limit, ten times the levels of the paper's road mission
(case_studies/uav_ugv_road: 18 860), one planning call takes about 1.3 GB. Checked with its
context (the horizon and every agent) in :mod:`syncguard.scenario.checks`."""

MAX_RADIUS = MAX_GRID_NODES
"""Largest disturbance radius (graph hops). No shortest path of an accepted graph is this long,
so a larger radius would mean the same."""

MAX_EVENTS = MAX_HORIZON
"""Largest ``max_events`` of the envelope. A run has at most one event per agent and step; the
verifier makes one search pass per event count up to ``max_events``, each pass costing time
and memory even when no run has that many events left."""

MAX_SEED = 2**32 - 1
"""Largest planner seed: the solver's random seed is a 32-bit unsigned integer, and a larger one
would silently wrap around (2^32 would run as seed 0)."""

MAX_REPLAN_EVERY = MAX_HORIZON + 1
"""Largest ``replan_every``: with steps 0..horizon, every value above the horizon means the same
(plan at step 0, then only when the executor must)."""

MAX_RECOVERY_STEPS = MAX_HORIZON
"""Largest recoverability bound ``max_steps``: a recovery takes fewer steps than the horizon, so
a larger bound would mean the same."""

EnergyAmount = Annotated[int, Field(ge=0, le=MAX_ENERGY)]


def _yaml_float(value: float) -> str:
    """A non-finite float as YAML writes it."""
    if math.isnan(value):
        return ".nan"
    return ".inf" if value > 0 else "-.inf"


def _check_coordinate(value: Any) -> Any:
    """Refuse a non-finite or out-of-range coordinate (before pydantic turns an integer too big
    for a float into a type error); anything that is not a number is left to pydantic."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return value
    if isinstance(value, float) and not math.isfinite(value):
        raise PydanticCustomError(
            "finite_number", "must be a finite number, not {shown}", {"shown": _yaml_float(value)}
        )
    if value > MAX_COORDINATE:
        raise PydanticKnownError("less_than_equal", {"le": MAX_COORDINATE})
    if value < -MAX_COORDINATE:
        raise PydanticKnownError("greater_than_equal", {"ge": -MAX_COORDINATE})
    return value


Coordinate = Annotated[
    float,
    Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE),  # for the JSON Schema: the check comes first
    BeforeValidator(_check_coordinate),
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class GridSpec(_Strict):
    """A ``width × height`` grid; nodes are named ``"x,y"`` with 4-neighbour edges."""

    width: PosInt = Field(
        le=MAX_GRID_NODES,
        description="Number of columns (x = 0 .. width-1), at least 1; "
        f"width × height <= {MAX_GRID_NODES}.",
    )
    height: PosInt = Field(
        le=MAX_GRID_NODES,
        description="Number of rows (y = 0 .. height-1), at least 1; "
        f"width × height <= {MAX_GRID_NODES}.",
    )


class GraphSpec(_Strict):
    """The map. Give exactly one of ``grid`` or ``nodes`` (the latter with ``edges``)."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["grid"]}, {"required": ["nodes"]}]}
    )

    grid: GridSpec | None = Field(None, description="Grid shorthand; excludes nodes and edges.")
    nodes: dict[Name, Annotated[list[Coordinate], Field(min_length=2, max_length=2)]] | None = (
        Field(
            None,
            description="Node name -> [x, y] coordinates (finite numbers, used for drawing), "
            f"each in -{MAX_COORDINATE}..{MAX_COORDINATE}.",
        )
    )
    edges: list[Annotated[list[Name], Field(min_length=2, max_length=2)]] | None = Field(
        None, description="Undirected edges [A, B] between named nodes (only with nodes)."
    )
    regions: dict[Name, list[Name]] = Field(
        default_factory=dict, description="Region name -> list of node names."
    )


class RechargeSpec(_Strict):
    """How the agent recharges: ``rate`` quanta per wait step at a region and/or with agents."""

    rate: EnergyAmount = Field(
        description=f"Energy regained per wait step at a recharge location, 0..{MAX_ENERGY}."
    )
    at: Name | None = Field(None, description="Region where waiting recharges (static).")
    with_: list[Name] | None = Field(
        None,
        alias="with",
        description="Agents whose company (same node at both ends of a wait step) recharges.",
    )


class EnergySpec(_Strict):
    """Integer battery. Absent: the agent has no energy dimension."""

    capacity: EnergyAmount = Field(
        description=f"Capacity C (quanta), 0 <= C <= {MAX_ENERGY}; over the agents with energy, "
        f"the sum of C × (horizon + 1) is at most {MAX_ENERGY_STEPS}."
    )
    initial: EnergyAmount | None = Field(
        None, description="Start level, 0 <= initial <= capacity; default: capacity."
    )
    move_cost: EnergyAmount = Field(
        1, description=f"Energy spent by a move step, 0..{MAX_ENERGY}; default 1."
    )
    wait_cost: EnergyAmount = Field(
        0, description=f"Energy spent by a wait step, 0..{MAX_ENERGY}; default 0."
    )
    recharge: RechargeSpec | None = Field(None, description="Recharge rule; default: none.")


class AgentSpec(_Strict):
    """One agent; its name is the key in ``agents``."""

    kind: Name = Field(description="Free label (uav, ugv, ...); task sites may name kinds.")
    start: Name = Field(description="Start node; must be one of the agent's nodes.")
    nodes: Name | None = Field(
        None, description="Region of nodes the agent may occupy; default: every node."
    )
    energy: EnergySpec | None = Field(None, description="Battery; absent: no energy dimension.")


class SyncClauseSpec(_Strict):
    """One disjunct of a sync rule: exactly one of ``at`` (a region) or ``with`` (an agent)."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["at"]}, {"required": ["with"]}]}
    )

    at: Name | None = Field(None, description="In sync when the agent's node is in this region.")
    with_: Name | None = Field(
        None, alias="with", description="In sync when the agent shares a node with this agent."
    )


class TaskSpec(_Strict):
    """A task site: visited once by an agent standing on one of its nodes."""

    id: Name = Field(description="Unique site id (across tasks and task_updates).")
    at: Annotated[list[Name], Field(min_length=1)] = Field(description="Node names of the site.")
    kinds: Annotated[list[Name], Field(min_length=1)] | None = Field(
        None, description="Only agents of these kinds satisfy it; default: any agent."
    )


class TaskUpdateSpec(_Strict):
    """At ``step`` (1..horizon), sites ``add`` join the assignment and ``remove`` leave it."""

    step: int = Field(description="Step 1..horizon at which the update applies.")
    add: list[TaskSpec] = Field(default_factory=list, description="Sites added at this step.")
    remove: list[Name] = Field(
        default_factory=list, description="Ids of sites (added at or before this step) removed."
    )


class PlannerSpec(_Strict):
    """Planner settings; every key optional."""

    algorithm: Literal["alg1", "alg3"] = Field(
        "alg3", description="The paper's Algorithm 1 or 3; default alg3."
    )
    objective: Literal["makespan", "energy"] = Field(
        "makespan", description="What the planner minimizes; default makespan."
    )
    replan_every: PosInt = Field(
        1,
        le=MAX_REPLAN_EVERY,
        description=f"Replan every this many steps, 1..{MAX_REPLAN_EVERY}; default 1.",
    )
    seed: NonNegInt = Field(
        0, le=MAX_SEED, description=f"Solver random seed, 0..{MAX_SEED}; default 0."
    )


class EnvelopeSpec(_Strict):
    """Which disturbances may happen (the universal quantifier of `verify`)."""

    agents: list[Name] = Field(description="Agents that may be disturbed.")
    steps: Annotated[list[int], Field(min_length=2, max_length=2)] = Field(
        description="[first, last]: the step window, 1 <= first <= last <= horizon."
    )
    radius: NonNegInt = Field(
        1,
        le=MAX_RADIUS,
        description=f"Graph hops from the intended node, 0..{MAX_RADIUS}; default 1.",
    )
    energy_loss: EnergyAmount = Field(
        0, description=f"Energy lost at most per event, 0..{MAX_ENERGY}; default 0."
    )
    max_events: NonNegInt = Field(
        1, le=MAX_EVENTS, description=f"Events per run at most, 0..{MAX_EVENTS}; default 1."
    )


class EventSpec(_Strict):
    """One scheduled disturbance (used by `simulate`); must lie inside the envelope."""

    step: int = Field(description="Step at which the event replaces the agent's next state.")
    agent: Name = Field(description="The disturbed agent.")
    to: Name | None = Field(None, description="Node the agent ends at; default: intended node.")
    energy_loss: EnergyAmount = Field(
        0,
        description=f"Energy lost, 0..{MAX_ENERGY} and at most the envelope's energy_loss; "
        "default 0.",
    )


class DisturbancesSpec(_Strict):
    """The disturbance envelope and an optional concrete schedule inside it."""

    envelope: EnvelopeSpec | None = Field(None, description="Absent: no disturbances.")
    schedule: list[EventSpec] = Field(
        default_factory=list, description="Concrete events; requires an envelope."
    )


class CheckEntrySpec(_Strict):
    """A property to verify and, optionally, the verdict CI expects."""

    property: PropertyName = Field(description="Which property of docs/design.md §5.")
    agent: Name | None = Field(
        None,
        description="The agent (required for sync and satisfaction; optional for "
        "recoverability, where it restricts the check to one agent).",
    )
    from_: NonNegInt = Field(
        0, alias="from", description="Step 0..horizon of the plan the property speaks of."
    )
    assume: Literal["none"] | None = Field(
        None, description="'none' drops the property's hypothesis."
    )
    max_steps: Annotated[int, Field(ge=1, le=MAX_RECOVERY_STEPS)] | None = Field(
        None,
        description=f"recoverability: bound 1 <= n <= {MAX_RECOVERY_STEPS} "
        "(exclusive with until_sync).",
    )
    until_sync: bool = Field(
        False, description="recoverability: bound n by the steps to the agent's next sync."
    )
    plans: Quantifier = Field(
        "own",
        description="Which plans the check speaks of: own (syncguard's canonical planner), "
        "every-optimal (every optimal plan at every planning call and every shortest recovery "
        "path), every-admissible (every plan meeting the planning problem; not available yet).",
    )
    expect: Status | None = Field(None, description="Expected verdict (exit 1 if it differs).")


class ScenarioSpec(_Strict):
    """A syncguard scenario, ``format: syncguard/1`` (docs/design.md §6)."""

    model_config = ConfigDict(title="syncguard scenario (format syncguard/1)")

    format: Literal["syncguard/1"] = Field(description="Format version; must be syncguard/1.")
    name: Name = Field(description="Scenario name.")
    horizon: int = Field(
        ge=1, le=MAX_HORIZON, description=f"Horizon 1 <= H <= {MAX_HORIZON}; steps run 0..H."
    )
    graph: GraphSpec
    agents: Annotated[dict[Name, AgentSpec], Field(min_length=1)] = Field(
        description="Agent name -> agent; the order is the order of every joint state."
    )
    sync: dict[Name, Annotated[list[SyncClauseSpec], Field(min_length=1)]] = Field(
        default_factory=dict,
        description="Agent name -> disjunction of sync clauses; agents not listed are "
        "always in sync.",
    )
    tasks: list[TaskSpec] = Field(default_factory=list, description="Sites required from step 0.")
    task_updates: list[TaskUpdateSpec] = Field(
        default_factory=list, description="Sites added or removed at later steps."
    )
    planner: PlannerSpec = Field(default_factory=PlannerSpec)  # type: ignore[arg-type]
    disturbances: DisturbancesSpec = Field(default_factory=DisturbancesSpec)  # type: ignore[arg-type]
    check: list[CheckEntrySpec] = Field(
        default_factory=list, description="What `verify` checks, and what CI expects."
    )


def scenario_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of the ``syncguard/1`` scenario format.

    Returns
    -------
    dict[str, Any]
        A JSON-serializable schema generated from the pydantic models, with descriptions.
        Name references (nodes, regions, agents) and context-dependent ranges are not
        expressible in it; ``syncguard validate`` checks those.
    """
    schema = ScenarioSpec.model_json_schema(by_alias=True, mode="validation")
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://syncguard.dev/schemas/scenario.schema.json",
        **schema,
    }
