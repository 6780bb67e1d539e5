"""Helpers shared by the commands that read one scenario."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT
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


def write_json(path: str, data: Any) -> None:
    """Write JSON atomically: a failure never leaves a half-written file behind."""
    target = Path(path)
    if target.parent and not target.parent.exists():
        output.stderr().print(f"{path}: directory {target.parent} does not exist", markup=False)
        raise typer.Exit(BAD_INPUT)
    fd, tmp = tempfile.mkstemp(dir=target.parent or ".", prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1, sort_keys=False)
            fh.write("\n")
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
