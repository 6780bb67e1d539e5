"""Structure of the ``format: syncguard/1`` scenario file (docs/design.md §6) as pydantic v2 models.

These models check shape and types only (unknown keys, strict integers, ranges that need no
context). Everything that needs context — names that must exist, steps within the horizon,
disturbances within the envelope — is checked in :mod:`syncguard.scenario.loader`, with located
messages. The JSON Schema shipped with the package is generated from these models.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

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


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class GridSpec(_Strict):
    """A ``width × height`` grid; nodes are named ``"x,y"`` with 4-neighbour edges."""

    width: PosInt = Field(description="Number of columns (x = 0 .. width-1), at least 1.")
    height: PosInt = Field(description="Number of rows (y = 0 .. height-1), at least 1.")


class GraphSpec(_Strict):
    """The map. Give exactly one of ``grid`` or ``nodes`` (the latter with ``edges``)."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["grid"]}, {"required": ["nodes"]}]}
    )

    grid: GridSpec | None = Field(None, description="Grid shorthand; excludes nodes and edges.")
    nodes: dict[Name, Annotated[list[float], Field(min_length=2, max_length=2)]] | None = Field(
        None, description="Node name -> [x, y] coordinates (numbers, used for drawing)."
    )
    edges: list[Annotated[list[Name], Field(min_length=2, max_length=2)]] | None = Field(
        None, description="Undirected edges [A, B] between named nodes (only with nodes)."
    )
    regions: dict[Name, list[Name]] = Field(
        default_factory=dict, description="Region name -> list of node names."
    )


class RechargeSpec(_Strict):
    """How the agent recharges: ``rate`` quanta per wait step at a region and/or with agents."""

    rate: NonNegInt = Field(description="Energy regained per wait step at a recharge location.")
    at: Name | None = Field(None, description="Region where waiting recharges (static).")
    with_: list[Name] | None = Field(
        None,
        alias="with",
        description="Agents whose company (same node at both ends of a wait step) recharges.",
    )


class EnergySpec(_Strict):
    """Integer battery. Absent: the agent has no energy dimension."""

    capacity: NonNegInt = Field(description="Capacity C (quanta), >= 0.")
    initial: NonNegInt | None = Field(
        None, description="Start level, 0 <= initial <= capacity; default: capacity."
    )
    move_cost: NonNegInt = Field(1, description="Energy spent by a move step; default 1.")
    wait_cost: NonNegInt = Field(0, description="Energy spent by a wait step; default 0.")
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
    replan_every: PosInt = Field(1, description="Replan every this many steps; default 1.")
    seed: NonNegInt = Field(0, description="Solver random seed; default 0.")


class EnvelopeSpec(_Strict):
    """Which disturbances may happen (the universal quantifier of `verify`)."""

    agents: list[Name] = Field(description="Agents that may be disturbed.")
    steps: Annotated[list[int], Field(min_length=2, max_length=2)] = Field(
        description="[first, last]: the step window, 1 <= first <= last <= horizon."
    )
    radius: NonNegInt = Field(1, description="Graph hops from the intended node; default 1.")
    energy_loss: NonNegInt = Field(0, description="Energy lost at most per event; default 0.")
    max_events: NonNegInt = Field(1, description="Events per run at most; default 1.")


class EventSpec(_Strict):
    """One scheduled disturbance (used by `simulate`); must lie inside the envelope."""

    step: int = Field(description="Step at which the event replaces the agent's next state.")
    agent: Name = Field(description="The disturbed agent.")
    to: Name | None = Field(None, description="Node the agent ends at; default: intended node.")
    energy_loss: NonNegInt = Field(0, description="Energy lost; default 0.")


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
    max_steps: PosInt | None = Field(
        None, description="recoverability: bound n >= 1 (exclusive with until_sync)."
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
