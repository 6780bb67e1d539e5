"""A transient progress bar for long commands (``verify``, ``estimate``), on a terminal only."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
)


class ProgressBar:
    """One bar: a description, ``done/total`` and the time elapsed; does nothing without a
    :class:`rich.progress.Progress` (not a terminal)."""

    def __init__(self, progress: Progress | None, name: str, total: int) -> None:
        self._progress = progress
        self._task: TaskID | None = None
        if progress is not None:
            self._task = progress.add_task(name, total=total)

    def describe(self, text: str) -> None:
        """Show ``text`` next to the bar."""
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, description=text)

    def reach(self, done: int) -> None:
        """Show ``done`` items done (a count that only grows)."""
        if self._progress is not None and self._task is not None:
            self._progress.update(self._task, completed=done)

    def advance(self) -> None:
        """Count one more item done."""
        if self._progress is not None and self._task is not None:
            self._progress.advance(self._task)


@contextlib.contextmanager
def progress_bar(console: Console, name: str, total: int) -> Iterator[ProgressBar]:
    """A bar of ``total`` items on ``console`` while the block runs, if it is a terminal; it
    is erased at the end (a log or a pipe gets no bar at all).

    Yields
    ------
    ProgressBar
    """
    if not console.is_terminal:
        yield ProgressBar(None, name, total)
        return
    progress = Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    with progress:
        yield ProgressBar(progress, name, total)


__all__ = ["ProgressBar", "progress_bar"]
