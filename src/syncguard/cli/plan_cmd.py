"""``syncguard plan SCENARIO``: the optimal initial plan τ^0, or why there is none."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import exit_130_on_ctrl_c, load_or_exit
from syncguard.cli.exit_codes import OK, UNKNOWN, VIOLATED
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import Infeasible, Solution, solve
from syncguard.views.plan_report import plan_json, plan_text

EXAMPLE = """\b
Example:
  syncguard plan docs/examples/first_mission.yaml
"""

ScenarioArg = Annotated[
    str, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the result as JSON.")]
TimeoutOpt = Annotated[
    float | None,
    typer.Option(
        "--timeout",
        metavar="SECONDS",
        help="Solver budget per query, in seconds.",
        show_default=False,
    ),
]


def plan(scenario: ScenarioArg, as_json: JsonOpt = False, timeout: TimeoutOpt = None) -> None:
    """Plan the mission from its start state and print the plan (τ^0).

    Prints the joint plan step by step (* marks a state in the agent's sync states), each
    agent's sync steps and which agent visits which site when. When there is no plan, the
    explanation names the constraints in conflict.

    Exit status: 0 with a plan, 1 if there is none, 3 if the solver gave no answer in time, 2
    for a bad scenario, 130 when interrupted.
    """
    with exit_130_on_ctrl_c():
        mission = load_or_exit(scenario).mission
        problem = PlanningProblem.initial(mission)
        ms = None if timeout is None else int(timeout * 1000)
        result = solve(problem, seed=mission.planner.seed, timeout_ms=ms)
    out = output.stdout()
    if as_json:
        out.print(plan_json(scenario, problem, result), markup=False)
    else:
        output.print_blocks(out, plan_text(problem, result))
    if isinstance(result, Solution):
        raise typer.Exit(OK)
    raise typer.Exit(VIOLATED if isinstance(result, Infeasible) else UNKNOWN)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "plan",
        cls=helptext.Command,
        short_help="Plan a mission from its start state.",
        epilog=EXAMPLE,
    )(plan)
