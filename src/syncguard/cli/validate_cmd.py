"""``syncguard validate FILE...``: check scenario files, report every located problem."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.exit_codes import BAD_INPUT, OK
from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import load_scenario

EXAMPLE = """\b
Example:
  syncguard validate docs/examples/first_mission.yaml
"""


def validate(
    files: Annotated[
        list[str],
        typer.Argument(
            metavar="FILE", help="Scenario files (format syncguard/1).", show_default=False
        ),
    ],
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print nothing for valid files.")
    ] = False,
) -> None:
    """Check scenario files: syntax, keys, types, ranges and names.

    Every problem is printed on standard error as FILE:LINE:COL: field: message, and every
    valid file as FILE: ok on standard output.

    Exit status: 0 if every file is valid, 2 if not.
    """
    out, err = output.stdout(), output.stderr()
    invalid = 0
    for name in files:
        try:
            scenario = load_scenario(name)
        except ScenarioError as exc:
            invalid += 1
            for problem in exc.problems:
                err.print(output.problem_line(problem))
            continue
        if not quiet:
            mission = scenario.mission
            estimates = len(scenario.estimates)
            more = f", {estimates} estimate(s)" if estimates else ""
            out.print(
                f"{name}: ok ({mission.name}: {len(mission.agents)} agent(s), "
                f"horizon {mission.horizon}, {len(scenario.checks)} check(s){more})",
                markup=False,
            )
    raise typer.Exit(BAD_INPUT if invalid else OK)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "validate",
        cls=helptext.Command,
        short_help="Check scenario files for problems.",
        epilog=EXAMPLE,
    )(validate)
