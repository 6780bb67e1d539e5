"""``syncguard render SCENARIO -o map.svg``: a picture of the scenario's abstraction."""

from __future__ import annotations

from typing import Annotated

import typer

from syncguard.cli import helptext
from syncguard.cli.common import check_directory, fail, load_or_exit, render_or_exit
from syncguard.cli.exit_codes import OK
from syncguard.views.dot import RenderError, check_target, write_graph
from syncguard.views.scenario_map import scenario_dot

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

    Exit status: 0 when written; 2 for a bad scenario, an output file that cannot be written,
    or when graphviz is missing for .svg or .png (nothing is written then: -o FILE.dot writes
    the source without graphviz).
    """
    sc = load_or_exit(scenario)
    check_directory(out)
    try:
        check_target(out)  # the suffix, before the map is built
    except RenderError as exc:
        raise fail(f"syncguard: {exc}") from None
    source, engine = scenario_dot(sc.mission)
    render_or_exit(_write, (source, engine), out, engine=engine)
    raise typer.Exit(OK)


def _write(graph: tuple[str, str], out: str) -> list[str]:
    """Write the map's DOT ``source`` laid out by ``engine`` (``graph``) to ``out``."""
    source, engine = graph
    return write_graph(source, out, engine=engine)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "render",
        cls=helptext.Command,
        short_help="Draw a scenario's map (SVG, PNG or DOT).",
        epilog=EXAMPLE,
    )(render)
