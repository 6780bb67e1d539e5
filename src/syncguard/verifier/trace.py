"""Counterexample traces (``format: syncguard-trace/1``): building, reading, the schema.

A trace holds the scenario (path, SHA-256), the property, the verdict, tool and z3 versions,
the seed, the disturbance events, every step's record (realized states, disturbances,
recoveries, syncs, plans, eigen plans and beliefs, sites) and the violation. Replaying one by
the executor is :mod:`syncguard.verifier.replay`.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.executor import Abort, Outcome, StepRecord, step_data
from syncguard.model import AgentState, DisturbanceEvent, Mission, TraceError
from syncguard.model.mission import Algorithm, Objective
from syncguard.verifier.properties import PropertySpec
from syncguard.verifier.verdict import CheckContext, Coverage, TraceData, Violation

FORMAT = "syncguard-trace/1"


MAX_TRACE_BYTES = 256 * 1024 * 1024
"""Largest trace file read (256 MiB), checked before anything is parsed."""

MAX_SCHEMA_ERRORS = 20
"""Most schema problems reported for one file; one more line says how many were left out."""


def trace_schema() -> dict[str, Any]:
    """The JSON Schema of ``syncguard-trace/1`` shipped with the package."""
    text = resources.files("syncguard").joinpath("schemas/trace.schema.json").read_text("utf-8")
    data: dict[str, Any] = json.loads(text)
    return data


@cache
def _validator() -> jsonschema.Draft202012Validator:
    return jsonschema.Draft202012Validator(trace_schema())


def spec_data(spec: PropertySpec) -> dict[str, Any]:
    return {
        "name": spec.name,
        "agent": spec.agent,
        "from": spec.from_step,
        "assume": spec.assume,
        "max_steps": spec.max_steps,
        "until_sync": spec.until_sync,
    }


def spec_from_data(data: dict[str, Any]) -> PropertySpec:
    return PropertySpec(
        name=data["name"],
        agent=data.get("agent"),
        from_step=data.get("from", 0),
        assume=data.get("assume"),
        max_steps=data.get("max_steps"),
        until_sync=bool(data.get("until_sync", False)),
    )


def event_data(event: DisturbanceEvent) -> dict[str, Any]:
    return {
        "step": event.step,
        "agent": event.agent,
        "to": event.to,
        "energy_loss": event.energy_loss,
    }


def build_trace(
    context: CheckContext,
    mission: Mission,
    coverage: Coverage,
    violation: Violation,
    *,
    records: tuple[StepRecord, ...],
    events: tuple[DisturbanceEvent, ...],
    outcome: dict[str, Any],
) -> TraceData:
    """The counterexample trace of a ``violated`` verdict, as JSON-ready data."""
    verdict = {
        "status": "violated",
        "bound": context.bound.to_data(),
        "coverage": coverage.to_data(),
    }
    return {
        "format": FORMAT,
        "scenario": {
            "path": context.scenario,
            "sha256": context.provenance.scenario_sha256,
            "name": mission.name,
        },
        "property": spec_data(context.spec),
        "verdict": verdict,
        "tool": {"syncguard": __version__, "z3": z3_version()},
        "seed": mission.planner.seed,
        "planner": {
            "algorithm": mission.planner.algorithm,
            "objective": mission.planner.objective,
            "replan_every": mission.planner.replan_every,
        },
        "agents": list(mission.agent_names),
        "horizon": mission.horizon,
        "disturbances": [event_data(e) for e in events],
        "steps": [step_data(mission, r) for r in records],
        "outcome": outcome,
        "violation": violation.to_data(),
    }


@dataclass(frozen=True)
class TraceScenario:
    """The scenario a trace was found on: its path as recorded, SHA-256 and mission name."""

    path: str
    sha256: str
    name: str


@dataclass(frozen=True)
class TracePlanner:
    """The planner configuration a trace was found with."""

    algorithm: Algorithm
    objective: Objective
    replan_every: int


@dataclass(frozen=True)
class TracePlan:
    """An agent plan as a trace records it: ``states[j]`` is the state at step ``start + j``
    (the format allows an empty one, which :class:`~syncguard.model.AgentPlan` does not)."""

    start: int
    states: tuple[AgentState, ...]

    def at(self, step: int) -> AgentState | None:
        """The state at ``step``, or ``None`` outside the plan."""
        j = step - self.start
        return self.states[j] if 0 <= j < len(self.states) else None


@dataclass(frozen=True)
class TraceJointPlan:
    """The planner's plan as a trace records it: from ``start``, each agent's states (the
    format allows ragged or missing agents, which :class:`~syncguard.model.JointPlan` does
    not)."""

    start: int
    agents: Mapping[str, tuple[AgentState, ...]]

    def project(self, agent: str) -> TracePlan:
        """``agent``'s plan (empty when the plan has none of its states)."""
        return TracePlan(self.start, self.agents.get(agent, ()))


@dataclass(frozen=True)
class TraceDisturbance:
    """A disturbance at a step: ``agent`` meant to reach ``intended``, ended at ``actual``."""

    agent: str
    intended: AgentState
    actual: AgentState


@dataclass(frozen=True)
class TraceRecovery:
    """A recovery: ``agent`` rejoins its plan within ``n_star`` steps along ``path``."""

    agent: str
    n_star: int
    path: tuple[AgentState, ...]


@dataclass(frozen=True)
class TraceUpload:
    """An upload: ``agent`` reports ``sites`` (visited since its last sync)."""

    agent: str
    sites: tuple[str, ...]


@dataclass(frozen=True)
class TraceVisit:
    """``agent`` satisfied ``site``."""

    site: str
    agent: str


@dataclass(frozen=True)
class TraceStep:
    """One step record of a trace, decoded: realized states, syncs, disturbances, recoveries,
    uploads, site visits, the sites open and confirmed, the planner call, and the plans held
    (eigen, belief, planner) from this step on."""

    step: int
    realized: Mapping[str, AgentState]
    synced: tuple[str, ...]
    disturbances: tuple[TraceDisturbance, ...]
    recoveries: tuple[TraceRecovery, ...]
    unrecoverable: tuple[str, ...]
    lost: tuple[Abort, ...]
    uploads: tuple[TraceUpload, ...]
    satisfied: tuple[TraceVisit, ...]
    confirmed: tuple[str, ...]
    working_set: tuple[str, ...]
    planner_called: bool
    plan_found: bool
    explanation: str | None
    delivered: tuple[str, ...]
    plan: TraceJointPlan | None
    eigen: Mapping[str, TracePlan | None]
    beliefs: Mapping[str, TracePlan | None]


@dataclass(frozen=True)
class Trace:
    """A schema-checked ``syncguard-trace/1`` trace, decoded: the header fields, the step
    records and the outcome as values; ``document`` is the JSON as read, for the renderers
    that embed it and for replay's comparison of records."""

    document: Mapping[str, object]
    scenario: TraceScenario
    spec: PropertySpec
    status: str
    violation: Violation
    seed: int
    horizon: int
    planner: TracePlanner
    agents: tuple[str, ...]
    events: tuple[DisturbanceEvent, ...]
    steps: tuple[TraceStep, ...]
    outcome: Outcome


def _state(data: Any) -> AgentState:
    return AgentState(data["node"], data["energy"])


def _states(data: Any) -> tuple[AgentState, ...]:
    return tuple(_state(s) for s in data)


def _plan(data: Any) -> TracePlan | None:
    return None if data is None else TracePlan(data["start"], _states(data["states"]))


def step_from_data(data: Any) -> TraceStep:
    """One (schema-checked) step record, decoded: a trace's or a run record's."""
    planner, plan = data["planner"], data["plan"]
    return TraceStep(
        step=data["step"],
        realized={a: _state(x) for a, x in data["realized"].items()},
        synced=tuple(data["synced"]),
        disturbances=tuple(
            TraceDisturbance(d["agent"], _state(d["intended"]), _state(d["actual"]))
            for d in data["disturbances"]
        ),
        recoveries=tuple(
            TraceRecovery(r["agent"], r["n_star"], _states(r["path"])) for r in data["recoveries"]
        ),
        unrecoverable=tuple(data["unrecoverable"]),
        lost=tuple(Abort(data["step"], x["agent"], x["reason"]) for x in data["lost"]),
        uploads=tuple(TraceUpload(u["agent"], tuple(u["sites"])) for u in data["uploads"]),
        satisfied=tuple(TraceVisit(s["site"], s["agent"]) for s in data["satisfied"]),
        confirmed=tuple(data["confirmed"]),
        working_set=tuple(data["working_set"]),
        planner_called=planner["called"],
        plan_found=planner["plan_found"],
        explanation=planner["explanation"],
        delivered=tuple(planner["delivered"]),
        plan=None
        if plan is None
        else TraceJointPlan(plan["start"], {a: _states(s) for a, s in plan["agents"].items()}),
        eigen={a: _plan(p) for a, p in data["eigen"].items()},
        beliefs={a: _plan(p) for a, p in data["beliefs"].items()},
    )


def _outcome(data: Any) -> Outcome:
    # ``aborted`` in the file is derived from ``aborts`` (Outcome.aborted); replay checks it
    return Outcome(
        data["task_time"],
        tuple(Abort(a["step"], a["agent"], a["reason"]) for a in data["aborts"]),
    )


def _json_path(parts: Any) -> str:
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def read_json(path: str) -> Any:
    """Read a JSON file (a regular file of at most :data:`MAX_TRACE_BYTES`, UTF-8, an optional
    byte-order mark ignored).

    Raises
    ------
    syncguard.model.TraceError
        The file cannot be read, is too large or is not JSON (located by line and column).
    """
    try:
        info = os.stat(path)
        if stat.S_ISDIR(info.st_mode):
            raise TraceError([f"{path}: is a directory, not a file"])
        if not stat.S_ISREG(info.st_mode):
            raise TraceError([f"{path}: not a regular file"])
        if info.st_size > MAX_TRACE_BYTES:
            limit = f"the limit of {MAX_TRACE_BYTES // (1024 * 1024)} MiB"
            raise TraceError([f"{path}: file is {info.st_size} bytes, larger than {limit}"])
        with open(path, "rb") as handle:
            raw = handle.read(MAX_TRACE_BYTES + 1)
    except FileNotFoundError:
        raise TraceError([f"{path}: no such file"]) from None
    except IsADirectoryError:  # pragma: no cover - checked above
        raise TraceError([f"{path}: is a directory, not a file"]) from None
    except OSError as exc:
        raise TraceError([f"{path}: cannot read: {exc.strerror or exc}"]) from None
    if len(raw) > MAX_TRACE_BYTES:  # pragma: no cover - the file grew while read
        raise TraceError([f"{path}: file is larger than {MAX_TRACE_BYTES // (1024 * 1024)} MiB"])
    try:
        text = raw.decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
    except UnicodeDecodeError as exc:
        raise TraceError([f"{path}: not UTF-8 text (invalid byte at offset {exc.start})"]) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise TraceError([f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}"]) from None


def check_schema(path: str, data: Any, schema: dict[str, Any] | None = None) -> None:
    """Check ``data`` against ``schema`` (default: the trace schema).

    Raises
    ------
    syncguard.model.TraceError
        With every (up to :data:`MAX_SCHEMA_ERRORS`) problem, located by its JSON path.
    """
    validator = _validator() if schema is None else jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(data), key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        messages = [
            f"{path}: {_json_path(e.absolute_path)}: {e.message}"
            for e in errors[:MAX_SCHEMA_ERRORS]
        ]
        if len(errors) > MAX_SCHEMA_ERRORS:
            messages.append(f"{path}: ... and {len(errors) - MAX_SCHEMA_ERRORS} more")
        raise TraceError(messages)


def check_steps(steps: Any, path: str = "steps") -> None:
    """Check ``steps`` against the trace schema's step records (a trace's or run record's).

    Raises
    ------
    syncguard.model.TraceError
        Every (up to :data:`MAX_SCHEMA_ERRORS`) problem, located by its JSON path.
    """
    schema = trace_schema()
    check_schema(
        path,
        steps,
        {
            "$schema": schema["$schema"],
            "type": "array",
            "items": {"$ref": "#/$defs/step"},
            "$defs": schema["$defs"],
        },
    )


def parse_trace(data: Any, path: str = "<trace>") -> Trace:
    """Check ``data`` (a parsed JSON document) against the trace schema and type it.

    Raises
    ------
    syncguard.model.TraceError
        Another format, or every schema problem located by its JSON path.
    """
    if isinstance(data, dict) and data.get("format") not in (None, FORMAT):
        raise TraceError([f"{path}: format: {data.get('format')!r} is not {FORMAT}"])
    check_schema(path, data)
    assert isinstance(data, dict)  # the schema says object
    sc, planner, v = data["scenario"], data["planner"], data["violation"]
    return Trace(
        document=data,
        scenario=TraceScenario(sc["path"], sc["sha256"], sc["name"]),
        spec=spec_from_data(data["property"]),
        status=data["verdict"]["status"],
        violation=Violation(v["step"], v["agent"], v["what"]),
        seed=data["seed"],
        horizon=data["horizon"],
        planner=TracePlanner(planner["algorithm"], planner["objective"], planner["replan_every"]),
        agents=tuple(data["agents"]),
        events=tuple(
            DisturbanceEvent(e["step"], e["agent"], e.get("to"), e.get("energy_loss", 0))
            for e in data["disturbances"]
        ),
        steps=tuple(step_from_data(r) for r in data["steps"]),
        outcome=_outcome(data["outcome"]),
    )


def load_trace(path: str | Path) -> Trace:
    """Read, parse and schema-check a trace file: the one reader of ``syncguard-trace/1``.

    Raises
    ------
    syncguard.model.TraceError
        As :func:`read_json` and :func:`parse_trace`, every message located.
    """
    name = os.fspath(path)
    return parse_trace(read_json(name), name)


__all__ = [
    "FORMAT",
    "MAX_TRACE_BYTES",
    "Trace",
    "TraceDisturbance",
    "TraceJointPlan",
    "TracePlan",
    "TracePlanner",
    "TraceRecovery",
    "TraceScenario",
    "TraceStep",
    "TraceUpload",
    "TraceVisit",
    "build_trace",
    "check_schema",
    "check_steps",
    "event_data",
    "load_trace",
    "parse_trace",
    "read_json",
    "spec_data",
    "spec_from_data",
    "step_from_data",
    "trace_schema",
]
