"""The ``syncguard`` command (:mod:`syncguard.cli.main` builds it).

:func:`entry_point` is the console script's entry point (not ``main``: importing the submodule
``syncguard.cli.main`` would rebind that name). It imports the command line only when called, so
that a Ctrl-C while typer, rich and z3 are still being imported ends with "interrupted" and exit
code 130, as at any later moment, instead of a traceback; a SIGTERM then ends with "terminated"
and exit code 143.
"""

from __future__ import annotations

import signal
import sys
from types import FrameType

from syncguard.cli.exit_codes import INTERRUPTED, TERMINATED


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
        if isinstance(exc, _TerminatedWhileImporting):
            sys.stderr.write("terminated\n")
            sys.exit(TERMINATED)
        sys.stderr.write("interrupted\n")
        sys.exit(INTERRUPTED)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    sys.exit(code)
