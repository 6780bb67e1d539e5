"""Structure of the ``format: syncguard/1`` scenario file (docs/design.md §6) as pydantic v2 models.

These models check shape and types only (unknown keys, strict integers, ranges that need no
context). Everything that needs context — names that must exist, steps within the horizon,
disturbances within the envelope — is checked in :mod:`syncguard.scenario.loader`, with located
messages. The JSON Schema shipped with the package is generated from these models.
"""

from __future__ import annotations

import math
import sys
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, BeforeValidator, ConfigDict, Discriminator, Field, Tag
from pydantic_core import PydanticCustomError, PydanticKnownError

from syncguard.model.estimation import MAX_RUNS, EstimateEvent, IntervalMethod
from syncguard.model.properties import PROPERTIES, Quantifier, Status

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

MAX_WEIGHTS = 1000
"""Most ``weights`` of a random disturbance distribution (values 0..999)."""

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


def _check_number(low: float, high: float | None) -> Any:
    """A before-validator refusing a non-finite number, or an integer outside ``low..high``
    (before pydantic turns an integer too big for a float into a type error); anything that
    is not a number is left to pydantic."""
    top = sys.float_info.max if high is None else high

    def check(value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | float):
            return value
        if isinstance(value, float) and not math.isfinite(value):
            raise PydanticCustomError(
                "finite_number",
                "must be a finite number, not {shown}",
                {"shown": _yaml_float(value)},
            )
        if value > top:
            raise PydanticKnownError("less_than_equal", {"le": top})
        if value < low:
            raise PydanticKnownError("greater_than_equal", {"ge": low})
        return value

    return check


MAX_RANGE = 2 * MAX_COORDINATE
"""Largest ``within:`` distance of a range link (metres, the coordinates' unit): no two nodes
of an accepted graph are farther apart (at most 2·10^9·√2; beyond 2·10^9 a range is a
mistake rather than a link)."""

_SYNC_KEYS = ("at", "with", "within", "within_hops", "of", "relay", "ground", "max_relays")

MAX_RELAYS = 10_000
"""Largest ``max_relays`` of a relay clause: a chain never needs more relays than there are
agents, so any larger bound would mean the same as no bound."""


def _given(key: str) -> dict[str, Any]:
    """A JSON Schema: ``key`` is present and not null (a null key counts as absent)."""
    return {"required": [key], "properties": {key: {"not": {"type": "null"}}}}


def _only(*keys: str, optional: tuple[str, ...] = (), among: tuple[str, ...] = _SYNC_KEYS) -> Any:
    """A JSON Schema branch of a clause: these keys are given, the ``optional`` ones may be,
    and the other keys of ``among`` are not."""
    others = [_given(k) for k in among if k not in keys and k not in optional]
    return {"allOf": [_given(k) for k in keys], "not": {"anyOf": others}}


Metres = Annotated[float, Field(ge=0, le=MAX_RANGE), BeforeValidator(_check_number(0, MAX_RANGE))]
Hops = Annotated[int, Field(ge=0, le=MAX_RADIUS)]


class RelaySpec(_Strict):
    """The range of every link of a relay chain: exactly one of ``within`` (metres) and
    ``within_hops`` (hops)."""

    model_config = ConfigDict(
        json_schema_extra={
            "oneOf": [
                _only("within", among=("within", "within_hops")),
                _only("within_hops", among=("within", "within_hops")),
            ]
        }
    )

    within: Metres | None = Field(
        None,
        description="Two agents are linked when the Euclidean distance between their node "
        f"coordinates is at most this (metres, the coordinates' unit), 0..{MAX_RANGE}.",
    )
    within_hops: Hops | None = Field(
        None,
        description="Two agents are linked when the shortest path between their nodes (on the "
        f"whole graph) has at most this many edges, 0..{MAX_RADIUS}.",
    )


class SyncClauseSpec(_Strict):
    """One disjunct of a sync rule: exactly one of ``at`` (a region), ``with`` (an agent), a
    range link ``within`` (metres) / ``within_hops`` (hops) with ``of`` (an agent), or a relay
    ``relay`` (with optional ``ground`` and ``max_relays``)."""

    model_config = ConfigDict(
        json_schema_extra={
            "oneOf": [
                _only("at"),
                _only("with"),
                _only("within", "of"),
                _only("within_hops", "of"),
                _only("relay", optional=("ground", "max_relays")),
            ]
        }
    )

    at: Name | None = Field(None, description="In sync when the agent's node is in this region.")
    with_: Name | None = Field(
        None, alias="with", description="In sync when the agent shares a node with this agent."
    )
    within: Metres | None = Field(
        None,
        description="Range link: in sync when the Euclidean distance between the two agents' "
        f"node coordinates is at most this (metres, the coordinates' unit), 0..{MAX_RANGE}; "
        "needs of.",
    )
    within_hops: Hops | None = Field(
        None,
        description="Range link: in sync when the shortest path between the two agents' nodes "
        f"(on the whole graph) has at most this many edges, 0..{MAX_RADIUS}; needs of.",
    )
    of: Name | None = Field(
        None, description="The other agent of a range link (within or within_hops)."
    )
    relay: RelaySpec | None = Field(
        None,
        description="Relay: in sync when a chain of agents, each link within this range, joins "
        "the agent to a grounded agent (always in sync, or within range of ground).",
    )
    ground: Name | None = Field(
        None,
        description="Relay only: an agent within range of a node of this region is grounded.",
    )
    max_relays: Annotated[int, Field(ge=0, le=MAX_RELAYS)] | None = Field(
        None,
        description=f"Relay only: at most this many agents between the agent and a grounded "
        f"agent, 0..{MAX_RELAYS}; default: any number.",
    )


class TaskSpec(_Strict):
    """A task site: visited once by an agent on one of its nodes (count k: k agents, one step)."""

    id: Name = Field(description="Unique site id (across tasks and task_updates).")
    at: Annotated[list[Name], Field(min_length=1)] = Field(description="Node names of the site.")
    kinds: Annotated[list[Name], Field(min_length=1)] | None = Field(
        None, description="Only agents of these kinds satisfy it; default: any agent."
    )
    count: PosInt = Field(
        1,
        description=(
            "A collaborative site: satisfied at a step when at least this many distinct agents "
            "(of its kinds, if given) are on its nodes at that step; at most the number of "
            "such agents; default 1."
        ),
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


Probability = Annotated[float, Field(ge=0, le=1), BeforeValidator(_check_number(0, 1))]
Weight = Annotated[float, Field(ge=0), BeforeValidator(_check_number(0, None))]


def _whole_number_form(most: int) -> Any:
    """A before-validator for a distribution field: a whole number ``N`` (the fixed form) is
    checked against ``0..most`` and read as ``{uniform: [N, N]}``, the same distribution; a
    mapping goes to the model; anything else is refused with the three forms named."""

    def check(value: Any) -> Any:
        if isinstance(value, dict):
            return value
        if isinstance(value, int) and not isinstance(value, bool):
            if value > most:
                raise PydanticKnownError("less_than_equal", {"le": most})
            if value < 0:
                raise PydanticKnownError("greater_than_equal", {"ge": 0})
            return {"uniform": [value, value]}
        raise PydanticCustomError(
            "distribution_type",
            "must be a whole number N, {uniform: [lo, hi]} or {weights: [w0, w1, ...]}, "
            "not {shown}",
            {"shown": _shown(value)},
        )

    return check


def _shown(value: Any) -> str:
    """A value as :func:`syncguard.scenario.errors.describe` words it (which imports this
    module, so cannot be imported here)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, float):
        return f"a number ({_yaml_float(value) if not math.isfinite(value) else value})"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"a string ({shown!r})"
    if isinstance(value, list):
        return "a list"
    return type(value).__name__  # pragma: no cover


def _with_whole_number(most: int) -> Any:
    """The JSON Schema of a distribution field: the whole-number form, or the mapping."""

    def extra(schema: dict[str, Any]) -> None:
        ref = schema.pop("$ref")
        schema["anyOf"] = [{"type": "integer", "minimum": 0, "maximum": most}, {"$ref": ref}]

    return extra


class RadiusDistributionSpec(_Strict):
    """A distribution of radii (hops) in mapping form: exactly one of ``uniform`` or
    ``weights``. (The third form, a whole number, is written without a mapping.)"""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["uniform"]}, {"required": ["weights"]}]}
    )

    uniform: (
        Annotated[
            list[Annotated[int, Field(ge=0, le=MAX_RADIUS)]], Field(min_length=2, max_length=2)
        ]
        | None
    ) = Field(
        None,
        description=f"[lo, hi]: each of lo..hi equally likely; 0 <= lo <= hi <= {MAX_RADIUS}.",
    )
    weights: Annotated[list[Weight], Field(min_length=1, max_length=MAX_WEIGHTS)] | None = Field(
        None,
        description="[w0, w1, ...]: value i with probability w_i / sum; finite weights >= 0 "
        f"with a positive sum, at most {MAX_WEIGHTS}.",
    )


class LossDistributionSpec(_Strict):
    """A distribution of energy losses (quanta) in mapping form: exactly one of ``uniform`` or
    ``weights``. (The third form, a whole number, is written without a mapping.)"""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": ["uniform"]}, {"required": ["weights"]}]}
    )

    uniform: Annotated[list[EnergyAmount], Field(min_length=2, max_length=2)] | None = Field(
        None,
        description=f"[lo, hi]: each of lo..hi equally likely; 0 <= lo <= hi <= {MAX_ENERGY}.",
    )
    weights: Annotated[list[Weight], Field(min_length=1, max_length=MAX_WEIGHTS)] | None = Field(
        None,
        description="[w0, w1, ...]: value i with probability w_i / sum; finite weights >= 0 "
        f"with a positive sum, at most {MAX_WEIGHTS}.",
    )


RadiusDistribution = Annotated[
    RadiusDistributionSpec, BeforeValidator(_whole_number_form(MAX_RADIUS))
]
LossDistribution = Annotated[LossDistributionSpec, BeforeValidator(_whole_number_form(MAX_ENERGY))]


class RandomKindSpec(_Strict):
    """Random disturbances of every agent of one kind (the key in ``disturbances.random``)."""

    probability: Probability = Field(
        description="Chance of an event per agent and step, a finite number in [0, 1]."
    )
    steps: Annotated[list[int], Field(min_length=2, max_length=2)] | None = Field(
        None,
        description="[first, last]: the step window, 1 <= first <= last <= horizon; "
        "default [1, horizon].",
    )
    radius: RadiusDistribution = Field(
        1,  # the whole-number form, validated (validate_default)
        validate_default=True,
        description=f"Hops from the intended node: N (0..{MAX_RADIUS}), {{uniform: [lo, hi]}} "
        "or {weights: [w0, w1, ...]}; default 1.",
        json_schema_extra=_with_whole_number(MAX_RADIUS),
    )
    energy_loss: LossDistribution = Field(
        0,  # the whole-number form, validated (validate_default)
        validate_default=True,
        description=f"Energy lost (quanta): N (0..{MAX_ENERGY}), {{uniform: [lo, hi]}} or "
        "{weights: [w0, w1, ...]}; default 0.",
        json_schema_extra=_with_whole_number(MAX_ENERGY),
    )


class DisturbancesSpec(_Strict):
    """The disturbance envelope, an optional concrete schedule inside it, and an optional
    random disturbance model."""

    envelope: EnvelopeSpec | None = Field(None, description="Absent: no disturbances.")
    schedule: list[EventSpec] = Field(
        default_factory=list, description="Concrete events; requires an envelope."
    )
    random: Annotated[dict[Name, RandomKindSpec], Field(min_length=1)] | None = Field(
        None,
        description="Agent kind -> random disturbances of its agents, for statistical "
        "estimation (not `verify`); needs no envelope and is not bounded by it.",
    )


OpenUnit = Annotated[float, Field(gt=0, lt=1), BeforeValidator(_check_number(0, 1))]


CheckProperty = Literal[
    "plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability", "estimate"
]
"""A ``check:`` entry's property: a :data:`~syncguard.model.properties.PropertyName` or
``estimate``, as one literal (a union of two would give two errors for one unknown name)."""
assert get_args(CheckProperty) == (*PROPERTIES, "estimate"), "CheckProperty lags PropertyName"


class ThresholdSpec(_Strict):
    """What an estimate entry expects: ``{at_least: p}`` or ``{at_most: p}`` (one of them)."""

    at_least: OpenUnit | None = Field(None, description="Expect P(event) >= p (SPRT).")
    at_most: OpenUnit | None = Field(None, description="Expect P(event) <= p (SPRT).")


EXPECT_TAGS = ("verdict", "threshold")
"""The tags of :data:`Expect`'s two forms; pydantic puts the one it tried into an error's
location, and :func:`syncguard.scenario.errors.pydantic_problems` takes it out again."""

Expect = Annotated[
    Annotated[Status, Tag("verdict")] | Annotated[ThresholdSpec, Tag("threshold")],
    # a mapping is a threshold, anything else a verdict: one form's errors, never both
    Discriminator(lambda v: "threshold" if isinstance(v, dict | ThresholdSpec) else "verdict"),
]


class CheckEntrySpec(_Strict):
    """A property to verify (``syncguard verify``), or a probability to estimate under the
    random disturbance model (``property: estimate``, ``syncguard estimate``), and optionally
    what CI expects."""

    property: CheckProperty = Field(
        description="Which property of docs/design.md §5, or estimate (docs/estimate.md)."
    )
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
    expect: Expect | None = Field(
        None,
        description="Expected verdict (exit 1 if it differs); for estimate, {at_least: p} or "
        "{at_most: p}, decided by the SPRT.",
    )
    of: EstimateEvent | None = Field(
        None,
        description="estimate: the event (task, sync, satisfaction, recoverable, conditions); "
        "default task.",
    )
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS)] | None = Field(
        None,
        description="estimate: runs (fixed), or the most runs of a sequential rule; "
        f"1..{MAX_RUNS}.",
    )
    width: OpenUnit | None = Field(
        None, description="estimate: stop when the interval is at most this wide."
    )
    confidence: OpenUnit | None = Field(
        None, description="estimate: the interval's confidence, 0 < c < 1; default 0.95."
    )
    interval: IntervalMethod | None = Field(
        None, description="estimate: clopper-pearson (default) or wilson."
    )
    indifference: OpenUnit | None = Field(
        None, description="estimate: the SPRT's indifference half-width; default 0.05."
    )
    alpha: OpenUnit | None = Field(
        None, description="estimate: the SPRT's bound on deciding below wrongly; default 0.05."
    )
    beta: OpenUnit | None = Field(
        None, description="estimate: the SPRT's bound on deciding at_least wrongly; default 0.05."
    )
    seed: Annotated[int, Field(ge=0, le=MAX_SEED)] | None = Field(
        None, description=f"estimate: the base seed, 0..{MAX_SEED}; default 0."
    )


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
