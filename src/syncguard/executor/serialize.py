"""Runs as plain JSON-ready data (``simulate --out``, and the step records of traces)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from syncguard.executor.records import Outcome, Run, StepRecord
from syncguard.model import AgentPlan, AgentState, JointPlan, Mission


def state_data(state: AgentState) -> dict[str, Any]:
    """``{"node": ..., "energy": ...}`` (energy ``null`` for agents without energy)."""
    return {"node": state.node, "energy": state.energy}


def plan_data(plan: AgentPlan | None) -> dict[str, Any] | None:
    if plan is None:
        return None
    return {"start": plan.start, "states": [state_data(s) for s in plan.states]}


def joint_plan_data(plan: JointPlan | None) -> dict[str, Any] | None:
    if plan is None:
        return None
    return {
        "start": plan.start,
        "agents": {
            a: [state_data(s) for s in p.states]
            for a, p in zip(plan.agents, plan.plans, strict=True)
        },
    }


def step_data(names: Sequence[str], record: StepRecord) -> dict[str, Any]:
    """One step record as JSON-ready data, keyed by agent name (``names``: the agents in
    the record's order, the mission's)."""
    return {
        "step": record.step,
        "realized": {a: state_data(x) for a, x in zip(names, record.realized, strict=True)},
        "intended": {a: state_data(x) for a, x in zip(names, record.intended, strict=True)},
        "disturbances": [
            {
                "agent": d.event.agent,
                "to": d.event.to,
                "energy_loss": d.event.energy_loss,
                "intended": state_data(d.intended),
                "actual": state_data(d.actual),
            }
            for d in record.disturbances
        ],
        "recoveries": [
            {"agent": r.agent, "n_star": r.n_star, "path": [state_data(s) for s in r.path]}
            for r in record.recoveries
        ],
        "unrecoverable": list(record.unrecoverable),
        "lost": [{"agent": a.agent, "reason": a.reason} for a in record.lost],
        "synced": list(record.synced),
        "uploads": [
            {"agent": u.agent, "state": state_data(u.state), "sites": list(u.sites)}
            for u in record.uploads
        ],
        "satisfied": [{"site": s, "agent": a} for s, a in record.satisfied],
        "confirmed": list(record.confirmed),
        "working_set": list(record.working_set),
        "planner": {
            "called": record.planner_called,
            "plan_found": record.plan_found,
            "explanation": record.explanation,
            "delivered": list(record.delivered),
        },
        "plan": joint_plan_data(record.plan),
        "eigen": {a: plan_data(p) for a, p in zip(names, record.eigen, strict=True)},
        "beliefs": {a: plan_data(p) for a, p in zip(names, record.beliefs, strict=True)},
    }


def run_data(mission: Mission, run: Run) -> dict[str, Any]:
    """A whole run: the mission's name and agents, every step, and the outcome."""
    return {
        "mission": mission.name,
        "agents": list(mission.agent_names),
        "horizon": mission.horizon,
        "steps": [step_data(mission.agent_names, r) for r in run.records],
        "outcome": outcome_data(run.outcome),
    }


def outcome_data(outcome: Outcome) -> dict[str, Any]:
    """Task time, whether the run aborted, and every abort (step, agent, reason)."""
    return {
        "task_time": outcome.task_time,
        "aborted": outcome.aborted,
        "aborts": [{"step": a.step, "agent": a.agent, "reason": a.reason} for a in outcome.aborts],
    }
