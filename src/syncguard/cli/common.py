"""Helpers shared by the commands: loading a scenario, writing files and pictures, Ctrl-C.

Each turns what :mod:`syncguard.scenario` and :mod:`syncguard.views` raise into the command's
output and exit code: the message on standard error and exit 2 (130 for Ctrl-C, 143 for SIGTERM,
141 for a closed standard output: :func:`exit_130_on_ctrl_c`, :func:`stopped`).

Every file a command writes goes through :func:`write_file` (or, for pictures,
:func:`render_or_exit`): a path that cannot be written is exit 2 with a message that names it,
never a traceback or exit 4, and nothing is half-written (a temporary file in the target's
directory, renamed over it). A path is checked with :func:`check_directory` before long work,
and :func:`check_graphviz` refuses an ``.svg``/``.png`` before anything is written when the
graphviz program is missing, so no file the user did not name is ever written.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import shutil
import stat
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT, BROKEN_PIPE, INTERRUPTED, TERMINATED
from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import Scenario, load_scenario
from syncguard.verifier.processes import terminated
from syncguard.views import files
from syncguard.views.dot import INSTALL_HINT, GraphvizNotFound, RenderError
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


def stopped(*, end_line: bool = False) -> typer.Exit:
    """A stop (Ctrl-C, or SIGTERM: :mod:`syncguard.verifier.processes`): print ``interrupted``
    (exit 130) or ``terminated`` (exit 143) on standard error; return the exit to raise.
    ``end_line``: first end a line that a progress count left open on a terminal. Nothing is
    printed when standard error is closed."""
    code, word = (TERMINATED, "terminated") if terminated() else (INTERRUPTED, "interrupted")
    err = output.stderr()
    try:
        if end_line and sys.stderr.isatty():
            err.print("", markup=False)
        err.print(word, markup=False)
    except OSError as exc:
        if not output.closed_stream(exc):
            raise
        output.silence_closed_streams()
    return typer.Exit(code)


def closed_output() -> typer.Exit:
    """Standard output was closed by its reader (``| head -1``): print nothing more, exit 141
    (128 + SIGPIPE, as a shell reports a process a closed pipe stopped)."""
    output.silence_closed_streams()
    return typer.Exit(BROKEN_PIPE)


@contextlib.contextmanager
def exit_130_on_ctrl_c(*, end_line: bool = False) -> Iterator[None]:
    """Ctrl-C in the block: print ``interrupted`` on standard error and exit 130; SIGTERM
    (:class:`~syncguard.verifier.processes.Terminated`, a ``KeyboardInterrupt``): print
    ``terminated`` and exit 143 (:func:`stopped`). A closed standard output: exit 141, silently
    (:func:`closed_output`).

    (typer itself would turn the ``KeyboardInterrupt`` into a silent exit 130.) The block must
    write no file before its work is done, so an interrupted command leaves none; files are
    written atomically (:func:`write_file`), so one interrupted while written is not left
    either. ``end_line``: first end a line that a progress count left open on a terminal.
    """
    try:
        yield
    except KeyboardInterrupt:
        raise stopped(end_line=end_line) from None
    except OSError as exc:
        if not output.closed_stream(exc):
            raise
        raise closed_output() from None


MAX_SECONDS = 1_000_000
"""The largest budget an option takes (about 11.6 days): z3 counts its timeout in milliseconds
in 32 bits."""


MAX_JOBS = 256
"""The most worker processes ``--jobs`` takes (each imports z3; more would run out of memory or
of file descriptors long before they helped)."""


class OptionValueError(typer.BadParameter):
    """A bad value of an option: printed as the one line ``--OPTION: why`` (exit 2)."""


def shown_value(text: str) -> str:
    """An option's value as a message shows it: as given, but a long one cut short."""
    return text if len(text) <= 40 else f"{text[:30]}... ({len(text)} characters)"


def seconds_option(option: str) -> Callable[[str], float]:
    """The parser of a budget option (``--timeout``): a number of seconds greater than 0 and
    at most :data:`MAX_SECONDS`; ``nan``, ``inf`` and the like are refused (exit 2)."""

    def parse(text: str) -> float:
        given = str(text).strip()
        shown = shown_value(given)
        try:
            value = float(given)
        except ValueError:
            raise OptionValueError(
                f"{option}: must be a positive number of seconds, not {shown!r}"
            ) from None
        if math.isnan(value) or value <= 0:
            raise OptionValueError(f"{option}: must be a positive number of seconds, not {shown}")
        if value > MAX_SECONDS:
            raise OptionValueError(f"{option}: must be at most {MAX_SECONDS} seconds, not {shown}")
        return value

    return parse


def fraction_option(option: str, *, closed: bool = False) -> Callable[[str], float]:
    """The parser of a probability option (``--at-least``, ``--confidence``): a number strictly
    between 0 and 1 (from 0 to 1 with ``closed``); ``nan`` and the like are refused (exit 2)."""

    def parse(text: str) -> float:
        given = str(text).strip()
        shown = shown_value(given)
        between = "from 0 to 1" if closed else "strictly between 0 and 1"
        try:
            value = float(given)
        except ValueError:
            raise OptionValueError(f"{option}: must be a number {between}, not {shown!r}") from None
        inside = 0.0 <= value <= 1.0 if closed else 0.0 < value < 1.0  # nan is neither
        if not inside:
            raise OptionValueError(f"{option}: must be a number {between}, not {shown}")
        return value

    return parse


_WHOLE = re.compile(r"[+-]?[0-9]+")

MAX_DIGITS = 18
"""The most digits a whole-number option takes (a seed, say); bounded options say their bound."""


def whole_option(
    option: str, *, low: int | None = None, high: int | None = None
) -> Callable[[str], int]:
    """The parser of a whole-number option (``--jobs``, ``--seeds``, a seed), from ``low`` to
    ``high`` when given, else of at most :data:`MAX_DIGITS` digits: anything else is one line
    naming ``option`` (exit 2)."""

    def parse(text: str) -> int:
        given = str(text).strip()
        shown = shown_value(given)
        if not _WHOLE.fullmatch(given):
            raise OptionValueError(f"{option}: must be a whole number, not {shown!r}")
        negative = given.startswith("-")
        if len(given.lstrip("+-").lstrip("0")) > MAX_DIGITS:  # int() refuses 4300 digits
            if high is not None and not negative:
                raise OptionValueError(f"{option}: must be at most {high}, not {shown}")
            if low is not None and negative:
                raise OptionValueError(f"{option}: must be at least {low}, not {shown}")
            raise OptionValueError(
                f"{option}: must be a whole number of at most {MAX_DIGITS} digits, not {shown}"
            )
        value = int(given)
        if low is not None and value < low:
            raise OptionValueError(f"{option}: must be at least {low}, not {shown}")
        if high is not None and value > high:
            raise OptionValueError(f"{option}: must be at most {high}, not {shown}")
        return value

    return parse


def _named(path: str | Path) -> str:
    """``path`` as a message names it (an empty name as ``''``)."""
    return str(path) or "''"


def output_problem(path: str | Path, what: str | None = None) -> str | None:
    """Why ``path`` cannot be written as a file (a message that names it), or ``None``;
    ``what`` the file is, if known, for ``PATH: cannot write the WHAT: Is a directory``.

    Checked: an empty name, a name that is a directory (``DIR/``, ``.``, an existing directory),
    a directory that does not exist or a part of it that is a file, and a directory that
    cannot be looked at. Whether the directory is writable is only known by writing.
    """
    text = str(path)
    if not text:
        return "'': the file name is empty"
    target = Path(text)
    if text.endswith(os.sep) or target.name in ("", ".", ".."):
        return f"{text}: is a directory, not a file name"
    directory = target.parent
    try:
        parent = directory.stat()
    except ValueError as exc:  # a NUL byte (a name built from a scenario's names)
        return f"{text!r}: not a file name: {exc}"
    except OSError as exc:
        if exc.errno == errno.ENOENT:
            return f"{text}: directory {directory} does not exist"
        if exc.errno == errno.ENOTDIR:
            return f"{text}: {_first_file(directory)} is a file, not a directory"
        return f"{text}: cannot use directory {directory}: {exc.strerror or exc}"
    if not stat.S_ISDIR(parent.st_mode):
        return f"{text}: {directory} is a file, not a directory"
    try:
        mode = target.stat().st_mode
    except OSError:
        return None  # absent (or not readable now): writing says whether it can be written
    if not stat.S_ISDIR(mode):
        return None
    if what is None:
        return f"{text}: is a directory"
    return f"{text}: cannot write the {what}: {os.strerror(errno.EISDIR)}"


def _first_file(directory: Path) -> Path:
    """The first part of ``directory`` that exists and is not a directory (else itself)."""
    for part in reversed((directory, *directory.parents)):
        with contextlib.suppress(OSError):
            if not part.is_dir() and part.exists():
                return part
    return directory


def check_directory(path: str | Path) -> None:
    """Exit 2 unless ``path`` can be a file to write (:func:`output_problem`: its directory
    exists, it is not a directory), with ``PATH: directory DIR does not exist`` or the like;
    for the checks before long work, so no run is wasted on an output that cannot be written."""
    problem = output_problem(path)
    if problem is not None:
        raise fail(problem)


def write_file(path: str | Path, data: bytes | str, *, what: str, fsync: bool = False) -> None:
    """Write ``data`` to ``path``, or print why it cannot be and exit 2.

    A regular file (or a new one) is written with :func:`syncguard.views.files.write_atomic`:
    to a temporary file in the same directory, renamed over the target, so a failure or a
    Ctrl-C leaves the target as it was and no temporary file behind. A target that exists and
    is neither a regular file nor a directory (``/dev/null``, ``/dev/stdout``, a named pipe)
    is written into, never replaced; a symbolic link is followed (the file it points to is
    replaced, not the link). Every failure (a directory in the way, a directory that
    is missing or a file, a read-only place, a full disk, a name too long) is the message
    ``PATH: ...`` on standard error and exit 2.
    """
    problem = output_problem(path, what)
    if problem is not None:
        raise fail(problem)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        if _special(path):
            with open(path, "wb") as fh:
                fh.write(payload)
        elif os.path.islink(path):  # replace the file it points to, not the link
            files.write_atomic(os.path.realpath(path), payload, what=what, fsync=fsync)
        else:
            files.write_atomic(path, payload, what=what, fsync=fsync)
    except OutputError as exc:
        raise fail(str(exc)) from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise fail(f"{_named(path)}: cannot write the {what}: {reason}") from None


def _special(path: str | Path) -> bool:
    """``path`` exists and is neither a regular file nor a directory (a device, a pipe)."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        return False
    return not stat.S_ISREG(mode) and not stat.S_ISDIR(mode)


def write_json(path: str, data: Any, *, what: str = "JSON file") -> None:
    """Write ``data`` as JSON with :func:`write_file` (exit 2 on failure)."""
    write_file(path, json.dumps(data, indent=1, sort_keys=False) + "\n", what=what)


T = TypeVar("T")


def check_graphviz(out_path: str, engine: str = "dot") -> None:
    """Exit 2, before anything is written, when ``out_path`` is an ``.svg`` or ``.png`` and
    graphviz's ``engine`` program is not on ``PATH``; the message says so, suggests the
    ``.dot`` file instead and how to install graphviz. (Without it nothing would be drawn, and
    no file the user did not name is written in its place.)"""
    target = Path(out_path)
    if target.suffix.lower() not in (".svg", ".png") or shutil.which(engine) is not None:
        return
    dot = target.with_suffix(".dot")
    raise fail(
        f"syncguard: {out_path}: graphviz is missing (its program {engine!r} was not found), "
        f"so nothing was written; use -o {dot} for the graphviz source, or {INSTALL_HINT}"
    )


def render_or_exit(
    render: Callable[[T, str], list[str]],
    subject: T,
    out_path: str,
    *,
    engine: str | None = None,
) -> list[str]:
    """Run ``render(subject, out_path)`` (a renderer of :mod:`syncguard.views`): print what was
    written; on a :class:`~syncguard.views.dot.RenderError` or
    :class:`~syncguard.views.dot.GraphvizNotFound` print ``syncguard: MESSAGE``, on an
    :class:`~syncguard.views.files.OutputError` or any other failure to write ``out_path`` its
    message, and exit 2.

    ``engine``: the graphviz program ``render`` lays an ``.svg`` or ``.png`` out with; given,
    its absence is found before anything is written (:func:`check_graphviz`), so the renderer
    never falls back to writing a ``.dot`` file the user did not name.
    """
    problem = output_problem(out_path)
    if problem is not None:
        raise fail(problem)
    if engine is not None:
        check_graphviz(out_path, engine)
    try:
        written = render(subject, out_path)
    except (GraphvizNotFound, RenderError) as exc:
        raise fail(f"syncguard: {exc}") from None
    except OutputError as exc:
        raise fail(str(exc)) from None
    except OSError as exc:
        raise fail(f"{out_path}: cannot write the picture: {exc.strerror or exc}") from None
    for path in written:
        output.stdout().print(f"wrote {path}", markup=False)
    return written
