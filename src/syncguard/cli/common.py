"""Helpers shared by the commands: loading a scenario, writing files and pictures.

Each turns what :mod:`syncguard.scenario` and :mod:`syncguard.views` raise into the command's
output and exit code: the message on standard error and exit 2.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT
from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import Scenario, load_scenario
from syncguard.views import files
from syncguard.views.dot import GraphvizNotFound, RenderError
from syncguard.views.files import OutputError


def fail(message: str) -> typer.Exit:
    """Print ``message`` on standard error; return the exit (code 2) to raise."""
    output.stderr().print(message, markup=False)
    return typer.Exit(BAD_INPUT)


def load_or_exit(path: str) -> Scenario:
    """Load a scenario, or print its located problems and exit 2."""
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        err = output.stderr()
        for problem in exc.problems:
            err.print(output.problem_line(problem))
        raise typer.Exit(BAD_INPUT) from None


def check_directory(path: str | Path) -> None:
    """Exit 2 with ``PATH: directory DIR does not exist`` unless ``path``'s directory exists
    (:func:`syncguard.views.files.check_directory`, for checks before long work)."""
    try:
        files.check_directory(path)
    except OutputError as exc:
        raise fail(str(exc)) from None


def write_file(path: str | Path, data: bytes | str, *, what: str, fsync: bool = False) -> None:
    """Write ``data`` to ``path`` with :func:`syncguard.views.files.write_atomic`; on an
    :class:`~syncguard.views.files.OutputError` print its message and exit 2."""
    try:
        files.write_atomic(path, data, what=what, fsync=fsync)
    except OutputError as exc:
        raise fail(str(exc)) from None


def write_json(path: str, data: Any, *, what: str = "JSON file") -> None:
    """Write ``data`` as JSON with :func:`write_file` (exit 2 on failure)."""
    write_file(path, json.dumps(data, indent=1, sort_keys=False) + "\n", what=what)


T = TypeVar("T")


def render_or_exit(render: Callable[[T, str], list[str]], subject: T, out_path: str) -> list[str]:
    """Run ``render(subject, out_path)`` (a renderer of :mod:`syncguard.views`): print what was
    written; on a :class:`~syncguard.views.dot.RenderError` or
    :class:`~syncguard.views.dot.GraphvizNotFound` print ``syncguard: MESSAGE``, on an
    :class:`~syncguard.views.files.OutputError` its message, and exit 2."""
    try:
        written = render(subject, out_path)
    except (GraphvizNotFound, RenderError) as exc:
        raise fail(f"syncguard: {exc}") from None
    except OutputError as exc:
        raise fail(str(exc)) from None
    for path in written:
        output.stdout().print(f"wrote {path}", markup=False)
    return written
