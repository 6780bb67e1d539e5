"""Counterexample traces (``format: syncguard-trace/1``): building, reading, the schema.

A trace holds the scenario (path, SHA-256), the property, the verdict, tool and z3 versions,
the seed, the disturbance events, every step's record (realized states, disturbances,
recoveries, syncs, plans, eigen plans and beliefs, sites) and the violation. Replaying one by
the executor is :mod:`syncguard.verifier.replay`.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.executor import StepRecord, step_data
from syncguard.model import DisturbanceEvent, Mission
from syncguard.verifier.properties import PropertySpec
from syncguard.verifier.verdict import CheckContext, Coverage, TraceData, Violation

FORMAT = "syncguard-trace/1"


def trace_schema() -> dict[str, Any]:
    """The JSON Schema of ``syncguard-trace/1`` shipped with the package."""
    text = resources.files("syncguard").joinpath("schemas/trace.schema.json").read_text("utf-8")
    data: dict[str, Any] = json.loads(text)
    return data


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


def load_trace(path: str | Path) -> TraceData:
    """Read a trace file (JSON)."""
    data: TraceData = json.loads(Path(path).read_text(encoding="utf-8"))
    return data


__all__ = [
    "FORMAT",
    "build_trace",
    "event_data",
    "load_trace",
    "spec_data",
    "spec_from_data",
    "trace_schema",
]
