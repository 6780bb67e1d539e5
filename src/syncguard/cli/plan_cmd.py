"""``syncguard plan SCENARIO``: the optimal initial plan τ^0, or why there is none."""

from __future__ import annotations

import json
from typing import Annotated, Any

import typer
from rich.table import Table

from syncguard.cli import helptext, output
from syncguard.cli.common import load_or_exit
from syncguard.cli.exit_codes import OK, UNKNOWN, VIOLATED
from syncguard.executor import serialize
from syncguard.model import JointPlan, Mission
from syncguard.model.constraints import PlanningProblem, first_visits
from syncguard.planner import Infeasible, Solution, solve


def plan_summary(mission: Mission, plan: JointPlan, problem: PlanningProblem) -> dict[str, Any]:
    """Sync steps per agent and which agent visits which site when."""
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
        agent = next(
            a.name
            for a, x in zip(mission.agents, joint, strict=True)
            if site.satisfied_by(a.kind, x.node)
        )
        by_whom[site_id] = {"agent": agent, "step": k}
    return {"sync_steps": sync, "sites": by_whom}


def plan_table(mission: Mission, plan: JointPlan) -> Table:
    """Steps down, agents across; ``*`` marks a state in the agent's sync states."""
    table = Table(box=None, pad_edge=False, show_edge=False)
    table.add_column("step", justify="right")
    for name in mission.agent_names:
        table.add_column(name)
    for k in range(plan.start, plan.end + 1):
        joint = plan.at(k)
        cells = []
        for name, state in zip(mission.agent_names, joint, strict=True):
            mark = "*" if not mission.always_in_sync(name) and mission.in_sync(name, joint) else ""
            cells.append(f"{state}{mark}")
        table.add_row(str(k), *cells)
    return table


EXAMPLE = """\b
Example:
  syncguard plan docs/examples/first_mission.yaml
"""


def plan(
    scenario: Annotated[
        str, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
    timeout: Annotated[
        float | None,
        typer.Option(
            "--timeout",
            metavar="SECONDS",
            help="Solver budget per query, in seconds.",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Plan the mission from its start state and print the plan (τ^0).

    Prints the joint plan step by step (* marks a state in the agent's sync states), each
    agent's sync steps and which agent visits which site when. When there is no plan, the
    explanation names the constraints in conflict.

    Exit status: 0 with a plan, 1 if there is none, 3 if the solver gave no answer in time, 2
    for a bad scenario.
    """
    sc = load_or_exit(scenario)
    mission = sc.mission
    problem = PlanningProblem.initial(mission)
    ms = None if timeout is None else int(timeout * 1000)
    result = solve(problem, seed=mission.planner.seed, timeout_ms=ms)
    out = output.stdout()
    stats = result.stats
    timing = {
        "build_seconds": round(stats.build_seconds, 4),
        "solve_seconds": round(stats.solve_seconds, 4),
        "solver_calls": stats.solver_calls,
    }
    if isinstance(result, Solution):
        summary = plan_summary(mission, result.plan, problem)
        if as_json:
            data = {
                "scenario": scenario,
                "status": "plan",
                "objective": {
                    "name": result.objective,
                    "value": result.value,
                    "optimal": result.optimal,
                },
                "plan": serialize.joint_plan_data(result.plan),
                **summary,
                "solver": timing,
            }
            out.print(json.dumps(data, indent=1), markup=False)
            raise typer.Exit(OK)
        proven = "optimal" if result.optimal else "best found, not proven optimal"
        out.print(
            f"{mission.name}: plan from step 0 to {mission.horizon}; "
            f"{result.objective} = {result.value} ({proven})",
            markup=False,
        )
        out.print(plan_table(mission, result.plan))
        out.print("sync steps (* in the table):", markup=False)
        for agent, steps in summary["sync_steps"].items():
            out.print(f"  {agent}: {', '.join(map(str, steps)) or 'none'}", markup=False)
        out.print("sites:", markup=False)
        for site_id, v in summary["sites"].items():
            out.print(f"  {site_id}: {v['agent']} at step {v['step']}", markup=False)
        out.print(
            f"solver: {stats.solver_calls} calls, build {stats.build_seconds:.2f} s, "
            f"solve {stats.solve_seconds:.2f} s",
            markup=False,
        )
        raise typer.Exit(OK)
    if isinstance(result, Infeasible):
        text = result.explanation(problem)
        if as_json:
            data = {
                "scenario": scenario,
                "status": "infeasible",
                "conflict": list(result.conflict),
                "explanation": text,
                "solver": timing,
            }
            out.print(json.dumps(data, indent=1), markup=False)
        else:
            out.print(f"{mission.name}: {text}", markup=False)
        raise typer.Exit(VIOLATED)
    if as_json:
        out.print(
            json.dumps({"scenario": scenario, "status": "unknown", "reason": result.reason}),
            markup=False,
        )
    else:
        out.print(f"{mission.name}: the solver gave no answer: {result.reason}", markup=False)
    raise typer.Exit(UNKNOWN)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "plan",
        cls=helptext.Command,
        short_help="Plan a mission from its start state.",
        epilog=EXAMPLE,
    )(plan)
