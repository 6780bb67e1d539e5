"""The ``syncguard`` command (:mod:`syncguard.cli.main` builds it).

:func:`entry_point` is the console script's entry point (not ``main``: importing the submodule
``syncguard.cli.main`` would rebind that name). It imports the command line only when called, so
that a Ctrl-C while typer, rich and z3 are still being imported ends with "interrupted" and exit
code 130, as at any later moment, instead of a traceback; a SIGTERM then ends with "terminated"
and exit code 143.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from types import FrameType

from syncguard.cli.exit_codes import INTERRUPTED, TERMINATED

_exit_now = os._exit
"""How an interrupted import ends the process (tests put ``sys.exit`` in its place)."""


class _TerminatedWhileImporting(KeyboardInterrupt):
    """A SIGTERM before the command line was imported."""


def _terminated(signum: int, frame: FrameType | None) -> None:
    raise _TerminatedWhileImporting


def entry_point() -> None:
    """Entry point of the ``syncguard`` script and of ``python -m syncguard``."""
    previous = signal.getsignal(signal.SIGTERM)
    try:
        signal.signal(signal.SIGTERM, _terminated)  # until run() puts its own handler
    except ValueError:  # not the main thread: keep what there is
        previous = None
    try:
        from syncguard.cli.main import run

        code = run()  # never raises
    except KeyboardInterrupt as exc:
        # Interrupted while the command line was still being imported: nothing has started
        # and nothing is to be written, so end at once. A KeyboardInterrupt that left code an
        # extension ran through PyRun_* during its import marks the interpreter as ended by
        # Ctrl-C, and its shutdown then kills the process by SIGINT (exit -2) although the
        # interrupt was handled here (seen once in CI); _exit_now skips that shutdown.
        terminated = isinstance(exc, _TerminatedWhileImporting)
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.write("terminated\n" if terminated else "interrupted\n")
            sys.stderr.flush()
        _exit_now(TERMINATED if terminated else INTERRUPTED)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    sys.exit(code)
