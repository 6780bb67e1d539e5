"""``syncguard render SCENARIO -o map.svg``: a picture of the scenario's abstraction."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli.common import load_or_exit
from syncguard.cli.exit_codes import OK
from syncguard.cli.graphs import render_or_exit, render_scenario


def render(
    scenario: Annotated[str, typer.Argument(help="Scenario file.", show_default=False)],
    out: Annotated[
        str,
        typer.Option(
            "-o", "--out", help="Picture to write: .svg, .png or .dot.", show_default=False
        ),
    ],
) -> None:
    """Draw the scenario's map: nodes at their coordinates, edges, regions, agents' starts,
    sync locations and task sites.

    The suffix of -o picks the format: .svg and .png need graphviz's programs; .dot is the
    source. Exit 0 when written; 2 for a bad scenario, a bad output path, or when graphviz is
    missing (the .dot source is then written next to the requested file).
    """
    sc = load_or_exit(scenario)
    render_or_exit(render_scenario, sc.mission, out)
    raise typer.Exit(OK)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("render")(render)
