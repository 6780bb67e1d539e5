"""``syncguard simulate SCENARIO``: run the plan–execute loop with the real planner."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import (
    check_directory,
    exit_130_on_ctrl_c,
    fail,
    load_or_exit,
    whole_option,
    write_json,
)
from syncguard.cli.exit_codes import OK
from syncguard.executor import Source, fixed, random_level, run_data, run_with
from syncguard.model import DisturbanceError
from syncguard.planner import SyncPlanner
from syncguard.scenario import Scenario
from syncguard.views.run_report import run_summary, summary_lines

EXAMPLE = """\b
Example:
  syncguard simulate scenario.yaml --out run.json \\
      --random-disturbances 0.2 --seed 1
"""

ScenarioArg = Annotated[
    str, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)
]
RandomOpt = Annotated[
    float | None,
    typer.Option(
        "--random-disturbances",
        metavar="LEVEL",
        help="Instead of the schedule: at each step, disturb each agent of the envelope "
        "with probability LEVEL (0 to 1), within the envelope.",
        show_default=False,
    ),
]
SeedOpt = Annotated[
    int,
    typer.Option(
        "--seed",
        metavar="N",
        help="Seed of the random disturbances.",
        parser=whole_option("--seed"),
    ),
]
OutOpt = Annotated[
    str | None,
    typer.Option(
        "--out",
        metavar="FILE",
        help="Also write the run record (JSON) to FILE, for 'syncguard trace render'.",
        show_default=False,
    ),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")]


def simulate(
    scenario: ScenarioArg,
    random_disturbances: RandomOpt = None,
    seed: SeedOpt = 0,
    out_file: OutOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Run the mission to its horizon: execute, recover, sync and replan, step by step.

    Disturbances come from the scenario's schedule or, with --random-disturbances, are drawn
    at random within its envelope. Prints the task time, the aborts, disturbances, recoveries,
    sync events and planner calls.

    Exit status: 0 when the run ran (aborted or not), 2 for bad input (or an output file that
    cannot be written), 130 when interrupted and 143 when terminated (then no file is
    written).
    """
    with exit_130_on_ctrl_c():
        _simulate(scenario, random_disturbances, seed, out_file, as_json)
    raise typer.Exit(OK)


def _simulate(
    scenario: str, level: float | None, seed: int, out_file: str | None, as_json: bool
) -> None:
    """:func:`simulate`: the run, then the run record (if asked) and the summary."""
    sc = load_or_exit(scenario)
    mission = sc.mission
    if out_file is not None:
        check_directory(out_file)  # before the run, not after it
    source = _disturbances(sc, level, seed)
    planner = SyncPlanner(mission)
    try:
        result = run_with(mission, planner, source)
    except DisturbanceError as exc:
        raise fail(f"{scenario}: disturbances.schedule: {exc}") from None
    summary = run_summary(result, planner)
    if out_file is not None:
        write_json(out_file, run_data(mission, result), what="run record")
    out = output.stdout()
    if as_json:
        out.print(json.dumps(summary, indent=1), markup=False)
    else:
        output.print_blocks(out, summary_lines(mission.name, summary))


def _disturbances(sc: Scenario, level: float | None, seed: int) -> Source:
    """The scenario's schedule, or random disturbances at ``level`` (exit 2 if out of range
    or without an envelope)."""
    if level is None:
        return fixed(sc.mission.schedule)
    if not 0.0 <= level <= 1.0:
        raise fail("--random-disturbances: the level must be between 0 and 1")
    if sc.mission.envelope is None:
        raise fail(f"{sc.path}: disturbances.envelope: --random-disturbances needs an envelope")
    return random_level(level, seed)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "simulate",
        cls=helptext.Command,
        short_help="Run a mission step by step with the real planner.",
        epilog=EXAMPLE,
    )(simulate)
