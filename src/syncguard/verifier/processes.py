"""What syncguard's processes share about signals: how workers start and die, how SIGTERM stops.

**SIGTERM stops like Ctrl-C** (:func:`sigterm_as_interrupt`). A command runs with a SIGTERM
handler that raises :class:`Terminated`, a ``KeyboardInterrupt``, so every path that stops on
Ctrl-C (every worker killed, no output file written, no traceback) stops on SIGTERM too; the
command line then says ``terminated`` and exits 143 instead of 130 (:func:`terminated` tells
which). Python runs a signal handler only when its main thread runs Python code, and a solver
call (z3) does not return to Python for minutes: a thread therefore watches the signals (the
wake-up file descriptor of :func:`signal.set_wakeup_fd`) and, on SIGTERM, sends SIGINT to the
main thread, which z3 takes for itself (it cancels the check) and Python ignores once a stop
was asked for; the handler raises as soon as the solver returns. (python-sat's CaDiCaL keeps
Python's lock while it solves, so there a SIGTERM takes effect when the solve returns: in slices
of 50 ms when it has a time limit.)

**Workers** (:func:`worker_started`, the first thing a worker process does): they ignore SIGINT
and SIGTERM, which the parent handles by killing them, and die with the parent: on Linux the
kernel kills a worker when the parent thread that started it ends (``PR_SET_PDEATHSIG``), and
on every system a thread of the worker exits it when its parent process is gone (its parent
process id changes), so a parent killed with SIGKILL leaves no worker behind; then the
``multiprocessing`` resource tracker, whose pipe they shared, ends too.
:func:`sigint_ignored_by_children` starts them with SIGINT already ignored.

:func:`call_in_child` runs one function in a child process with a hard deadline (``plan
--timeout``): the child is killed when the deadline passes, whatever it is doing.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import pickle
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection, wait
from types import FrameType
from typing import Any, TypeVar

T = TypeVar("T")

ORPHAN_POLL_SECONDS = 0.25
"""How often a worker looks whether its parent process is still there."""


class Terminated(KeyboardInterrupt):
    """A SIGTERM arrived: raised like Ctrl-C's ``KeyboardInterrupt`` (and caught as one)."""


class _Stop:
    """What :func:`sigterm_as_interrupt` knows of the SIGTERMs of the running command."""

    def __init__(self) -> None:
        self.requested = False
        """A SIGTERM arrived."""
        self.raised = False
        """:class:`Terminated` was raised (once is enough), or the command is ending."""


_STOP = _Stop()


def terminated() -> bool:
    """Whether a SIGTERM arrived while :func:`sigterm_as_interrupt` was in force (the stop being
    handled is then a termination, not a Ctrl-C)."""
    return _STOP.requested


def raise_if_terminated() -> None:
    """Raise :class:`Terminated` if a SIGTERM arrived (for a pool that is about to count a
    worker killed by the same SIGTERM as a failure)."""
    if _STOP.requested:
        _STOP.raised = True
        raise Terminated


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    _STOP.requested = True
    if _STOP.raised:
        return
    if isinstance(sys.exc_info()[1], KeyboardInterrupt):
        return  # a stop is already unwinding (its cleanup kills the workers): let it finish
    _STOP.raised = True
    raise Terminated


def _sigint_handler(previous: Any) -> Callable[[int, FrameType | None], Any]:
    """SIGINT as before, except once a SIGTERM arrived: then it is the watcher's nudge to a
    solver (or a Ctrl-C while stopping), and the SIGTERM handler raises instead."""

    def on_sigint(signum: int, frame: FrameType | None) -> Any:
        if _STOP.requested:
            return None
        if callable(previous):
            return previous(signum, frame)
        raise KeyboardInterrupt

    return on_sigint


def _watch(read_fd: int, main: int) -> None:  # pragma: no cover - timing-dependent thread
    """Read the signal numbers Python's C handler writes to the wake-up descriptor; on SIGTERM,
    nudge the main thread with SIGINT (out of a solver call)."""
    with contextlib.suppress(AttributeError, OSError, ValueError):
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    while True:
        try:
            data = os.read(read_fd, 256)
        except InterruptedError:
            continue
        except OSError:
            return
        if signal.SIGTERM in data and not _STOP.raised:
            _STOP.requested = True
            with contextlib.suppress(OSError, ValueError):
                signal.pthread_kill(main, signal.SIGINT)
        if not data or 0 in data:  # the end of the block (a forked child may hold the pipe)
            return


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """In the block, a SIGTERM raises :class:`Terminated` (a ``KeyboardInterrupt``) in the main
    thread, even while it waits in a solver call; :func:`terminated` says whether one arrived.
    The handlers and the wake-up descriptor are put back at the end. Outside the main thread,
    or on a system without ``pthread_kill``, nothing is changed."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(
        signal, "pthread_kill"
    ):
        yield
        return
    _STOP.requested = _STOP.raised = False
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    old_int = signal.getsignal(signal.SIGINT)
    old_wakeup = signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    if old_int is not signal.SIG_IGN:  # an ignored SIGINT (a background job) stays ignored
        signal.signal(signal.SIGINT, _sigint_handler(old_int))
    main = threading.main_thread().ident
    assert main is not None
    watcher = threading.Thread(
        target=_watch, args=(read_fd, main), name="syncguard-sigterm", daemon=True
    )
    watcher.start()
    try:
        yield
    finally:
        _STOP.raised = True  # the command is ending: a late SIGTERM no longer raises
        signal.set_wakeup_fd(old_wakeup)
        with contextlib.suppress(OSError):
            os.write(write_fd, b"\0")  # no signal has number 0: the watcher stops
        watcher.join(2.0)
        os.close(write_fd)
        os.close(read_fd)
        if old_int is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)


@contextlib.contextmanager
def sigint_ignored_by_children() -> Iterator[None]:
    """Processes started in the block begin with SIGINT ignored, so a Ctrl-C sent to the
    process group while a worker imports (before :func:`worker_started` ignores SIGINT itself)
    does not make it print a traceback (an ignored disposition survives ``exec``; a blocked mask
    does not survive the spawn). The parent's own Ctrl-C is not lost: SIGINT is blocked in this
    thread meanwhile and raised as usual once the block ends. (Another thread that does not
    block it, such as a progress bar's refresh thread, could take and drop one sent within the
    few milliseconds of a start; a second Ctrl-C then works.) Only the main thread may change
    handlers. SIGTERM is left alone here (an ignored SIGTERM could be dropped the same way, and
    CI sends one only once): a worker killed by one while it imports dies silently, and the
    parent, terminated by the same signal, stops (:func:`raise_if_terminated`)."""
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


def dies_with_parent_thread() -> bool:
    """Whether a worker started from this thread may ask the kernel to kill it when this
    thread ends (``PR_SET_PDEATHSIG`` is tied to the thread that started the child): only from
    the main thread, which ends with the process."""
    return threading.current_thread() is threading.main_thread()


def _set_parent_death_signal() -> None:
    """Linux: SIGKILL this process when the thread that started it ends."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError, TypeError):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, int(signal.SIGKILL), 0, 0, 0)


def _exit_when_orphaned(parent: int) -> None:  # pragma: no cover - runs in a worker
    while True:
        time.sleep(ORPHAN_POLL_SECONDS)
        if os.getppid() != parent:
            os._exit(1)


def worker_started(parent: int, *, pdeathsig: bool) -> None:
    """The first thing a worker process does: ignore SIGINT and SIGTERM (the parent handles
    both and kills its workers), drop a wake-up descriptor inherited by ``fork``, and die with
    its ``parent`` (the process id the parent passed): at once if it is already gone, else by
    ``PR_SET_PDEATHSIG`` (Linux, when ``pdeathsig``: :func:`dies_with_parent_thread`) and a
    thread that exits the worker once its parent process id changes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    with contextlib.suppress(ValueError, OSError):
        signal.set_wakeup_fd(-1)
    if pdeathsig:
        _set_parent_death_signal()
    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(
        target=_exit_when_orphaned, args=(parent,), name="syncguard-orphan", daemon=True
    ).start()


def portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling (to be raised again in the parent), else a
    ``RuntimeError`` that says what it was."""
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")
    return exc


class DeadlinePassed(Exception):
    """:func:`call_in_child`: the deadline passed and the child was killed."""


def _child(  # pragma: no cover - runs in the child process
    conn: Connection,
    parent: int,
    pdeathsig: bool,
    fn: Callable[..., Any],
    args: tuple[Any, ...],
) -> None:
    worker_started(parent, pdeathsig=pdeathsig)
    message: tuple[Any, ...]
    try:
        message = ("answer", fn(*args))
    except KeyboardInterrupt:  # a solver took a Ctrl-C meant for the parent
        message = ("interrupted",)
    except BaseException as exc:
        message = ("error", portable(exc), traceback.format_exc())
    try:
        conn.send(message)
    except (EOFError, OSError):  # the parent is gone
        return
    except Exception as exc:  # an answer that cannot be pickled: a bug
        with contextlib.suppress(Exception):
            conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}"), ""))


def call_in_child(fn: Callable[..., T], *args: Any, deadline: float, name: str = "child") -> T:
    """``fn(*args)`` computed in a child process, which is killed when ``deadline`` (a
    :func:`time.monotonic` time) passes.

    On Linux the child is forked (it starts in milliseconds with everything this process has
    loaded); elsewhere it is spawned (``fn``, ``args`` and the answer must pickle). Standard
    output and error are flushed first, so nothing buffered is written twice.

    Raises
    ------
    DeadlinePassed
        When the deadline passed first (the child was killed).
    KeyboardInterrupt
        On Ctrl-C or SIGTERM (:class:`Terminated`) in this process, after the child was killed;
        also when the child's solver took a Ctrl-C meant for this process.
    BaseException
        What ``fn`` raised (as :func:`portable` carries it), or ``RuntimeError`` when the child
        died without an answer.
    """
    ctx: Any = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    here, there = ctx.Pipe(duplex=False)
    proc = ctx.Process(
        target=_child,
        args=(there, os.getpid(), dies_with_parent_thread(), fn, args),
        name=f"syncguard-{name}",
        daemon=True,
    )
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        with sigint_ignored_by_children():
            proc.start()
        there.close()
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise DeadlinePassed
            ready = wait([here, proc.sentinel], left)
            if here in ready or here.poll():
                try:
                    message: tuple[Any, ...] = here.recv()
                except (EOFError, OSError):
                    message = ("died",)
                break
            if proc.sentinel in ready:
                message = ("died",)
                break
    finally:
        if proc.pid is not None and proc.is_alive():
            proc.kill()
        if proc.pid is not None:
            proc.join(2.0)
        here.close()
    kind = message[0]
    if kind == "answer":
        return message[1]  # type: ignore[no-any-return]
    if kind == "interrupted":
        raise KeyboardInterrupt
    if kind == "error":
        raise message[1]
    raise_if_terminated()
    raise RuntimeError(f"the {name} process died (exit code {proc.exitcode})")


__all__ = [
    "DeadlinePassed",
    "Terminated",
    "call_in_child",
    "dies_with_parent_thread",
    "portable",
    "raise_if_terminated",
    "sigint_ignored_by_children",
    "sigterm_as_interrupt",
    "terminated",
    "worker_started",
]
