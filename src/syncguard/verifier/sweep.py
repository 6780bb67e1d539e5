"""The paper's Fig. 3 experiment: disturbance level vs task time, over many seeded runs.

Each run is ``simulate --random-disturbances LEVEL --seed SEED``: the scenario's planner, and
at every step each agent of the envelope disturbed with probability LEVEL (within the
envelope). A row records the task time, whether the run aborted, and whether Theorem 2's
conditions held in that run (judged by :func:`syncguard.verifier.judge` on the run, from step
0: not excluded by its hypothesis). Runs are independent, so they go to worker processes; the
rows do not depend on how many.

Ctrl-C is never a result: a run interrupted in this process raises ``KeyboardInterrupt`` (𝒪
turns z3's "interrupted from keyboard" back into it), and with workers the parent kills every
worker at once and re-raises it. The workers ignore SIGINT from the moment they start, so a
Ctrl-C sent to the whole process group (what a terminal does) reaches only the parent and no
worker prints a traceback; one that still sees an interrupt (z3 takes SIGINT for itself while
it solves) reports it to the parent instead of a row. SIGTERM stops a sweep the same way
(:mod:`syncguard.verifier.processes`); the workers ignore it too and die with the parent, even
one killed with SIGKILL.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import time
import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess

from syncguard.executor import random_level, run_with
from syncguard.model import Mission
from syncguard.model.properties import PropertySpec
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import load_scenario
from syncguard.verifier.processes import (
    dies_with_parent_thread,
    portable,
    raise_if_terminated,
    sigint_ignored_by_children,
    worker_started,
)
from syncguard.verifier.properties import judge

COLUMNS = ("seed", "level", "task_time", "aborted", "conditions_held", "disturbances", "recoveries")


@dataclass(frozen=True)
class SweepRow:
    """One seeded run at one disturbance level."""

    seed: int
    level: float
    task_time: int | None
    aborted: bool
    conditions_held: bool
    disturbances: int
    recoveries: int

    def csv_cells(self) -> list[str]:
        return [
            str(self.seed),
            f"{self.level:g}",
            "" if self.task_time is None else str(self.task_time),
            str(self.aborted).lower(),
            str(self.conditions_held).lower(),
            str(self.disturbances),
            str(self.recoveries),
        ]


_PLANNERS: weakref.WeakKeyDictionary[Mission, CachingPlanner] = weakref.WeakKeyDictionary()


def run_one(mission: Mission, level: float, seed: int) -> SweepRow:
    """One run of the sweep. Planner answers are cached per mission within a process: every
    run asks the same first question, and 𝒪 is a function of its problem."""
    planner = _PLANNERS.get(mission)
    if planner is None:
        planner = _PLANNERS[mission] = CachingPlanner(mission)
    result = run_with(mission, planner, random_level(level, seed))
    verdict = judge(mission, PropertySpec("theorem2"), result.records, final=True)
    return SweepRow(
        seed=seed,
        level=level,
        task_time=result.outcome.task_time,
        aborted=result.outcome.aborted,
        conditions_held=verdict.kind != "excluded",
        disturbances=sum(len(r.disturbances) for r in result.records),
        recoveries=sum(len(r.recoveries) for r in result.records),
    )


_MISSION: Mission | None = None


def _init_worker(path: str) -> None:
    global _MISSION
    _MISSION = load_scenario(path).mission


def _work(job: tuple[float, int]) -> SweepRow:
    assert _MISSION is not None
    return run_one(_MISSION, *job)


def sweep(
    path: str,
    levels: Sequence[float],
    seeds: Iterable[int],
    *,
    jobs: int = 1,
    on_row: Callable[[SweepRow], None] | None = None,
) -> list[SweepRow]:
    """Every (level, seed) run of the scenario at ``path``, in level-then-seed order.

    Parameters
    ----------
    jobs
        Worker processes (1: run in this process).
    on_row
        Called as each run finishes (for progress), in completion order.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, after every worker was killed (no row is returned, none is "aborted").
    """
    grid = [(level, seed) for level in levels for seed in seeds]
    if jobs <= 1 or len(grid) <= 1:
        _init_worker(path)
        rows: list[SweepRow] = []
        for job in grid:
            row = _work(job)
            rows.append(row)
            if on_row is not None:
                on_row(row)
        return rows
    return _Pool(path, min(jobs, len(grid))).run(grid, on_row)


_STOP_SECONDS = 2.0
"""How long idle workers are given to exit by themselves once the sweep is done."""


def _sweep_worker(
    conn: Connection, path: str, parent: int, pdeathsig: bool
) -> None:  # pragma: no cover - a child process
    """A worker: load the scenario, then run each ``(index, level, seed)`` it is sent and send
    back ``("row", index, row)``, ``("interrupted", index)`` or ``("error", index, exc)``;
    ``None`` (or a closed pipe) ends it. It ignores SIGINT and SIGTERM (the parent handles
    both and kills its workers) and dies with its parent."""
    worker_started(parent, pdeathsig=pdeathsig)
    try:
        _init_worker(path)
    except BaseException as exc:
        conn.send(("error", -1, portable(exc)))
        return
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        index, level, seed = job
        try:
            message: tuple[object, ...] = ("row", index, _work((level, seed)))
        except KeyboardInterrupt:  # z3 took a SIGINT meant for the parent
            message = ("interrupted", index)
        except BaseException as exc:
            message = ("error", index, portable(exc))
        try:
            conn.send(message)
        except (EOFError, OSError):  # the parent is gone
            return


class _Pool:
    """``jobs`` worker processes (spawn context) that run the grid's jobs in order, handed to
    whichever worker is free; any exception in the parent (``KeyboardInterrupt`` above all, or
    one raised by ``on_row``) kills every worker before it propagates."""

    def __init__(self, path: str, jobs: int) -> None:
        self._path = path
        self._jobs = jobs
        self._workers: list[tuple[BaseProcess, Connection]] = []

    def run(
        self, grid: list[tuple[float, int]], on_row: Callable[[SweepRow], None] | None
    ) -> list[SweepRow]:
        try:
            rows = self._run(grid, on_row)
        except BaseException:
            self._kill()
            raise
        self._close()
        return rows

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        with sigint_ignored_by_children():
            for _ in range(self._jobs):
                here, there = ctx.Pipe()
                args = (there, self._path, os.getpid(), dies_with_parent_thread())
                proc = ctx.Process(target=_sweep_worker, args=args, daemon=True)
                self._workers.append((proc, here))  # before the start: killed if it fails
                proc.start()
                there.close()

    def _run(
        self, grid: list[tuple[float, int]], on_row: Callable[[SweepRow], None] | None
    ) -> list[SweepRow]:
        self._start()
        rows: list[SweepRow | None] = [None] * len(grid)
        todo = iter(enumerate(grid))
        procs = {conn: proc for proc, conn in self._workers}
        busy: set[Connection] = set()

        def hand(conn: Connection) -> None:
            job = next(todo, None)
            if job is None:
                with contextlib.suppress(OSError):
                    conn.send(None)  # nothing left: exit
                return
            index, (level, seed) = job
            conn.send((index, level, seed))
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
                    raise RuntimeError(f"a sweep worker died (exit code {proc.exitcode})") from None
                kind, index = message[0], message[1]
                if kind == "interrupted":
                    raise KeyboardInterrupt
                if kind == "error":
                    raise message[2]
                rows[index] = message[2]
                if on_row is not None:
                    on_row(message[2])
                hand(ready)
        assert all(row is not None for row in rows)
        return [row for row in rows if row is not None]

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
