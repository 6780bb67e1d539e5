"""Checks on a running Dask cluster (``verify --scheduler ADDRESS``).

The same units as the local worker processes (:mod:`syncguard.verifier.units`): each is
submitted to the cluster as a task that carries the loaded scenario (a cluster's workers need
not see the file), with as many tasks in flight as the cluster has worker threads. The units'
results give the same verdicts and bytes as the local pool for any number of workers.

A cluster's worker cannot be killed from here: a check's budget is kept by the worker itself
(the cooperative deadline every unit has) and by this side, which gives the check ``unknown``
when its budget plus :data:`~syncguard.verifier.isolate.GRACE_SECONDS` has passed and cancels
its tasks; a solver call that overruns finishes on the cluster and its answer is dropped.
Ctrl-C cancels every task and closes the connection before it propagates. Workers should run
one thread each (``dask worker ADDRESS --nthreads 1``): z3 runs one solve per process at a
time here.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any, Generic, TypeVar

from syncguard.model.exceptions import SyncguardError
from syncguard.scenario import Scenario
from syncguard.verifier.isolate import GRACE_SECONDS
from syncguard.verifier.units import (
    Answer,
    CheckFailure,
    Done,
    Jobs,
    JobState,
    Task,
    Unit,
    run_unit,
)

SCHEDULER_ENV = "SYNCGUARD_SCHEDULER"
"""Environment variable with the address of the Dask scheduler ``verify`` uses by default."""

CONNECT_SECONDS = 30.0
"""How long connecting to the scheduler may take."""

_POLL_SECONDS = 0.02
"""How often the tasks in flight are looked at."""

_SCENARIOS: dict[tuple[str, str], Scenario] = {}

J = TypeVar("J")
R = TypeVar("R")


class ClusterError(SyncguardError, ConnectionError):
    """The Dask cluster cannot be used: the package is missing, or the scheduler cannot be
    reached, or it has no worker."""


def remote_unit(unit: Unit) -> Answer | CheckFailure:  # pragma: no cover - runs on a worker
    """A unit run on a cluster's worker; a bug is a :class:`CheckFailure`, never an
    exception the scheduler would retry."""
    try:
        return run_unit(unit, _SCENARIOS)
    except Exception as exc:
        return CheckFailure(f"{type(exc).__name__}: {exc}", traceback.format_exc())


class ClusterPool:
    """Runs checks on the Dask cluster whose scheduler is at ``address``.

    Use as a context manager (it connects on entry and closes the connection on exit).

    Raises
    ------
    ClusterError
        On entry, when ``distributed`` is not installed, the scheduler cannot be reached
        within :data:`CONNECT_SECONDS`, or it has no worker.
    """

    def __init__(self, address: str) -> None:
        self.address = address
        self._client: Any = None

    def __enter__(self) -> ClusterPool:
        try:
            from distributed import Client
        except ImportError as exc:
            raise ClusterError(
                "--scheduler needs the 'distributed' package: pip install 'syncguard[cluster]'"
            ) from exc
        try:
            # a malformed address is refused before a Client exists: a half-built one waits
            # 60 s to close when it is collected, and prints a traceback then
            from distributed.comm.addressing import get_address_host_port

            get_address_host_port(self.address)
        except ValueError as exc:
            raise ClusterError(
                f"--scheduler: not a scheduler address: {self.address!r} ({exc})"
            ) from exc
        try:
            self._client = Client(  # type: ignore[no-untyped-call]
                self.address, timeout=CONNECT_SECONDS, set_as_default=False
            )
        except (OSError, TimeoutError, ValueError) as exc:
            raise ClusterError(f"cannot reach the Dask scheduler at {self.address}: {exc}") from exc
        if not self.threads():
            self.close()
            raise ClusterError(f"the Dask scheduler at {self.address} has no worker")
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._client is not None:
            client, self._client = self._client, None
            client.close()

    @property
    def client(self) -> Any:
        """The connected ``distributed.Client``."""
        assert self._client is not None, "use ClusterPool as a context manager"
        return self._client

    def threads(self) -> int:
        """How many units the cluster runs at once (its workers' threads)."""
        return int(sum(self._client.nthreads().values()))

    def run_all(
        self,
        work: Sequence[tuple[Scenario, Task]],
        *,
        on_start: Callable[[int], None] | None = None,
        on_progress: Callable[[int, int, int], None] | None = None,
        on_done: Callable[[Done], None] | None = None,
    ) -> list[Done]:
        """Check every ``(scenario, task)`` of ``work`` on the cluster, as
        :meth:`~syncguard.verifier.isolate.CheckPool.run_all` does locally (``on_progress``
        is not called: a cluster's tasks report only their answer)."""
        client = self._client
        jobs = Jobs(list(work), ship_scenario=True)
        flying: dict[Any, int] = {}  # future → unit key

        def settle(state: JobState | None, stop: set[int]) -> None:
            for future, key in list(flying.items()):
                if key in stop:
                    del flying[future]
                    jobs.forget(key)
                    future.cancel()
            jobs.record(state, on_done)

        try:
            while not jobs.done():
                slots = 2 * max(1, self.threads())  # one queued behind each: no idle gap
                while jobs.pending and len(flying) < slots:
                    job = jobs.next_job()
                    if job is not None and on_start is not None and jobs.jobs[job].given is None:
                        on_start(job)
                    key, unit = jobs.take(time.monotonic())
                    flying[client.submit(remote_unit, unit, pure=False, retries=0)] = key
                if jobs.done():
                    break
                finished = [f for f in flying if f.done()]
                if not finished:
                    time.sleep(_POLL_SECONDS)  # a short sleep: Ctrl-C is taken at once
                for future in finished:
                    if future not in flying:
                        continue  # cancelled meanwhile
                    key = flying.pop(future)
                    settle(*jobs.answer(key, _answer_of(future)))
                now = time.monotonic()
                for state in jobs.jobs:
                    limit = state.deadline(GRACE_SECONDS)
                    if state.outcome is None and limit is not None and now > limit:
                        settle(*jobs.expire(state.index, now))
        except BaseException:
            for future in flying:
                future.cancel()
            raise
        return jobs.results()


class ClusterRuns(Generic[J, R]):
    """Independent runs of one scenario on the cluster of ``cluster`` (connected), with the
    interface of :class:`~syncguard.verifier.runpool.RunPool` (``estimate --scheduler``).

    Each job is a task ``work(text, path, job)`` that carries the scenario's text (a cluster's
    worker need not see the file; ``work`` parses it once per worker process); tasks are
    submitted in index order, with two in flight per worker thread, and each result is given to
    ``on_result`` with the job's index, in completion order. When ``on_result`` asks to stop,
    or anything is raised here (Ctrl-C above all), every task still in flight is cancelled.
    """

    def __init__(
        self, cluster: ClusterPool, scenario: Scenario, work: Callable[[str, str, J], R]
    ) -> None:
        self._cluster = cluster
        self._scenario = scenario
        self._work = work

    def run(self, grid: Sequence[J], on_result: Callable[[int, R], bool]) -> dict[int, R]:
        """Run the jobs of ``grid``; the results received, by index.

        Raises
        ------
        ClusterError
            If the cluster lost a task or a task raised (a worker died, say).
        """
        client = self._cluster.client
        text, path = self._scenario.text, self._scenario.path
        flying: dict[Any, int] = {}
        results: dict[int, R] = {}
        todo = iter(enumerate(grid))
        exhausted = False
        try:
            while True:
                slots = 2 * max(1, self._cluster.threads())
                while not exhausted and len(flying) < slots:
                    item = next(todo, None)
                    if item is None:
                        exhausted = True
                        break
                    index, job = item
                    future = client.submit(self._work, text, path, job, pure=False, retries=0)
                    flying[future] = index
                if not flying:
                    return results
                finished = [f for f in flying if f.done()]
                if not finished:
                    time.sleep(_POLL_SECONDS)  # a short sleep: Ctrl-C is taken at once
                for future in sorted(finished, key=flying.__getitem__):
                    index = flying.pop(future)
                    if future.status != "finished":
                        raise ClusterError(
                            f"the cluster gave no result for run {index}: {future.status}: "
                            f"{future.exception()!r}"
                        )
                    results[index] = future.result()
                    if on_result(index, results[index]):
                        return results
        finally:
            for future in flying:
                future.cancel()


def _answer_of(future: Any) -> Answer | CheckFailure:
    if future.status != "finished":
        return CheckFailure(f"the cluster lost the task ({future.status})")
    try:
        answer: Answer | CheckFailure = future.result()
    except Exception as exc:  # a worker died, or the task could not be unpickled
        return CheckFailure(f"the cluster gave no answer: {type(exc).__name__}: {exc}")
    return answer


__all__ = ["SCHEDULER_ENV", "ClusterError", "ClusterPool", "ClusterRuns", "remote_unit"]
