"""Checks run in child processes, so a budget is a hard stop and Ctrl-C is prompt.

z3 can overrun its own timeouts, and a long solver call does not return to Python to notice
a ``KeyboardInterrupt``. :class:`CheckPool` therefore runs each
:func:`~syncguard.verifier.check` in one of N worker processes (``multiprocessing``, spawn
context: nothing of the parent's state is inherited), waits for them with deadlines in one
event loop of the calling thread, and kills a worker when its check's deadline passes (the
verdict is then ``unknown``, "budget of S s exhausted") or every worker when the parent is
interrupted (the ``KeyboardInterrupt``, or the
:class:`~syncguard.verifier.processes.Terminated` of a SIGTERM, is re-raised after the kills,
never turned into a verdict). Workers ignore SIGINT and SIGTERM and die with the parent, even
one killed with SIGKILL (:func:`~syncguard.verifier.processes.worker_started`). A killed
worker is replaced by a fresh one for the next check; one that survives is reused, so a
scenario is loaded once per worker and the import of z3 is paid once per worker.
:class:`IsolatedChecker` is the pool of one worker, one check at a time.

What the workers run are units (:mod:`syncguard.verifier.units`): a check's first unit, then
the subtrees of its search, so one check uses every worker; the units' results give the same
verdict and bytes whatever the number of workers.

The deadline of a check is ``S`` + :data:`GRACE_SECONDS` after the check is handed to its
worker, so loading the scenario in the worker, planning τ^0, the search and the answer are all
inside the budget ``S``; the worker's own cooperative deadline is what is left of ``S`` after
loading. Starting a worker is not inside it (bounded by :data:`START_SECONDS` instead).

Test-only hook: when the environment variable ``SYNCGUARD_TEST_SLEEP`` is set to a number of
seconds, the worker sleeps that long (without looking at any budget, like a solver call that
overruns) before each check. The tests of the hard stop and of Ctrl-C use it; nothing else does.
"""

from __future__ import annotations

import contextlib
import os
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection, wait
from multiprocessing.context import SpawnContext
from multiprocessing.process import BaseProcess
from typing import Any, Self

from syncguard.scenario import Scenario
from syncguard.verifier.processes import (
    dies_with_parent_thread,
    raise_if_terminated,
    sigint_ignored_by_children,
    worker_started,
)
from syncguard.verifier.search import SearchCounts
from syncguard.verifier.units import (
    TEST_SLEEP_ENV,
    CheckFailure,
    Done,
    Jobs,
    JobState,
    Outcome,
    Task,
    budget_verdict,
    run_unit,
)

GRACE_SECONDS = 0.5
"""How long after its budget (counted from the hand-over of the check to the worker) a check
may still answer by itself before the worker is killed (docs/verify.md states it)."""

START_SECONDS = 120.0
"""How long a new worker may take to start (import syncguard and z3); not part of a check's
budget, and past it the check fails as an internal error."""

_STOP_SECONDS = 0.5
"""How long idle workers are given to exit by themselves when the pool is closed."""


Progress = Callable[[int, int], None]
"""Called with (runs covered, states explored) while a check runs."""


def available_cpus() -> int:
    """The number of CPUs this process may run on (its affinity mask where the system has
    one, else every CPU): the default number of workers."""
    if hasattr(os, "sched_getaffinity"):
        with contextlib.suppress(OSError):
            return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def _worker(
    conn: Connection, parent: int, pdeathsig: bool
) -> None:  # pragma: no cover - runs in the child process
    worker_started(parent, pdeathsig=pdeathsig)  # the parent handles Ctrl-C and SIGTERM
    scenarios: dict[tuple[str, str], Scenario] = {}
    conn.send(("ready",))
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        key, unit = message
        last = [0.0]

        def progress(counts: SearchCounts, key: int = key, last: list[float] = last) -> None:
            now = time.monotonic()
            if now - last[0] >= 0.2:
                last[0] = now
                conn.send(("progress", key, counts.runs, counts.states))

        try:
            conn.send(("answer", key, run_unit(unit, scenarios, progress)))
        except BaseException as exc:
            conn.send(("error", key, f"{type(exc).__name__}: {exc}", traceback.format_exc()))


class _Worker:
    """One worker process, its pipe, and the unit it runs (if any)."""

    def __init__(self, proc: BaseProcess, conn: Connection) -> None:
        self.proc = proc
        self.conn = conn
        self.start_deadline = time.monotonic() + START_SECONDS
        self.ready = False
        self.unit: int | None = None
        """The key of the unit it runs."""
        self.job: int | None = None
        """The check of that unit."""

    def next_deadline(self, jobs: Jobs) -> float | None:
        """When the loop must look at this worker even if it says nothing."""
        if not self.ready:
            return self.start_deadline
        if self.job is None:
            return None
        return jobs.jobs[self.job].deadline(GRACE_SECONDS)


class CheckPool:
    """Runs checks in up to ``jobs`` worker processes with hard time budgets per check.

    Use as a context manager; :meth:`run_all` checks a list of tasks: their units
    (:class:`~syncguard.verifier.units.Jobs`) go to whichever worker is free, in order.
    Workers that survive are kept for the next :meth:`run_all` and stopped by
    :meth:`close`. ``KeyboardInterrupt`` (or any exception, e.g. raised by a callback) while
    checks run kills every worker and propagates.

    Parameters
    ----------
    jobs
        The most worker processes running at once (at least 1).
    """

    def __init__(self, jobs: int = 1) -> None:
        import multiprocessing

        if jobs < 1:
            raise ValueError(f"a pool needs at least one worker, not {jobs}")
        self.jobs = jobs
        self._ctx: SpawnContext = multiprocessing.get_context("spawn")
        self._workers: list[_Worker] = []

    def __enter__(self) -> Self:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:  # interrupted or failed: no polite wait for workers that may be busy
            self.kill()

    def close(self) -> None:
        """Stop the workers: idle ones are asked to exit and given a moment, then every one
        still running is killed."""
        for w in self._workers:
            if w.unit is None and w.proc.is_alive():
                with contextlib.suppress(OSError):
                    w.conn.send(None)
        until = time.monotonic() + _STOP_SECONDS
        for w in self._workers:
            w.proc.join(max(0.0, until - time.monotonic()))
        self.kill()

    def kill(self) -> None:
        """Kill every worker at once (all signals first, then the joins)."""
        workers, self._workers = self._workers, []
        for w in workers:
            if w.proc.pid is not None and w.proc.is_alive():
                w.proc.kill()
        for w in workers:
            self._reap(w)

    @staticmethod
    def _reap(w: _Worker) -> None:
        if w.proc.pid is not None:
            if w.proc.is_alive():
                w.proc.kill()
            w.proc.join(2.0)
        w.conn.close()

    def _drop(self, w: _Worker) -> int | None:
        """Kill and forget worker ``w``; its exit code before the kill (``None`` if it was
        still running)."""
        code = w.proc.exitcode
        self._workers.remove(w)
        self._reap(w)
        return code

    def _spawn(self) -> _Worker | str:
        """Start a worker (it says ``ready`` when it has imported everything); or the reason
        it could not be started."""
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(
            target=_worker,
            args=(child, os.getpid(), dies_with_parent_thread()),
            daemon=True,
            name="syncguard-check",
        )
        with sigint_ignored_by_children():
            try:
                proc.start()
            except OSError as exc:
                parent.close()
                child.close()
                return f"the checking process did not start ({exc!r})"
            child.close()
            w = _Worker(proc, parent)
            self._workers.append(w)  # recorded before a pending Ctrl-C is raised
        return w

    def run_all(
        self,
        work: Sequence[tuple[Scenario, Task]],
        *,
        on_start: Callable[[int], None] | None = None,
        on_progress: Callable[[int, int, int], None] | None = None,
        on_done: Callable[[Done], None] | None = None,
    ) -> list[Done]:
        """Check every ``(scenario, task)`` of ``work`` (``task`` of the loaded ``scenario``).

        The checks' units are given out in order (a check's subtrees before later checks),
        each to a free worker, or to a new one while fewer than :attr:`jobs` run (its
        start-up, up to :data:`START_SECONDS`, is outside the budget). From the moment a
        check's first unit is handed to a worker, the check has ``task.budget_seconds`` (if
        set) plus :data:`GRACE_SECONDS` before the workers running its units are killed; a
        killed or dead worker is replaced for the next unit. When a check's outcome is known,
        workers still running units of it that are no longer needed are killed.

        Parameters
        ----------
        work
            The checks, in the order they are given out.
        on_start
            Called with a check's index when it is first given a worker.
        on_progress
            Called with (index, runs covered, states explored) while a check runs.
        on_done
            Called with each finished check, in the order they finish.

        Returns
        -------
        list[Done]
            The finished checks in the order of ``work``.
        """
        jobs = Jobs(list(work))

        def settle(state: JobState | None, stop: set[int]) -> None:
            for w in list(self._workers):
                if w.unit is not None and w.unit in stop:
                    jobs.forget(w.unit)
                    self._drop(w)
            jobs.record(state, on_done)

        def hand_over(w: _Worker) -> None:
            job = jobs.next_job()
            if job is None:
                return
            if on_start is not None and jobs.jobs[job].given is None:
                on_start(job)
            key, unit = jobs.take(time.monotonic())
            w.unit, w.job = key, unit.job
            try:
                w.conn.send((key, unit))
            except OSError:
                died(w)

        def failed(w: _Worker, failure: CheckFailure) -> None:
            key = w.unit
            w.unit = w.job = None
            if key is not None:
                settle(*jobs.fail(key, failure))

        def died(w: _Worker) -> None:
            w.proc.join(0.5)  # its pipe may close before it is reaped: wait for its exit code
            raise_if_terminated()  # killed by the SIGTERM that stops this process: no failure
            code = self._drop(w)
            if not w.ready:
                self._start_failed(
                    jobs, f"the checking process did not start (exit {code})", settle
                )
            elif w.unit is not None:
                failed(w, CheckFailure(f"the checking process died (exit code {code})"))

        def give_out() -> None:
            for w in list(self._workers):
                if w.ready and w.unit is None and jobs.pending:
                    if not w.proc.is_alive():  # died while idle
                        self._drop(w)
                        continue
                    hand_over(w)
            starting = sum(1 for w in self._workers if not w.ready)
            while jobs.pending and starting < jobs.waiting() and len(self._workers) < self.jobs:
                job = jobs.next_job()
                if job is not None and on_start is not None and jobs.jobs[job].given is None:
                    on_start(job)
                    jobs.given_at(job, time.monotonic())
                spawned = self._spawn()
                if isinstance(spawned, str):
                    self._start_failed(jobs, spawned, settle)
                    break
                starting += 1

        def receive(w: _Worker) -> None:
            try:
                message: tuple[Any, ...] = w.conn.recv()
            except (EOFError, OSError):
                died(w)
                return
            kind = message[0]
            if kind == "ready":
                w.ready = True
                hand_over(w)
                return
            if w.unit is None or message[1] != w.unit:
                return  # nothing is expected of an idle worker
            if kind == "progress":
                total = jobs.progress(w.unit, int(message[2]), int(message[3]))
                if total is not None and on_progress is not None:
                    on_progress(*total)
                return
            key = w.unit
            w.unit = w.job = None
            if kind == "answer":
                settle(*jobs.answer(key, message[2]))
            else:
                failure = CheckFailure(str(message[2]), str(message[3]))
                settle(*jobs.fail(key, failure))

        def overdue(w: _Worker, now: float) -> None:
            limit = w.next_deadline(jobs)
            if limit is None or now <= limit:
                return
            if not w.ready:
                code = self._drop(w)
                self._start_failed(
                    jobs, f"the checking process did not start (exit {code})", settle
                )
            elif w.job is not None:
                settle(*jobs.expire(w.job, now))

        try:
            while not jobs.done():
                give_out()
                if jobs.done():
                    break
                if not self._workers:
                    continue  # a start failed: give_out fails the next check or starts again
                limits = [t for w in self._workers if (t := w.next_deadline(jobs)) is not None]
                timeout = None if not limits else max(0.0, min(limits) - time.monotonic())
                waiting: list[Any] = [w.conn for w in self._workers]
                waiting += [w.proc.sentinel for w in self._workers]
                ready = set(wait(waiting, timeout))
                for w in list(self._workers):
                    if w not in self._workers:
                        continue  # dropped meanwhile
                    if w.conn in ready:
                        receive(w)
                    elif w.proc.sentinel in ready and not w.conn.poll():
                        died(w)
                now = time.monotonic()
                for w in list(self._workers):
                    if w in self._workers:
                        overdue(w, now)
        except BaseException:
            self.kill()
            raise
        return jobs.results()

    def _start_failed(
        self,
        jobs: Jobs,
        reason: str,
        settle: Callable[[JobState | None, set[int]], None],
    ) -> None:
        """A worker could not start: the next check waiting for one fails (when no worker is
        left to take it), so a machine that cannot start workers ends the run."""
        if any(w.ready for w in self._workers):
            return
        job = jobs.next_job()
        if job is None:
            return
        settle(*jobs.abandon(job, CheckFailure(reason)))


class IsolatedChecker(CheckPool):
    """Runs checks one at a time in a worker process with hard time budgets: the pool of one
    worker.

    Use as a context manager; :meth:`run` checks one task. ``KeyboardInterrupt`` while a check
    runs kills the worker and propagates.
    """

    def __init__(self) -> None:
        super().__init__(1)

    @property
    def _proc(self) -> BaseProcess | None:
        """The worker process, if one is running (the tests look at it)."""
        return self._workers[0].proc if self._workers else None

    def run(self, scenario: Scenario, task: Task, on_progress: Progress | None = None) -> Outcome:
        """Check ``task`` (of the loaded ``scenario``) in the worker.

        A new worker is started first if needed (up to :data:`START_SECONDS`, outside the
        budget); from the moment the task is handed to it, the check has
        ``task.budget_seconds`` (if set) plus :data:`GRACE_SECONDS` before the worker is killed.

        Returns
        -------
        Verdict | CheckFailure
            The verdict (``unknown`` if the budget ran out), or the failure of a buggy check.
        """

        def progress(_index: int, runs: int, states: int) -> None:
            if on_progress is not None:
                on_progress(runs, states)

        return self.run_all([(scenario, task)], on_progress=progress)[0].outcome


__all__ = [
    "GRACE_SECONDS",
    "TEST_SLEEP_ENV",
    "CheckFailure",
    "CheckPool",
    "Done",
    "IsolatedChecker",
    "Outcome",
    "Task",
    "available_cpus",
    "budget_verdict",
]
