"""``syncguard plan SCENARIO``: the optimal initial plan τ^0, or why there is none."""

from __future__ import annotations

import functools
import time
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import exit_130_on_ctrl_c, load_or_exit, seconds_option
from syncguard.cli.exit_codes import OK, UNKNOWN, VIOLATED
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import Infeasible, Solution, solve
from syncguard.planner.oracle import Result, SolveStats, Unknown
from syncguard.verifier.isolate import GRACE_SECONDS
from syncguard.verifier.processes import DeadlinePassed, call_in_child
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
        help="Budget of the whole planning (loading, building and solving), in seconds "
        "(at most 1000000); no plan by then is unknown (exit 3). Also each solver query's "
        "own budget.",
        show_default=False,
        parser=seconds_option("--timeout"),
    ),
]


def plan(scenario: ScenarioArg, as_json: JsonOpt = False, timeout: TimeoutOpt = None) -> None:
    """Plan the mission from its start state and print the plan (τ^0).

    Prints the joint plan step by step (* marks a state in the agent's sync states), each
    agent's sync steps and which agent visits which site when. When there is no plan, the
    explanation names the constraints in conflict.

    With --timeout, the planning runs in a child process that is killed when the budget (plus
    half a second) has passed since the command started, whatever the scenario's size.

    Exit status: 0 with a plan, 1 if there is none, 3 if the solver gave no answer in time, 2
    for a bad scenario, 130 when interrupted, 143 when terminated.
    """
    started = time.monotonic()
    with exit_130_on_ctrl_c():
        mission = load_or_exit(scenario).mission
        problem = PlanningProblem.initial(mission)
        if timeout is None:
            result = solve(problem, seed=mission.planner.seed, timeout_ms=None)
        else:
            result = solve_within(problem, mission.planner.seed, timeout, started)
    out = output.stdout()
    if as_json:
        out.print(plan_json(scenario, problem, result), markup=False)
    else:
        output.print_blocks(out, plan_text(problem, result))
    if isinstance(result, Solution):
        raise typer.Exit(OK)
    raise typer.Exit(VIOLATED if isinstance(result, Infeasible) else UNKNOWN)


def solve_within(problem: PlanningProblem, seed: int, budget: float, started: float) -> Result:
    """𝒪's answer to ``problem``, or ``unknown`` ("budget of S s exhausted") when ``budget``
    seconds since ``started`` (:func:`time.monotonic`) and :data:`GRACE_SECONDS` have passed.

    The answer is computed in a child process (:func:`~syncguard.verifier.processes.
    call_in_child`), killed at the deadline however long building the terms or a solver call
    takes; each solver query also has ``budget`` as z3's own timeout, as without a child, so an
    answer found in time is the one found in this process.
    """
    timeout_ms = max(1, int(budget * 1000))
    work = functools.partial(solve, problem, seed=seed, timeout_ms=timeout_ms)
    try:
        return call_in_child(work, deadline=started + budget + GRACE_SECONDS, name="planning")
    except DeadlinePassed:
        return Unknown(f"budget of {budget:g} s exhausted", SolveStats(0.0, 0.0, 0))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "plan",
        cls=helptext.Command,
        short_help="Plan a mission from its start state.",
        epilog=EXAMPLE,
    )(plan)
