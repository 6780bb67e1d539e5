"""The report of ``syncguard plan``: the initial plan τ^0 as a table with its sync steps and
site visits, or why there is none; as text (:func:`plan_text`) or JSON (:func:`plan_json`)."""

from __future__ import annotations

import json
from typing import Any

from rich.table import Table
from rich.text import Text

from syncguard.executor import serialize
from syncguard.model import JointPlan, Mission
from syncguard.model.constraints import PlanningProblem, first_visits
from syncguard.planner import Infeasible, Result, Solution, SolveStats


def plan_summary(mission: Mission, plan: JointPlan, problem: PlanningProblem) -> dict[str, Any]:
    """Sync steps per agent and which agent visits which site when.

    Returns
    -------
    dict
        ``{"sync_steps": {agent: [step, ...]}, "sites": {site: {"agent": a, "step": k}}}``;
        agents always in sync are left out of ``sync_steps``.
    """
    sync = {
        a: [k for k in range(plan.start, plan.end + 1) if mission.in_sync(a, plan.at(k))]
        for a in mission.agent_names
        if not mission.always_in_sync(a)
    }
    visits = first_visits(mission, plan, problem.sites)
    by_whom = {}
    for site_id, k in visits.items():
        site = mission.site(site_id)
        joint = plan.at(k)
        agents = [
            a.name
            for a, x in zip(mission.agents, joint, strict=True)
            if site.satisfied_by(a.kind, x.node)
        ]
        entry: dict[str, object] = {"agent": agents[0], "step": k}
        if site.count > 1:  # a collaborative site: every agent on it at that step
            entry["agents"] = agents
        by_whom[site_id] = entry
    return {"sync_steps": sync, "sites": by_whom}


def plan_table(mission: Mission, plan: JointPlan) -> Table:
    """Steps down, agents across; ``*`` marks a state in the agent's sync states."""
    table = Table(box=None, pad_edge=False, show_edge=False)
    table.add_column("step", justify="right")
    for name in mission.agent_names:
        table.add_column(Text(name))  # names are data: never read as rich markup
    for k in range(plan.start, plan.end + 1):
        joint = plan.at(k)
        cells = []
        for name, state in zip(mission.agent_names, joint, strict=True):
            mark = "*" if not mission.always_in_sync(name) and mission.in_sync(name, joint) else ""
            cells.append(Text(f"{state}{mark}"))
        table.add_row(str(k), *cells)
    return table


def plan_text(problem: PlanningProblem, result: Result) -> list[Table | str]:
    """The text report of ``result`` (the answer to ``problem``), in print order.

    Returns
    -------
    list[rich.table.Table | str]
        Strings are plain text (no markup), one line each.
    """
    mission = problem.mission
    if isinstance(result, Solution):
        return _solution_text(mission, result, plan_summary(mission, result.plan, problem))
    if isinstance(result, Infeasible):
        return [f"{mission.name}: {result.explanation(problem)}"]
    return [f"{mission.name}: the solver gave no answer: {result.reason}"]


def _solution_text(
    mission: Mission, result: Solution, summary: dict[str, Any]
) -> list[Table | str]:
    proven = "optimal" if result.optimal else "best found, not proven optimal"
    stats = result.stats
    return [
        f"{mission.name}: plan from step 0 to {mission.horizon}; "
        f"{result.objective} = {result.value} ({proven})",
        plan_table(mission, result.plan),
        "sync steps (* in the table):",
        *(
            f"  {agent}: {', '.join(map(str, steps)) or 'none'}"
            for agent, steps in summary["sync_steps"].items()
        ),
        "sites:",
        *(
            f"  {site_id}: {', '.join(v.get('agents', [v['agent']]))} at step {v['step']}"
            for site_id, v in summary["sites"].items()
        ),
        f"solver: {stats.solver_calls} calls, build {stats.build_seconds:.2f} s, "
        f"solve {stats.solve_seconds:.2f} s",
    ]


def _timing(stats: SolveStats) -> dict[str, Any]:
    return {
        "build_seconds": round(stats.build_seconds, 4),
        "solve_seconds": round(stats.solve_seconds, 4),
        "solver_calls": stats.solver_calls,
    }


def plan_json(scenario: str, problem: PlanningProblem, result: Result) -> str:
    """The JSON report of ``result`` (the answer to ``problem`` of the file ``scenario``).

    Returns
    -------
    str
        A JSON document: ``status`` is ``plan``, ``infeasible`` or ``unknown``.
    """
    if isinstance(result, Solution):
        data = {
            "scenario": scenario,
            "status": "plan",
            "objective": {
                "name": result.objective,
                "value": result.value,
                "optimal": result.optimal,
            },
            "plan": serialize.joint_plan_data(result.plan),
            **plan_summary(problem.mission, result.plan, problem),
            "solver": _timing(result.stats),
        }
        return json.dumps(data, indent=1)
    if isinstance(result, Infeasible):
        data = {
            "scenario": scenario,
            "status": "infeasible",
            "conflict": list(result.conflict),
            "explanation": result.explanation(problem),
            "solver": _timing(result.stats),
        }
        return json.dumps(data, indent=1)
    return json.dumps({"scenario": scenario, "status": "unknown", "reason": result.reason})


__all__ = ["plan_json", "plan_summary", "plan_table", "plan_text"]
