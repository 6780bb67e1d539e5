"""Counterexample traces (``format: syncguard-trace/1``): building, reading, the schema.

A trace holds the scenario (path, SHA-256), the property, the verdict, tool and z3 versions,
the seed, the disturbance events, every step's record (realized states, disturbances,
recoveries, syncs, plans, eigen plans and beliefs, sites) and the violation. Replaying one by
the executor is :mod:`syncguard.verifier.replay`.
"""

from __future__ import annotations

import json
import os
import re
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
from syncguard.executor.records import AppliedDisturbance, Upload
from syncguard.executor.serialize import outcome_data
from syncguard.model import (
    AgentPlan,
    AgentState,
    DisturbanceEvent,
    JointPlan,
    Mission,
    ModelError,
    Recovery,
    TraceError,
)
from syncguard.model.mission import Algorithm, Objective
from syncguard.model.properties import PropertySpec, Status
from syncguard.verifier.coverage import Bound, Coverage, JsonValue, Violation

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


def spec_data(spec: PropertySpec) -> dict[str, JsonValue]:
    return {
        "name": spec.name,
        "agent": spec.agent,
        "from": spec.from_step,
        "assume": spec.assume,
        "max_steps": spec.max_steps,
        "until_sync": spec.until_sync,
        "plans": spec.plans,
    }


def spec_from_data(data: Any) -> PropertySpec:
    return PropertySpec(
        name=data["name"],
        agent=data.get("agent"),
        from_step=data.get("from", 0),
        assume=data.get("assume"),
        max_steps=data.get("max_steps"),
        until_sync=bool(data.get("until_sync", False)),
        plans=data.get("plans", "own"),
    )


def event_data(event: DisturbanceEvent) -> dict[str, JsonValue]:
    return {
        "step": event.step,
        "agent": event.agent,
        "to": event.to,
        "energy_loss": event.energy_loss,
    }


@dataclass(frozen=True)
class TraceScenario:
    """The scenario a trace was found on: its path as recorded, SHA-256 and mission name."""

    path: str
    sha256: str
    name: str


@dataclass(frozen=True)
class TraceTool:
    """The versions of syncguard and z3 that wrote a trace."""

    syncguard: str
    z3: str


@dataclass(frozen=True)
class TracePlanner:
    """The planner configuration a trace was found with."""

    algorithm: Algorithm
    objective: Objective
    replan_every: int


@dataclass(frozen=True)
class Trace:
    """A counterexample trace (``syncguard-trace/1``) as values: the header, every step's
    :class:`~syncguard.executor.StepRecord` (agents in :attr:`agents` order), the outcome and
    the violation. :meth:`to_data` is the file's JSON, key order included; :func:`parse_trace`
    is its inverse."""

    scenario: TraceScenario
    spec: PropertySpec
    status: Status
    bound: Bound
    coverage: Coverage
    tool: TraceTool
    seed: int
    planner: TracePlanner
    agents: tuple[str, ...]
    horizon: int
    events: tuple[DisturbanceEvent, ...]
    records: tuple[StepRecord, ...]
    outcome: Outcome
    violation: Violation

    def to_data(self) -> dict[str, JsonValue]:
        """The trace as JSON-ready data, in the file's key order."""
        sc, planner = self.scenario, self.planner
        return {
            "format": FORMAT,
            "scenario": {"path": sc.path, "sha256": sc.sha256, "name": sc.name},
            "property": spec_data(self.spec),
            "verdict": {
                "status": self.status,
                "bound": self.bound.to_data(),
                "coverage": self.coverage.to_data(),
            },
            "tool": {"syncguard": self.tool.syncguard, "z3": self.tool.z3},
            "seed": self.seed,
            "planner": {
                "algorithm": planner.algorithm,
                "objective": planner.objective,
                "replan_every": planner.replan_every,
            },
            "agents": list(self.agents),
            "horizon": self.horizon,
            "disturbances": [event_data(e) for e in self.events],
            "steps": [step_data(self.agents, r) for r in self.records],
            "outcome": outcome_data(self.outcome),
            "violation": self.violation.to_data(),
        }


def build_trace(
    mission: Mission,
    scenario: TraceScenario,
    spec: PropertySpec,
    bound: Bound,
    coverage: Coverage,
    violation: Violation,
    *,
    records: tuple[StepRecord, ...],
    events: tuple[DisturbanceEvent, ...],
    outcome: Outcome,
) -> Trace:
    """The counterexample trace of a ``violated`` verdict: the run's records on ``mission``
    (planned by the property's planner), with the tool versions of this process."""
    return Trace(
        scenario=scenario,
        spec=spec,
        status="violated",
        bound=bound,
        coverage=coverage,
        tool=TraceTool(__version__, z3_version()),
        seed=mission.planner.seed,
        planner=TracePlanner(
            mission.planner.algorithm, mission.planner.objective, mission.planner.replan_every
        ),
        agents=mission.agent_names,
        horizon=mission.horizon,
        events=events,
        records=records,
        outcome=outcome,
        violation=violation,
    )


class _Decoder:
    """Decodes the (schema-checked) step records of one trace or run record into
    :class:`~syncguard.executor.StepRecord` values, agents in ``agents`` order. What the
    schema cannot say (every agent present, plans of at least one state, a joint plan's agents
    covering the same steps) is a :class:`~syncguard.model.TraceError` located by JSON path."""

    def __init__(self, path: str, agents: tuple[str, ...]) -> None:
        self.path = path
        self.agents = agents

    def fail(self, where: str, message: str) -> TraceError:
        return TraceError([f"{self.path}: {where}: {message}"])

    def per_agent(self, data: Mapping[str, Any], where: str) -> list[Any]:
        if set(data) != set(self.agents) or len(data) != len(self.agents):
            names = ", ".join(data) or "none"
            raise self.fail(
                where, f"has agents {names}; the file's agents are {', '.join(self.agents)}"
            )
        return [data[a] for a in self.agents]

    def plan(self, data: Any, where: str) -> AgentPlan | None:
        if data is None:
            return None
        if not data["states"]:
            raise self.fail(where, "a plan needs at least one state")
        return AgentPlan(data["start"], _states(data["states"]))

    def joint_plan(self, data: Any, where: str) -> JointPlan | None:
        if data is None:
            return None
        per_agent = self.per_agent(data["agents"], f"{where}.agents")
        try:
            plans = tuple(AgentPlan(data["start"], _states(s)) for s in per_agent)
            return JointPlan(data["start"], self.agents, plans)
        except ModelError as exc:
            raise self.fail(where, str(exc)) from None

    def record(self, data: Any, where: str) -> StepRecord:
        k, planner = data["step"], data["planner"]
        if planner["plan_found"] and data["plan"] is None:
            raise self.fail(f"{where}.plan", "is null, but planner.plan_found is true")
        realized = self.per_agent(data["realized"], f"{where}.realized")
        intended = self.per_agent(data["intended"], f"{where}.intended")
        eigen = self.per_agent(data["eigen"], f"{where}.eigen")
        beliefs = self.per_agent(data["beliefs"], f"{where}.beliefs")
        return StepRecord(
            step=k,
            realized=_states(realized),
            intended=_states(intended),
            disturbances=tuple(
                AppliedDisturbance(
                    DisturbanceEvent(k, d["agent"], d["to"], d["energy_loss"]),
                    _state(d["intended"]),
                    _state(d["actual"]),
                )
                for d in data["disturbances"]
            ),
            recoveries=tuple(
                Recovery(r["agent"], k, r["n_star"], _states(r["path"])) for r in data["recoveries"]
            ),
            unrecoverable=tuple(data["unrecoverable"]),
            lost=tuple(Abort(k, x["agent"], x["reason"]) for x in data["lost"]),
            synced=tuple(data["synced"]),
            uploads=tuple(
                Upload(u["agent"], _state(u["state"]), tuple(u["sites"])) for u in data["uploads"]
            ),
            satisfied=tuple((s["site"], s["agent"]) for s in data["satisfied"]),
            confirmed=tuple(data["confirmed"]),
            working_set=tuple(data["working_set"]),
            planner_called=planner["called"],
            plan_found=planner["plan_found"],
            explanation=planner["explanation"],
            delivered=tuple(planner["delivered"]),
            plan=self.joint_plan(data["plan"], f"{where}.plan"),
            eigen=tuple(
                self.plan(p, f"{where}.eigen.{a}") for a, p in zip(self.agents, eigen, strict=True)
            ),
            beliefs=tuple(
                self.plan(p, f"{where}.beliefs.{a}")
                for a, p in zip(self.agents, beliefs, strict=True)
            ),
        )

    def records(self, steps: Any, where: str = "steps") -> tuple[StepRecord, ...]:
        return tuple(self.record(r, f"{where}[{i}]") for i, r in enumerate(steps))

    def outcome(self, data: Any) -> Outcome:
        outcome = Outcome(
            data["task_time"],
            tuple(Abort(a["step"], a["agent"], a["reason"]) for a in data["aborts"]),
        )
        # ``aborted`` is derived (Outcome.aborted): a file that says otherwise is not a trace
        if data["aborted"] != outcome.aborted:
            raise self.fail(
                "outcome.aborted",
                f"is {str(data['aborted']).lower()}, "
                f"but the outcome lists {len(outcome.aborts)} abort(s)",
            )
        return outcome


def _state(data: Any) -> AgentState:
    return AgentState(data["node"], data["energy"])


def _states(data: Any) -> tuple[AgentState, ...]:
    return tuple(_state(s) for s in data)


_CONTROL = re.compile("[\\x00-\\x1f\\x7f-\\x9f\\u202a-\\u202e\\u2066-\\u2069]")


def _check_text(path: str, data: object) -> None:
    """Refuse a control character or bidirectional override in any string (key or value) of
    ``data``: the verifier writes none (scenario names cannot hold one), and ``trace show``
    would print it to the terminal. Iterative: the depth is the parser's to bound."""
    stack: list[tuple[tuple[str | int, ...], object]] = [((), data)]
    while stack:
        where, value = stack.pop()
        items: list[tuple[str | int, object]] = []
        if isinstance(value, dict):
            items = list(value.items())
        elif isinstance(value, list):
            items = list(enumerate(value))
        elif isinstance(value, str):
            found = _CONTROL.search(value)
            if found:
                raise TraceError(
                    [
                        f"{path}: {_json_path(where)}: holds a control character "
                        f"(U+{ord(found.group()):04X})"
                    ]
                )
        for key, item in items:
            if isinstance(key, str) and _CONTROL.search(key):
                raise TraceError([f"{path}: {_json_path(where)}: a key holds a control character"])
            stack.append(((*where, key), item))


def records_from_data(
    steps: Any, agents: tuple[str, ...], path: str = "<run>"
) -> tuple[StepRecord, ...]:
    """Schema-checked step records (a trace's or a run record's ``steps``) as
    :class:`~syncguard.executor.StepRecord` values, agents in ``agents`` order.

    Raises
    ------
    syncguard.model.TraceError
        A record misses an agent, or holds a plan the model does not allow (located).
    """
    return _Decoder(path, agents).records(steps)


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
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise TraceError([f"{path}:{exc.lineno}:{exc.colno}: invalid JSON: {exc.msg}"]) from None
    except RecursionError:
        raise TraceError([f"{path}: invalid JSON: nested too deeply"]) from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise TraceError([f"{path}: invalid JSON: {exc}"]) from None
    try:
        # a lone surrogate (\ud800) decodes to a str that cannot be printed or written
        json.dumps(data, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError:
        raise TraceError([f"{path}: invalid JSON: a string holds a lone surrogate"]) from None
    except RecursionError:  # pragma: no cover - json.loads refuses deeper nesting first
        raise TraceError([f"{path}: invalid JSON: nested too deeply"]) from None
    return data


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


def parse_trace(data: Any, path: str = "<trace>") -> Trace:
    """Check ``data`` (a parsed JSON document) against the trace schema and decode it: the one
    place a trace is read.

    Raises
    ------
    syncguard.model.TraceError
        Another format, every schema problem located by its JSON path, or what the schema
        cannot say (see :func:`records_from_data`; ``outcome.aborted`` must match the aborts).
    """
    if isinstance(data, dict) and data.get("format") not in (None, FORMAT):
        raise TraceError([f"{path}: format: {data.get('format')!r} is not {FORMAT}"])
    check_schema(path, data)
    assert isinstance(data, dict)  # the schema says object
    _check_text(path, data)
    sc, tool, planner, verdict = data["scenario"], data["tool"], data["planner"], data["verdict"]
    agents = tuple(data["agents"])
    decode = _Decoder(path, agents)
    spec = spec_from_data(data["property"])
    problems = spec.problems()
    if problems:
        raise decode.fail("property", problems[0])
    return Trace(
        scenario=TraceScenario(sc["path"], sc["sha256"], sc["name"]),
        spec=spec,
        status=verdict["status"],
        bound=Bound.from_data(verdict["bound"]),
        coverage=Coverage.from_data(verdict["coverage"]),
        tool=TraceTool(tool["syncguard"], tool["z3"]),
        seed=data["seed"],
        planner=TracePlanner(planner["algorithm"], planner["objective"], planner["replan_every"]),
        agents=agents,
        horizon=data["horizon"],
        events=tuple(
            DisturbanceEvent(e["step"], e["agent"], e["to"], e["energy_loss"])
            for e in data["disturbances"]
        ),
        records=decode.records(data["steps"]),
        outcome=decode.outcome(data["outcome"]),
        violation=Violation.from_data(data["violation"]),
    )


@dataclass(frozen=True)
class RunRecord:
    """A run record of ``simulate --out``, as values: the mission's name, its agents and
    horizon, every step's :class:`~syncguard.executor.StepRecord` and the outcome. It shares
    the step records and their decoder with :class:`Trace`; :meth:`to_data` is the file's JSON."""

    mission: str
    agents: tuple[str, ...]
    horizon: int
    records: tuple[StepRecord, ...]
    outcome: Outcome

    def to_data(self) -> dict[str, JsonValue]:
        return {
            "mission": self.mission,
            "agents": list(self.agents),
            "horizon": self.horizon,
            "steps": [step_data(self.agents, r) for r in self.records],
            "outcome": outcome_data(self.outcome),
        }


def is_run_record(data: object) -> bool:
    """A ``simulate --out`` run record (mission, agents, steps, outcome; no property)."""
    return (
        isinstance(data, dict)
        and "format" not in data
        and "mission" in data
        and "property" not in data
    )


def run_record_schema() -> dict[str, Any]:
    """The JSON Schema of a run record, built from the trace schema's definitions."""
    schema = trace_schema()
    return {
        "$schema": schema["$schema"],
        "type": "object",
        "required": ["mission", "agents", "horizon", "steps", "outcome"],
        "properties": {
            "mission": {"type": "string"},
            "agents": schema["properties"]["agents"],
            "horizon": schema["properties"]["horizon"],
            "steps": schema["properties"]["steps"],
            "outcome": schema["properties"]["outcome"],
        },
        "additionalProperties": False,
        "$defs": schema["$defs"],
    }


def parse_run_record(data: Any, path: str = "<run>") -> RunRecord:
    """Check ``data`` against the run record schema and decode it (as :func:`parse_trace`).

    Raises
    ------
    syncguard.model.TraceError
        Every schema problem located by its JSON path, or what the schema cannot say.
    """
    check_schema(path, data, run_record_schema())
    assert isinstance(data, dict)  # the schema says object
    _check_text(path, data)
    agents = tuple(data["agents"])
    decode = _Decoder(path, agents)
    return RunRecord(
        mission=data["mission"],
        agents=agents,
        horizon=data["horizon"],
        records=decode.records(data["steps"]),
        outcome=decode.outcome(data["outcome"]),
    )


def load_trace_or_run(path: str | Path) -> Trace | RunRecord:
    """Read a trace, or a run record of ``simulate --out``, and decode it.

    Raises
    ------
    syncguard.model.TraceError
        As :func:`load_trace`.
    """
    name = os.fspath(path)
    data = read_json(name)
    return parse_run_record(data, name) if is_run_record(data) else parse_trace(data, name)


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
    "RunRecord",
    "Trace",
    "TracePlanner",
    "TraceScenario",
    "TraceTool",
    "build_trace",
    "check_schema",
    "event_data",
    "is_run_record",
    "load_trace",
    "load_trace_or_run",
    "parse_run_record",
    "parse_trace",
    "read_json",
    "records_from_data",
    "run_record_schema",
    "spec_data",
    "spec_from_data",
    "trace_schema",
]
