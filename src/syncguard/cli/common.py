"""Helpers shared by the commands that read one scenario."""

from __future__ import annotations

import json
from typing import Any

import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT
from syncguard.cli.files import write_atomic
from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import Scenario, load_scenario


def load_or_exit(path: str) -> Scenario:
    """Load a scenario, or print its located problems and exit 2."""
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        err = output.stderr()
        for problem in exc.problems:
            err.print(output.problem_line(problem))
        raise typer.Exit(BAD_INPUT) from None


def write_json(path: str, data: Any, *, what: str = "JSON file") -> None:
    """Write ``data`` as JSON with :func:`syncguard.cli.files.write_atomic` (exit 2 on failure)."""
    write_atomic(path, json.dumps(data, indent=1, sort_keys=False) + "\n", what=what)
