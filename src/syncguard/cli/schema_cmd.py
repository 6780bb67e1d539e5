"""``syncguard schema``: print the JSON Schema of the scenario format."""

from __future__ import annotations

import json

import typer

from syncguard.cli import helptext
from syncguard.scenario import scenario_json_schema

EXAMPLE = """\b
Example:
  syncguard schema > syncguard.schema.json
"""


def schema() -> None:
    """Print the JSON Schema of the scenario format (syncguard/1) on standard output.

    Editors that read JSON Schema can use it to check scenario files as they are typed.
    """
    typer.echo(json.dumps(scenario_json_schema(), indent=2))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "schema",
        cls=helptext.Command,
        short_help="Print the JSON Schema of the scenario format.",
        epilog=EXAMPLE,
    )(schema)
