"""Replaying a counterexample trace by the reference executor, and judging it again.

Replaying runs the executor with the recorded events and the recorded plans, checks every step
against the trace, checks every recorded plan against its planning problem (Φ, Ψ, Ξ; by the
model's rules), and judges the property again on the replayed run (:func:`rejudge`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from syncguard.executor import Executor, StepRecord, step_data
from syncguard.model import (
    DisturbanceError,
    JointPlan,
    Mission,
    ModelError,
    PlanError,
    PlanRequest,
    PlanResponse,
    TraceError,
    TransitionError,
)
from syncguard.model.constraints import check_solution
from syncguard.planner import planning_problem
from syncguard.verifier.properties import PropertySpec, judge, mission_for
from syncguard.verifier.recoverability import recovery_bound, recovery_of
from syncguard.verifier.trace import FORMAT, Trace, TraceJointPlan, TraceStep, parse_trace
from syncguard.verifier.verdict import TraceData


def _plan_from(plan: TraceJointPlan | None, agents: tuple[str, ...]) -> JointPlan | None:
    if plan is None:
        return None
    per_agent = plan.agents
    missing = [a for a in agents if a not in per_agent]
    if missing:
        raise TraceError([f"a recorded plan has no states of agent {missing[0]!r}"])
    length = len(per_agent[agents[0]])
    states = [tuple(per_agent[a][j] for a in agents) for j in range(length)]
    return JointPlan.from_states(plan.start, agents, states)


class ReplayPlanner:
    """Answers each planner call with the plan the trace recorded for that step, after
    checking that plan against the call's planning problem (Φ, Ψ, Ξ)."""

    def __init__(self, mission: Mission, steps: Sequence[TraceStep]) -> None:
        self.mission = mission
        self.steps = steps
        self.problems: list[str] = []

    def plan(self, request: PlanRequest) -> PlanResponse:
        k = request.step
        if k >= len(self.steps):
            self.problems.append(f"step {k}: the trace has no record of this planner call")
            return PlanResponse(None, "not in trace")
        record = self.steps[k]
        if not record.planner_called:
            self.problems.append(f"step {k}: the executor called the planner; the trace did not")
        if not record.plan_found:
            return PlanResponse(None, record.explanation)
        plan = _plan_from(record.plan, self.mission.agent_names)
        assert plan is not None
        try:
            check_solution(planning_problem(request), plan)
        except PlanError as exc:
            self.problems.append(f"step {k}: the recorded plan does not answer its problem: {exc}")
        return PlanResponse(plan, record.explanation)


@dataclass(frozen=True)
class Replay:
    """What replaying a trace found: ``confirmed`` only if nothing differs."""

    confirmed: bool
    problems: tuple[str, ...]
    records: tuple[StepRecord, ...]


def _normal(data: Any) -> Any:
    return json.loads(json.dumps(data))


def replay(trace: Trace | TraceData, mission: Mission, sha256: str | None = None) -> Replay:
    """Re-run ``trace`` through the executor and check it step by step.

    Parameters
    ----------
    trace
        A trace of :func:`~syncguard.verifier.trace.load_trace`, or a ``syncguard-trace/1``
        document (schema-checked here).
    mission
        The scenario's mission (its planner algorithm is taken from the trace).
    sha256
        The scenario file's hash, checked against the trace's when given.

    Raises
    ------
    syncguard.model.TraceError
        ``trace`` is a document that is not a valid trace.
    """
    problems: list[str] = []
    if not isinstance(trace, Trace):
        if trace.get("format") != FORMAT:
            return Replay(False, (f"not a {FORMAT} trace",), ())
        trace = parse_trace(trace)
    if sha256 is not None and trace.scenario.sha256 != sha256:
        problems.append("the scenario file changed since the trace was written (SHA-256 differs)")
    m = mission_for(mission, trace.planner.algorithm)
    if set(trace.agents) != set(m.agent_names):
        return Replay(
            False,
            (
                *problems,
                f"the trace's agents ({', '.join(trace.agents)}) are not the scenario's "
                f"({', '.join(m.agent_names)})",
            ),
            (),
        )
    steps = trace.document["steps"]
    assert isinstance(steps, list)  # the schema says array
    planner = ReplayPlanner(m, trace.steps)
    executor = Executor(m, planner)
    events = trace.events
    try:
        state = executor.finish(
            executor.init(),
            lambda s: [e for e in events if e.step == s.step + 1],
            until=len(steps) - 1,
        )
    except (DisturbanceError, TransitionError, PlanError, ModelError, TraceError) as exc:
        return Replay(False, (*problems, f"the executor refused the trace: {exc}"), ())
    problems.extend(planner.problems)
    records = state.records
    if len(records) != len(steps):
        problems.append(f"the trace has {len(steps)} steps, the replay {len(records)}")
    for rec, recorded in zip(records, steps, strict=False):
        if _normal(step_data(m, rec)) != _normal(recorded):
            problems.append(f"step {rec.step}: the replayed record differs from the trace")
    violation = rejudge(m, trace.spec, records, trace.violation.to_data())
    if violation is not None:
        problems.append(violation)
    return Replay(not problems, tuple(problems), records)


def rejudge(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], claimed: dict[str, Any]
) -> str | None:
    """Judge the replayed run again: ``None`` if it shows the ``claimed`` violation (a trace's
    ``violation``), else why not."""
    if spec.name == "plan":
        if records and records[0].plan is None and claimed.get("step") == 0:
            return None
        return "the replay made an initial plan: the claimed infeasibility is not shown"
    if spec.name == "recoverability":
        k, agent = claimed.get("step"), claimed.get("agent")
        if not isinstance(k, int) or not isinstance(agent, str) or k >= len(records):
            return "the claimed violation names no step or agent of the run"
        n_star = recovery_of(records[k], agent)
        bound = recovery_bound(mission, spec, records, k, agent)
        if n_star is None or (bound is not None and n_star > bound):
            return None
        return f"the replay recovers {agent} at step {k} within the bound"
    j = judge(mission, spec, records, final=True)
    if j.kind != "fail":
        return f"the replayed run does not violate the property ({j.kind}: {j.reason})"
    if j.step != claimed.get("step") or j.agent != claimed.get("agent"):
        return f"the replayed violation is at step {j.step} ({j.agent}), not as claimed"
    return None


__all__ = ["Replay", "ReplayPlanner", "rejudge", "replay"]
