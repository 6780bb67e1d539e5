"""What the verifier's worker pools (``verify``'s and ``sweep``'s) share about processes."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator


@contextlib.contextmanager
def sigint_ignored_by_children() -> Iterator[None]:
    """Processes started in the block begin with SIGINT ignored, so a Ctrl-C sent to the
    process group while a worker imports (before ``_worker`` ignores SIGINT itself) does not
    make it print a traceback (an ignored disposition survives ``exec``; a blocked mask does
    not survive the spawn). The parent's own Ctrl-C is not lost: SIGINT is blocked in this
    thread meanwhile and raised as usual once the block ends. (Another thread that does not
    block it, such as a progress bar's refresh thread, could take and drop one sent within the
    few milliseconds of a start; a second Ctrl-C then works.) Only the main thread may change
    handlers."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "pthread_sigmask"
    ):
        yield
        return
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending Ctrl-C is raised here


__all__ = ["sigint_ignored_by_children"]
