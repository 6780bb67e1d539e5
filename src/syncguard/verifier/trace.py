"""Counterexample traces (``format: syncguard-trace/1``) and their replay by the executor.

A trace holds the scenario (path, SHA-256), the property, the verdict, tool and z3 versions,
the seed, the disturbance events, every step's record (realized states, disturbances,
recoveries, syncs, plans, eigen plans and beliefs, sites) and the violation. Replaying runs the
reference executor with the recorded events and the recorded plans, checks every step against
the trace, checks every recorded plan against its planning problem (Φ, Ψ, Ξ; by the model's
rules), and judges the property again on the replayed run.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.executor import Executor, StepRecord, run_data, step_data
from syncguard.model import (
    AgentState,
    DisturbanceError,
    DisturbanceEvent,
    JointPlan,
    Mission,
    PlanError,
    PlannerConfig,
    PlanRequest,
    PlanResponse,
    TransitionError,
)
from syncguard.model.constraints import check_solution
from syncguard.planner import planning_problem
from syncguard.verifier.properties import PropertySpec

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
    *,
    path: str,
    sha256: str,
    mission: Mission,
    spec: PropertySpec,
    verdict: dict[str, Any],
    records: tuple[StepRecord, ...],
    events: tuple[DisturbanceEvent, ...],
    violation: dict[str, Any],
    outcome: dict[str, Any],
) -> dict[str, Any]:
    """The trace as JSON-ready data."""
    return {
        "format": FORMAT,
        "scenario": {"path": path, "sha256": sha256, "name": mission.name},
        "property": spec_data(spec),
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
        "violation": violation,
    }


def mission_for(mission: Mission, algorithm: str) -> Mission:
    """``mission`` planned by ``algorithm`` (a property may name its own planner)."""
    if mission.planner.algorithm == algorithm:
        return mission
    config: PlannerConfig = replace(mission.planner, algorithm=algorithm)  # type: ignore[arg-type]
    return replace(mission, planner=config)


def _plan_from(data: dict[str, Any] | None, agents: tuple[str, ...]) -> JointPlan | None:
    if data is None:
        return None
    start = int(data["start"])
    per_agent = data["agents"]
    length = len(per_agent[agents[0]])
    states = [
        tuple(AgentState(per_agent[a][j]["node"], per_agent[a][j]["energy"]) for a in agents)
        for j in range(length)
    ]
    return JointPlan.from_states(start, agents, states)


class ReplayPlanner:
    """Answers each planner call with the plan the trace recorded for that step, after
    checking that plan against the call's planning problem (Φ, Ψ, Ξ)."""

    def __init__(self, mission: Mission, steps: list[dict[str, Any]]) -> None:
        self.mission = mission
        self.steps = steps
        self.problems: list[str] = []

    def plan(self, request: PlanRequest) -> PlanResponse:
        k = request.step
        if k >= len(self.steps):
            self.problems.append(f"step {k}: the trace has no record of this planner call")
            return PlanResponse(None, "not in trace")
        planner = self.steps[k]["planner"]
        if not planner["called"]:
            self.problems.append(f"step {k}: the executor called the planner; the trace did not")
        if not planner["plan_found"]:
            return PlanResponse(None, planner.get("explanation"))
        plan = _plan_from(self.steps[k]["plan"], self.mission.agent_names)
        assert plan is not None
        try:
            check_solution(planning_problem(request), plan)
        except PlanError as exc:
            self.problems.append(f"step {k}: the recorded plan does not answer its problem: {exc}")
        return PlanResponse(plan, planner.get("explanation"))


@dataclass(frozen=True)
class Replay:
    """What replaying a trace found: ``confirmed`` only if nothing differs."""

    confirmed: bool
    problems: tuple[str, ...]
    records: tuple[StepRecord, ...]


def _normal(data: Any) -> Any:
    return json.loads(json.dumps(data))


def replay(trace: dict[str, Any], mission: Mission, sha256: str | None = None) -> Replay:
    """Re-run ``trace`` through the executor and check it step by step.

    Parameters
    ----------
    trace
        A ``syncguard-trace/1`` document.
    mission
        The scenario's mission (its planner algorithm is taken from the trace).
    sha256
        The scenario file's hash, checked against the trace's when given.
    """
    from syncguard.verifier.check import rejudge

    problems: list[str] = []
    if trace.get("format") != FORMAT:
        return Replay(False, (f"not a {FORMAT} trace",), ())
    if sha256 is not None and trace["scenario"]["sha256"] != sha256:
        problems.append("the scenario file changed since the trace was written (SHA-256 differs)")
    m = mission_for(mission, trace["planner"]["algorithm"])
    steps = trace["steps"]
    planner = ReplayPlanner(m, steps)
    executor = Executor(m, planner)
    events = [
        DisturbanceEvent(e["step"], e["agent"], e.get("to"), e.get("energy_loss", 0))
        for e in trace["disturbances"]
    ]
    try:
        state = executor.init()
        while not state.finished and state.step + 1 < len(steps):
            k = state.step + 1
            state = executor.step(state, [e for e in events if e.step == k])
    except (DisturbanceError, TransitionError, PlanError) as exc:
        return Replay(False, (*problems, f"the executor refused the trace: {exc}"), ())
    problems.extend(planner.problems)
    records = state.records
    if len(records) != len(steps):
        problems.append(f"the trace has {len(steps)} steps, the replay {len(records)}")
    for rec, recorded in zip(records, steps, strict=False):
        if _normal(step_data(m, rec)) != _normal(recorded):
            problems.append(f"step {rec.step}: the replayed record differs from the trace")
    spec = spec_from_data(trace["property"])
    violation = rejudge(m, spec, records, trace["violation"])
    if violation is not None:
        problems.append(violation)
    return Replay(not problems, tuple(problems), records)


def load_trace(path: str | Path) -> dict[str, Any]:
    """Read a trace file (JSON)."""
    data: dict[str, Any] = json.loads(Path(path).read_text(encoding="utf-8"))
    return data


def sha256_of(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


__all__ = [
    "FORMAT",
    "Replay",
    "ReplayPlanner",
    "build_trace",
    "load_trace",
    "mission_for",
    "replay",
    "run_data",
    "sha256_of",
    "spec_from_data",
    "trace_schema",
]
