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

import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from syncguard.executor import random_level, run_with
from syncguard.model import Mission
from syncguard.model.properties import PropertySpec
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import load_scenario
from syncguard.verifier.properties import judge
from syncguard.verifier.runpool import RunPool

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

    def got(_index: int, row: SweepRow) -> bool:
        if on_row is not None:
            on_row(row)
        return False

    rows_by_index = RunPool(path, min(jobs, len(grid)), _init_worker, _work).run(grid, got)
    return [rows_by_index[i] for i in range(len(grid))]
