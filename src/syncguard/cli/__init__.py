"""The ``syncguard`` command (:mod:`syncguard.cli.main` builds it).

:func:`entry_point` is the console script's entry point (not ``main``: importing the submodule
``syncguard.cli.main`` would rebind that name). It imports the command line only when called, so
that a Ctrl-C while typer, rich and z3 are still being imported ends with "interrupted" and exit
code 130, as at any later moment, instead of a traceback.
"""

from __future__ import annotations

import sys

from syncguard.cli.exit_codes import INTERRUPTED


def entry_point() -> None:
    """Entry point of the ``syncguard`` script and of ``python -m syncguard``."""
    try:
        from syncguard.cli.main import run
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        sys.exit(INTERRUPTED)
    sys.exit(run())
