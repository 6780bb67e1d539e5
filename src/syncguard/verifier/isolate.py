"""Checks run in a child process, so a budget is a hard stop and Ctrl-C is prompt.

z3 can overrun its own timeouts, and a long solver call does not return to Python to notice
a ``KeyboardInterrupt``. :class:`IsolatedChecker` therefore runs each
:func:`~syncguard.verifier.check` in a worker process (``multiprocessing``, spawn context:
nothing of the parent's state is inherited), waits for it with a deadline, and kills the
worker when the deadline passes (the verdict is then ``unknown``, "budget of S s exhausted")
or when the parent is interrupted (the ``KeyboardInterrupt`` is re-raised after the kill,
never turned into a verdict). A killed worker is replaced by a fresh one for the next check;
one that survives is reused, so a scenario is loaded once per worker and the import of z3 is
paid once.

The deadline is ``S`` + :data:`GRACE_SECONDS` after the check is handed to the worker, so
loading the scenario in the worker, planning τ^0, the search and the answer are all inside the
budget ``S``; the worker's own cooperative deadline is what is left of ``S`` after loading.
Starting a worker is not inside it (bounded by :data:`START_SECONDS` instead).

Test-only hook: when the environment variable ``SYNCGUARD_TEST_SLEEP`` is set to a number of
seconds, the worker sleeps that long (without looking at any budget, like a solver call that
overruns) before each check. The tests of the hard stop and of Ctrl-C use it; nothing else does.
"""

from __future__ import annotations

import contextlib
import os
import signal
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any

from syncguard.scenario import CheckEntry, Scenario, load_scenario
from syncguard.verifier.check import check
from syncguard.verifier.properties import planned_by
from syncguard.verifier.search import SearchCounts
from syncguard.verifier.verdict import CheckContext, Coverage, Verdict

TEST_SLEEP_ENV = "SYNCGUARD_TEST_SLEEP"
"""Environment variable of the test-only sleep hook (seconds, in the worker, before a check)."""

GRACE_SECONDS = 0.5
"""How long after its budget (counted from the hand-over of the check to the worker) a check
may still answer by itself before the worker is killed (docs/verify.md states it)."""

START_SECONDS = 120.0
"""How long a new worker may take to start (import syncguard and z3); not part of a check's
budget, and past it the check fails as an internal error."""

_POLL = 0.05


@dataclass(frozen=True)
class Task:
    """One check for the worker: the scenario file (with the hash the parent loaded), the
    ``check:`` entry, and the budget."""

    path: str
    sha256: str
    entry: CheckEntry
    budget_seconds: float | None = None


@dataclass(frozen=True)
class CheckFailure:
    """A check that gave no verdict because of a bug (an exception in the worker, or the worker
    died). Never a verdict: the command reports it as an internal error."""

    message: str
    details: str = ""
    seconds: float = 0.0


Progress = Callable[[int, int], None]
"""Called with (runs covered, states explored) while a check runs."""


def _worker(conn: Connection) -> None:  # pragma: no cover - runs in the child process
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and kills us
    scenarios: dict[tuple[str, str], Scenario] = {}
    conn.send(("ready",))
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        received = time.monotonic()
        try:
            conn.send(("verdict", _run_task(conn, task, scenarios, received)))
        except BaseException as exc:
            conn.send(("error", f"{type(exc).__name__}: {exc}", traceback.format_exc()))


def _run_task(
    conn: Connection, task: Task, scenarios: dict[tuple[str, str], Scenario], received: float
) -> Verdict:  # pragma: no cover - runs in the child process
    """Load (or reuse) the scenario and check the task. The check's own budget is what is left
    of ``task.budget_seconds`` since the task was ``received``: loading counts too."""
    sleep = os.environ.get(TEST_SLEEP_ENV)
    if sleep:
        time.sleep(float(sleep))
    key = (task.path, task.sha256)
    scenario = scenarios.get(key)
    if scenario is None:
        scenario = load_scenario(task.path)
        if scenario.sha256 != task.sha256:
            raise RuntimeError(f"{task.path} changed while it was being verified")
        scenarios.clear()
        scenarios[key] = scenario
    budget = task.budget_seconds
    if budget is not None and time.monotonic() - received >= budget:
        return budget_verdict(scenario, task, time.monotonic() - received)
    last = [0.0]

    def progress(counts: SearchCounts) -> None:
        now = time.monotonic()
        if now - last[0] >= 0.2:
            last[0] = now
            conn.send(("progress", counts.runs, counts.states))

    return check(
        scenario,
        task.entry.spec,
        budget_seconds=budget,
        on_progress=progress,
        expect=task.entry.expect,
        location=task.entry.location,
        started=received,  # loading counts against the budget too
    )


def budget_verdict(scenario: Scenario, task: Task, seconds: float) -> Verdict:
    """The ``unknown`` verdict of a check that was stopped when its budget ran out."""
    entry = task.entry
    mission = planned_by(scenario.mission, entry.spec.algorithm)
    ctx = CheckContext.of(
        scenario, entry.spec, mission, expect=entry.expect, location=entry.location
    )
    reason = f"budget of {task.budget_seconds:g} s exhausted"
    return Verdict(ctx, "unknown", reason, Coverage("explicit", complete=False), seconds=seconds)


class IsolatedChecker:
    """Runs checks in a worker process with hard time budgets.

    Use as a context manager; :meth:`run` checks one task. ``KeyboardInterrupt`` while a check
    runs kills the worker and propagates.
    """

    def __init__(self) -> None:
        import multiprocessing

        self._ctx = multiprocessing.get_context("spawn")
        self._proc: BaseProcess | None = None
        self._conn: Connection | None = None

    def __enter__(self) -> IsolatedChecker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop the worker (politely if it is idle)."""
        if self._conn is not None and self._proc is not None and self._proc.is_alive():
            with contextlib.suppress(OSError):
                self._conn.send(None)
            self._proc.join(0.5)
        self.kill()

    def kill(self) -> None:
        """Kill the worker at once (if any)."""
        proc, conn = self._proc, self._conn
        self._proc = self._conn = None
        if proc is not None and proc.pid is not None:
            if proc.is_alive():
                proc.kill()
            proc.join(2.0)
        if conn is not None:
            conn.close()

    def _start(self) -> Connection:
        if self._conn is not None and self._proc is not None and self._proc.is_alive():
            return self._conn
        self.kill()
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker, args=(child,), daemon=True, name="syncguard-check")
        self._proc, self._conn = proc, parent
        try:
            proc.start()
            child.close()
            deadline = time.monotonic() + START_SECONDS
            while not parent.poll(_POLL):
                if not proc.is_alive() or time.monotonic() > deadline:
                    raise RuntimeError(f"the checking process did not start (exit {proc.exitcode})")
            parent.recv()
        except (EOFError, OSError) as exc:
            self.kill()
            raise RuntimeError(f"the checking process did not start ({exc!r})") from exc
        except BaseException:
            self.kill()
            raise
        return parent

    def run(
        self, scenario: Scenario, task: Task, on_progress: Progress | None = None
    ) -> Verdict | CheckFailure:
        """Check ``task`` (of the loaded ``scenario``) in the worker.

        A new worker is started first if needed (up to :data:`START_SECONDS`, outside the
        budget); from the moment the task is handed to it, the check has
        ``task.budget_seconds`` (if set) plus :data:`GRACE_SECONDS` before the worker is killed.

        Returns
        -------
        Verdict | CheckFailure
            The verdict (``unknown`` if the budget ran out), or the failure of a buggy check.
        """
        try:
            conn = self._start()
        except RuntimeError as exc:
            return CheckFailure(str(exc))
        # the budget runs from the hand-over: loading in the worker, τ^0, the search and the
        # answer are all inside it (the worker's own start-up above is not)
        start = time.monotonic()
        deadline = None
        if task.budget_seconds is not None:
            deadline = start + task.budget_seconds + GRACE_SECONDS
        try:
            conn.send(task)
            while True:
                if deadline is not None and time.monotonic() > deadline:
                    self.kill()
                    return budget_verdict(scenario, task, time.monotonic() - start)
                wait = _POLL
                if deadline is not None:
                    wait = min(_POLL, max(0.0, deadline - time.monotonic()))
                if conn.poll(wait):
                    try:
                        message: tuple[Any, ...] = conn.recv()
                    except (EOFError, OSError):
                        return self._died(start)
                    kind = message[0]
                    if kind == "progress":
                        if on_progress is not None:
                            on_progress(int(message[1]), int(message[2]))
                        continue
                    if kind == "verdict":
                        verdict: Verdict = message[1]
                        return verdict
                    return CheckFailure(str(message[1]), str(message[2]), time.monotonic() - start)
                assert self._proc is not None
                if not self._proc.is_alive():
                    return self._died(start)
        except BaseException:
            self.kill()
            raise

    def _died(self, start: float) -> CheckFailure:
        code = None if self._proc is None else self._proc.exitcode
        self.kill()
        return CheckFailure(
            f"the checking process died (exit code {code})", seconds=time.monotonic() - start
        )


__all__ = [
    "GRACE_SECONDS",
    "TEST_SLEEP_ENV",
    "CheckFailure",
    "IsolatedChecker",
    "Task",
    "budget_verdict",
]
