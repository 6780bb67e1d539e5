"""Console output shared by the commands: plain, grep-friendly lines; colour only on a terminal.

A closed standard output (``syncguard ... | head -1``) is :class:`StreamClosed`, a
``BrokenPipeError``: rich's own reaction (exit 1) is replaced, so the command line can stop
quietly with exit 141 (:func:`closed_stream`, :func:`silence_closed_streams`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import select
import sys
from collections.abc import Iterable
from typing import Any

from rich.console import Console, ConsoleOptions, RenderableType
from rich.segment import Segment
from rich.text import Text

from syncguard.model.exceptions import Problem, SyncguardError
from syncguard.views.printable import UNPRINTABLE, printable


class StreamClosed(BrokenPipeError):
    """Standard output or error was closed by its reader while a console wrote to it."""


class _Console(Console):
    """A rich console whose broken pipe is :class:`StreamClosed` (rich would exit 1), and
    which prints text as data: a file path or a name holding an escape sequence is shown
    escaped, never sent to the terminal (rich adds its own styling after this)."""

    def render_str(self, text: str, **options: Any) -> Text:
        # before measuring, so a table cell is as wide as what is shown
        return super().render_str(printable(text), **options)

    def render(
        self, renderable: RenderableType, options: ConsoleOptions | None = None
    ) -> Iterable[Segment]:
        for segment in super().render(renderable, options):
            if segment.control or not UNPRINTABLE.search(segment.text):
                yield segment
            else:
                yield Segment(printable(segment.text), segment.style, segment.control)

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise StreamClosed(errno.EPIPE, os.strerror(errno.EPIPE))


def console(**options: Any) -> Console:
    """A console with the commands' settings (soft wrap, no highlighting) and ``options``."""
    return _Console(**{"soft_wrap": True, "highlight": False, **options})


def stdout() -> Console:
    """A console on standard output (looked up at call time, so redirection is honoured)."""
    return console()


def stderr() -> Console:
    """A console on standard error."""
    return console(stderr=True)


def _reader_gone(fd: int) -> bool:
    """Whether ``fd`` is a pipe (or socket) whose reading end is closed (poll says so)."""
    if not hasattr(select, "poll"):
        return False
    try:
        poller = select.poll()
        poller.register(fd, select.POLLOUT)
        events = poller.poll(0)
    except (OSError, ValueError):
        return False
    return any(mask & (select.POLLERR | select.POLLHUP) for _, mask in events)


def closed_stream(exc: BaseException) -> bool:
    """Whether ``exc`` is the write to a closed standard output or error (not some other
    pipe, such as a worker's)."""
    if isinstance(exc, StreamClosed):
        return True
    if not isinstance(exc, OSError) or isinstance(exc, SyncguardError):
        return False  # an output file named by the user (OutputError) says so itself
    return exc.errno == errno.EPIPE and std_stream_closed()


def std_stream_closed() -> bool:
    """Whether the reader of standard output or standard error is gone."""
    return _reader_gone(1) or _reader_gone(2)


def silence_closed_streams() -> None:
    """Point standard output (and standard error, if its reader is gone too) at the null
    device, so nothing more is written and the interpreter's last flush cannot fail (Python's
    "Note on SIGPIPE" in the documentation of :mod:`signal`)."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            for fd in (1, 2):
                if fd == 1 or _reader_gone(fd):
                    os.dup2(devnull, fd)
        finally:
            os.close(devnull)
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()  # what was buffered goes to the null device now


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
