"""Console output shared by the commands: plain, grep-friendly lines; colour only on a terminal."""

from __future__ import annotations

from collections.abc import Iterable

from rich.console import Console, RenderableType
from rich.text import Text

from syncguard.model.exceptions import Problem


def stdout() -> Console:
    """A console on standard output (looked up at call time, so redirection is honoured)."""
    return Console(soft_wrap=True, highlight=False)


def stderr() -> Console:
    """A console on standard error."""
    return Console(stderr=True, soft_wrap=True, highlight=False)


def print_blocks(console: Console, blocks: Iterable[RenderableType]) -> None:
    """Print what a :mod:`syncguard.views` report returns: a string as one plain line (never
    read as markup), anything else (a table) as rich renders it."""
    for block in blocks:
        if isinstance(block, str):
            console.print(block, markup=False)
        else:
            console.print(block)


def problem_line(problem: Problem) -> Text:
    """``FILE:LINE:COL: field: message`` with the location styled on a terminal.

    Parameters
    ----------
    problem
        A located problem.

    Returns
    -------
    rich.text.Text
        One line; its plain text is exactly ``str(problem)``.
    """
    where = f"{problem.file}:{problem.line}:{problem.column}" if problem.line else problem.file
    text = Text()
    text.append(where, style="bold")
    text.append(": ")
    if problem.field:
        text.append(problem.field, style="cyan")
        text.append(": ")
    text.append(problem.message, style="red")
    return text
