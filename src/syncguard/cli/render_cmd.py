"""``syncguard render SCENARIO -o map.svg``: a picture of the scenario's abstraction."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli import helptext
from syncguard.cli.common import load_or_exit, render_or_exit
from syncguard.cli.exit_codes import OK
from syncguard.views.scenario_map import render_scenario

EXAMPLE = """\b
Example:
  syncguard render scenario.yaml -o map.svg
"""


def render(
    scenario: Annotated[
        str, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)
    ],
    out: Annotated[
        str,
        typer.Option(
            "-o",
            "--out",
            metavar="FILE",
            help="Picture to write: .svg, .png or .dot (the suffix picks the format).",
            show_default=False,
        ),
    ],
) -> None:
    """Draw a scenario's map with graphviz.

    The map shows the nodes at their coordinates, the edges, regions, the agents' starts,
    the sync locations and the task sites. .svg and .png need graphviz's programs; .dot is
    the source for them.

    Exit status: 0 when written; 2 for a bad scenario, a bad output path, or when graphviz is
    missing (the .dot source is then written next to the requested file).
    """
    sc = load_or_exit(scenario)
    render_or_exit(render_scenario, sc.mission, out)
    raise typer.Exit(OK)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "render",
        cls=helptext.Command,
        short_help="Draw a scenario's map (SVG, PNG or DOT).",
        epilog=EXAMPLE,
    )(render)
