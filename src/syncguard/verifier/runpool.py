"""Worker processes for independent runs of one scenario (``sweep``, ``estimate``).

Each worker loads the scenario once (``init(path)``) and then runs the jobs it is sent
(``work(job)``); jobs are handed out in list order to whichever worker is free, and each result
is given to the caller with the job's index, in completion order. The caller may stop early
(``on_result`` returns ``True``): no further job is handed out and every worker is killed. What
the caller makes of the results must not depend on their completion order (``estimate`` reads
them in index order), so nothing depends on the number of workers.

Ctrl-C is never a result: the workers ignore SIGINT from the moment they start, so a Ctrl-C
sent to the whole process group (what a terminal does) reaches only the parent, which kills
every worker at once and re-raises it; a worker that still sees an interrupt (z3 takes SIGINT
for itself while it solves) reports it to the parent instead of a result. SIGTERM stops the
pool the same way (:mod:`syncguard.verifier.processes`); the workers ignore it too and die with
the parent, even one killed with SIGKILL.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any, Generic, TypeVar

from syncguard.verifier.processes import (
    dies_with_parent_thread,
    portable,
    raise_if_terminated,
    sigint_ignored_by_children,
    worker_started,
)

J = TypeVar("J")
R = TypeVar("R")

_STOP_SECONDS = 2.0
"""How long idle workers are given to exit by themselves once the runs are done."""


def _run_worker(
    conn: Connection,
    path: str,
    parent: int,
    pdeathsig: bool,
    init: Callable[[str], None],
    work: Callable[[Any], Any],
) -> None:  # pragma: no cover - a child process
    """A worker: ``init(path)``, then run each ``(index, job)`` it is sent and send back
    ``("result", index, work(job))``, ``("interrupted", index)`` or ``("error", index, exc)``;
    ``None`` (or a closed pipe) ends it. It ignores SIGINT and SIGTERM (the parent handles
    both and kills its workers) and dies with its parent."""
    worker_started(parent, pdeathsig=pdeathsig)
    try:
        init(path)
    except BaseException as exc:
        conn.send(("error", -1, portable(exc)))
        return
    while True:
        try:
            message_in = conn.recv()
        except (EOFError, OSError):
            return
        if message_in is None:
            return
        index, job = message_in
        try:
            message: tuple[object, ...] = ("result", index, work(job))
        except KeyboardInterrupt:  # z3 took a SIGINT meant for the parent
            message = ("interrupted", index)
        except BaseException as exc:
            message = ("error", index, portable(exc))
        try:
            conn.send(message)
        except (EOFError, OSError):  # the parent is gone
            return


class RunPool(Generic[J, R]):
    """``jobs`` worker processes (spawn context). ``init`` and ``work`` must be module-level
    functions (they are sent to the workers by reference); any exception in the parent
    (``KeyboardInterrupt`` above all, or one raised by ``on_result``) kills every worker before
    it propagates."""

    def __init__(
        self,
        path: str,
        jobs: int,
        init: Callable[[str], None],
        work: Callable[[J], R],
    ) -> None:
        self._path = path
        self._jobs = jobs
        self._init = init
        self._work = work
        self._workers: list[tuple[BaseProcess, Connection]] = []

    def run(self, grid: Sequence[J], on_result: Callable[[int, R], bool]) -> dict[int, R]:
        """Run the jobs of ``grid``; returns the results received, by index (all of them,
        unless ``on_result`` asked to stop).

        Raises
        ------
        KeyboardInterrupt
            On Ctrl-C, after every worker was killed.
        RuntimeError
            If a worker died.
        """
        try:
            results = self._run(grid, on_result)
        except BaseException:
            self._kill()
            raise
        self._close()
        return results

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        with sigint_ignored_by_children():
            for _ in range(self._jobs):
                here, there = ctx.Pipe()
                args = (
                    there,
                    self._path,
                    os.getpid(),
                    dies_with_parent_thread(),
                    self._init,
                    self._work,
                )
                proc = ctx.Process(target=_run_worker, args=args, daemon=True)
                self._workers.append((proc, here))  # before the start: killed if it fails
                proc.start()
                there.close()

    def _run(self, grid: Sequence[J], on_result: Callable[[int, R], bool]) -> dict[int, R]:
        self._start()
        results: dict[int, R] = {}
        todo = iter(enumerate(grid))
        procs = {conn: proc for proc, conn in self._workers}
        busy: set[Connection] = set()
        stopped = False

        def hand(conn: Connection) -> None:
            job = None if stopped else next(todo, None)
            if job is None:
                with contextlib.suppress(OSError):
                    conn.send(None)  # nothing left: exit
                return
            conn.send(job)
            busy.add(conn)

        for conn in procs:
            hand(conn)
        while busy:
            for ready in wait(list(busy)):
                assert isinstance(ready, Connection)
                busy.discard(ready)
                try:
                    message = ready.recv()
                except (EOFError, OSError):
                    proc = procs[ready]
                    proc.join(1.0)
                    raise_if_terminated()  # killed by the SIGTERM that stops this process
                    raise RuntimeError(f"a worker died (exit code {proc.exitcode})") from None
                kind, index = message[0], message[1]
                if kind == "interrupted":
                    raise KeyboardInterrupt
                if kind == "error":
                    raise message[2]
                results[index] = message[2]
                if on_result(index, message[2]):
                    stopped = True
                    self._kill()  # the runs still going are not needed
                    return results
                hand(ready)
        return results

    def _close(self) -> None:
        """Wait a moment for the workers (each was told to exit), then kill what is left."""
        until = time.monotonic() + _STOP_SECONDS
        for proc, _ in self._workers:
            proc.join(max(0.0, until - time.monotonic()))
        self._kill()

    def _kill(self) -> None:
        """Kill every worker at once (all signals first, then the joins)."""
        workers, self._workers = self._workers, []
        for proc, _ in workers:
            if proc.pid is not None and proc.is_alive():
                proc.kill()
        for proc, conn in workers:
            if proc.pid is not None:
                proc.join(2.0)
            conn.close()
