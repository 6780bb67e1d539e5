"""The ``syncguard`` command: builds the typer app and runs it with docs/design.md §8's exit codes.

Each command lives in its own module of :mod:`syncguard.cli` with a ``register(app)``
function; add new ones to :data:`COMMANDS`. A command's help is its function's docstring (plain
text: click rewraps paragraphs; a paragraph after a line holding only ``\\b`` is kept as it
is), ``short_help`` is its line in ``syncguard -h``, and ``epilog`` holds an example.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Annotated, Any

import typer
from typer.exceptions import TyperException

from syncguard import __version__
from syncguard.cli import (
    cache_cmd,
    estimate_cmd,
    helptext,
    output,
    plan_cmd,
    render_cmd,
    schema_cmd,
    simulate_cmd,
    sweep_cmd,
    trace_cmd,
    validate_cmd,
    verify_cmd,
)
from syncguard.cli.common import OptionValueError, closed_output, stopped
from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, OK
from syncguard.verifier.processes import sigterm_as_interrupt
from syncguard.views.files import OutputError

COMMANDS: tuple[Callable[[typer.Typer], None], ...] = (
    validate_cmd.register,
    plan_cmd.register,
    simulate_cmd.register,
    verify_cmd.register,
    trace_cmd.register,
    render_cmd.register,
    sweep_cmd.register,
    estimate_cmd.register,
    schema_cmd.register,
    cache_cmd.register,
)
"""Registration functions of the commands, in help order."""


def _version(value: bool) -> None:
    if value:
        typer.echo(f"syncguard {__version__}")
        raise typer.Exit(OK)


HELP = "Plan and verify multi-agent missions under opportunistic synchronization."

EPILOG = """\
Run 'syncguard COMMAND -h' for the options of a command.

Exit status: 0 success; 1 a property is violated, a verdict is not as expected, or (plan) there
is no plan; 2 bad input or usage; 3 no violation but some verdict unknown; 4 internal error (a
bug: please report it); 130 interrupted (Ctrl-C); 141 standard output closed (| head); 143
terminated (SIGTERM).
"""

CONTEXT_SETTINGS: dict[str, Any] = {
    "help_option_names": ["-h", "--help"],
    "max_content_width": 100,  # wrap at the terminal's width ($COLUMNS), at most 100 columns
}
"""Click context settings of the application (inherited by every command)."""


def build_app() -> typer.Typer:
    """The typer application with every command registered.

    Help is click's plain layout (``rich_markup_mode=None``): no colour, no boxes, the same text
    on a terminal and in a pipe, wrapped to ``$COLUMNS`` (at most 100 columns).

    Returns
    -------
    typer.Typer
    """
    app = typer.Typer(
        name="syncguard",
        help=HELP,
        epilog=EPILOG,
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        rich_markup_mode=None,
        context_settings=CONTEXT_SETTINGS,
    )

    @app.callback()
    def _root(
        version: Annotated[
            bool,
            typer.Option(
                "--version", callback=_version, is_eager=True, help="Print the version and exit."
            ),
        ] = False,
    ) -> None:
        pass

    order: list[str] = []
    for register in COMMANDS:
        before = set(_names(app))
        register(app)
        order += [name for name in _names(app) if name not in before]
    app.info.cls = helptext.ordered_group(order)  # "trace" in its place, not after "schema"
    return app


def _names(app: typer.Typer) -> list[str]:
    commands = [c.name for c in app.registered_commands]
    groups = [g.name for g in app.registered_groups]
    return [n for n in commands + groups if isinstance(n, str)]


FORMAT_INSTEAD_OF_JSON = "--format json"


def _alternatives(exc: Exception) -> list[str] | None:
    """For an unknown option (click's ``NoSuchOption``), the options the user likely meant:
    ``--format json`` for ``--json`` on a command with ``--format``, ``--json`` for
    ``--format`` on one with ``--json``, else click's close matches. ``None`` for other errors."""
    name = getattr(exc, "option_name", None)
    if not isinstance(name, str) or not hasattr(exc, "possibilities"):
        return None
    ctx = getattr(exc, "ctx", None)
    command = getattr(ctx, "command", None)
    known = {opt for param in getattr(command, "params", ()) for opt in param.opts}
    option = name.split("=", 1)[0]
    if option in ("--json", "--no-json") and "--format" in known:
        return [FORMAT_INSTEAD_OF_JSON]
    if option == "--format" and "--json" in known:
        return ["--json"]
    return list(getattr(exc, "possibilities", None) or [])  # best match first


def _show_usage_error(exc: TyperException) -> None:
    """Print a usage error as click does, with "did you mean ...?" for an unknown option; a bad
    option value of :mod:`syncguard.cli.common`'s parsers as its one line."""
    if isinstance(exc, OptionValueError):
        output.stderr().print(exc.message, markup=False)
        return
    cause = exc.__cause__ or exc.__context__
    if isinstance(cause, OptionValueError):  # click wraps what a parser raised
        output.stderr().print(cause.message, markup=False)
        return
    alternatives = _alternatives(exc)
    if alternatives:
        name = getattr(exc, "option_name", "")
        quoted = " or ".join(f"'{a}'" for a in alternatives)
        exc.message = f"No such option: {name} (did you mean {quoted}?)"
        exc.possibilities = None  # type: ignore[attr-defined]  # click's NoSuchOption
    show = getattr(exc, "show", None)
    if callable(show):
        show()
    else:
        output.stderr().print(f"Error: {exc.format_message()}", markup=False)


def run(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code (never raises, never a traceback).

    SIGTERM stops a command as Ctrl-C does, with exit 143 and ``terminated``
    (:func:`~syncguard.verifier.processes.sigterm_as_interrupt`); a standard output closed by
    its reader stops it silently with exit 141.

    Parameters
    ----------
    argv
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code of docs/design.md §8.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        with sigterm_as_interrupt():
            code = _run(args)
            return _flushed(code)
    except KeyboardInterrupt:  # a stop outside the commands (e.g. while printing an error)
        return _exit_code(stopped())
    except OSError as exc:  # standard error closed while an error was printed
        if output.closed_stream(exc):
            return _exit_code(closed_output())
        raise


def _exit_code(exit: typer.Exit) -> int:
    return int(exit.exit_code)


def _run(args: list[str]) -> int:
    """:func:`run` within the SIGTERM handler."""
    try:
        command = typer.main.get_command(build_app())
        result = command.main(args=args, prog_name="syncguard", standalone_mode=False)
    except typer.Exit as exc:
        return int(exc.exit_code)
    except OutputError as exc:  # a file that cannot be written, if a command did not say so
        output.stderr().print(str(exc), markup=False)
        return BAD_INPUT
    except TyperException as exc:  # usage errors (exit code 2) and other command-line errors
        _show_usage_error(exc)
        return BAD_INPUT
    except (KeyboardInterrupt, typer.Abort):
        return _exit_code(stopped())
    except SystemExit:  # click's own exit on a closed standard output (help, --version)
        if output.std_stream_closed():
            return _exit_code(closed_output())
        raise
    except Exception as exc:  # every other exception is a bug: say so, ask for a report
        if output.closed_stream(exc):
            return _exit_code(closed_output())
        _show_bug(exc)
        return INTERNAL
    return int(result) if isinstance(result, int) else OK


def _flushed(code: int) -> int:
    """``code``, once what is buffered for standard output is written; 141 (silently) when its
    reader is gone, which the interpreter's last flush would otherwise report."""
    try:
        sys.stdout.flush()
    except OSError as exc:
        if output.closed_stream(exc):
            return _exit_code(closed_output())
    except ValueError:  # closed by the caller
        pass
    return code


def _show_bug(exc: Exception) -> None:
    """Say that ``exc`` is a bug in syncguard and what to report (no traceback)."""
    err = output.stderr()
    err.print(
        f"syncguard: internal error: {type(exc).__name__}: {exc}\n"
        "This is a bug in syncguard; please report it with the command line, the input "
        "files and the details below.",
        markup=False,
    )
    details = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    err.print(f"details: {details}", markup=False)
