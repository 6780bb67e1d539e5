"""``syncguard schema``: print the JSON Schema of the scenario format."""

from __future__ import annotations

import json

import typer

from syncguard.scenario import scenario_json_schema


def schema() -> None:
    """Print the JSON Schema of the scenario format (syncguard/1) on standard output."""
    typer.echo(json.dumps(scenario_json_schema(), indent=2))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("schema")(schema)
