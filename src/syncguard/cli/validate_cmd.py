"""``syncguard validate FILE...``: check scenario files, report every located problem."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT, OK
from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import load_scenario


def validate(
    files: Annotated[
        list[str], typer.Argument(help="Scenario files (format syncguard/1).", show_default=False)
    ],
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print nothing for valid files.")
    ] = False,
) -> None:
    """Check scenario files: syntax, keys, types, ranges and names.

    Prints ``FILE:LINE:COL: field: message`` on standard error for every problem and
    ``FILE: ok`` on standard output for every valid file. Exit 0 if all are valid, 2 if not.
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
            out.print(
                f"{name}: ok ({mission.name}: {len(mission.agents)} agent(s), "
                f"horizon {mission.horizon}, {len(scenario.checks)} check(s))",
                markup=False,
            )
    raise typer.Exit(BAD_INPUT if invalid else OK)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("validate")(validate)
