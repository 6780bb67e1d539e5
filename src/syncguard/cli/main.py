"""The ``syncguard`` command: builds the typer app and runs it with docs/design.md §8's exit codes.

Each command lives in its own module of :mod:`syncguard.cli` with a ``register(app)``
function; add new ones to :data:`COMMANDS`.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Annotated

import typer
from typer.exceptions import TyperException

from syncguard import __version__
from syncguard.cli import (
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
from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, INTERRUPTED, OK

COMMANDS: tuple[Callable[[typer.Typer], None], ...] = (
    validate_cmd.register,
    plan_cmd.register,
    simulate_cmd.register,
    verify_cmd.register,
    trace_cmd.register,
    render_cmd.register,
    sweep_cmd.register,
    schema_cmd.register,
)
"""Registration functions of the commands, in help order."""


def _version(value: bool) -> None:
    if value:
        typer.echo(f"syncguard {__version__}")
        raise typer.Exit(OK)


def build_app() -> typer.Typer:
    """The typer application with every command registered.

    Returns
    -------
    typer.Typer
    """
    app = typer.Typer(
        name="syncguard",
        help="Plan and verify multi-agent missions under opportunistic synchronization.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        context_settings={"help_option_names": ["-h", "--help"]},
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
        """Plan and verify multi-agent missions under opportunistic synchronization."""

    for register in COMMANDS:
        register(app)
    return app


def run(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code (never raises, never a traceback).

    Parameters
    ----------
    argv
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code of docs/design.md §8.
    """
    command = typer.main.get_command(build_app())
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        result = command.main(args=args, prog_name="syncguard", standalone_mode=False)
    except typer.Exit as exc:
        return int(exc.exit_code)
    except TyperException as exc:  # usage errors (exit code 2) and other command-line errors
        show = getattr(exc, "show", None)
        if callable(show):
            show()
        else:
            output.stderr().print(f"Error: {exc.format_message()}", markup=False)
        return BAD_INPUT
    except (KeyboardInterrupt, typer.Abort):
        output.stderr().print("interrupted", markup=False)
        return INTERRUPTED
    except Exception as exc:  # every other exception is a bug: say so, ask for a report
        err = output.stderr()
        err.print(
            f"syncguard: internal error: {type(exc).__name__}: {exc}\n"
            "This is a bug in syncguard; please report it with the command line, the input "
            "files and the details below.",
            markup=False,
        )
        details = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        err.print(f"details: {details}", markup=False)
        return INTERNAL
    return int(result) if isinstance(result, int) else OK


def main() -> None:
    """Entry point of the ``syncguard`` script."""
    sys.exit(run())
