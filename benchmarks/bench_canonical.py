"""The cost of 𝒪's canonical plan: per call, ``solve(..., canonical=True)`` (the default)
against ``canonical=False`` (whichever optimal plan z3 finds first), in the same run.

Two measurements on the planner families of ``benchmarks/bench_planner.py``:

- the step-0 call (τ^0, no hint), repeated ``--repeat`` times each way, medians;
- a whole replanning run (random disturbances at level 0.1, seed 0): median and total seconds
  per planner call (most calls answer from the previous plan, the hint).

Each measurement runs in its own process with a time limit.

    .venv/bin/python -m benchmarks.bench_canonical                # the quick families
    .venv/bin/python -m benchmarks.bench_canonical --only 0 1 2 3 --repeat 3
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import statistics
import sys
import time
from typing import Any

from benchmarks.bench_planner import FAMILIES, QUICK, _isolated, _label


def _first_call_job(spec: tuple[int, int, int, int, bool], canonical: bool, q: Any) -> None:
    from benchmarks.instances import grid_mission, initial_problem
    from syncguard.planner import Solution
    from syncguard.planner.oracle import solve

    size, agents, horizon, sites, energy = spec
    problem = initial_problem(grid_mission(size, agents, horizon, sites, energy=energy, seed=0))
    t0 = time.perf_counter()
    result = solve(problem, canonical=canonical)
    wall = time.perf_counter() - t0
    moves = None
    if isinstance(result, Solution):
        moves = sum(
            a.at(t).node != a.at(t + 1).node
            for a in result.plan.plans
            for t in range(a.start, a.end)
        )
    q.put(
        {
            "wall_s": wall,
            "calls": result.stats.solver_calls,
            "value": result.value if isinstance(result, Solution) else None,
            "moves": moves,
        }
    )


def _run_job(spec: tuple[int, int, int, int, bool], canonical: bool, q: Any) -> None:
    import functools

    import syncguard.planner.planner as planner_module
    from benchmarks.instances import grid_mission
    from syncguard.executor import random_level, run_with
    from syncguard.model import Envelope, Mission
    from syncguard.planner import SyncPlanner
    from syncguard.planner.oracle import solve

    planner_module.solve = functools.partial(solve, canonical=canonical)  # type: ignore[assignment]
    size, agents, horizon, sites, energy = spec
    base = grid_mission(size, agents, horizon, sites, energy=energy, seed=0)
    uavs = tuple(a.name for a in base.agents if a.kind == "uav")
    mission = Mission(
        base.name,
        base.horizon,
        base.graph,
        base.agents,
        base.sync,
        base.tasks,
        envelope=Envelope(uavs, 1, horizon - 1, 1, 0, 3),
    )
    planner = SyncPlanner(mission)
    run_with(mission, planner, random_level(0.1, 0))
    per_call = [r.stats.build_seconds + r.stats.solve_seconds for _, r in planner.calls]
    q.put(
        {
            "calls": len(per_call),
            "median_s": statistics.median(per_call),
            "later_median_s": statistics.median(per_call[1:]) if len(per_call) > 1 else 0.0,
            "total_s": sum(per_call),
        }
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--only", type=int, nargs="*", help="indices into FAMILIES")
    ap.add_argument("--repeat", type=int, default=3, help="step-0 calls per setting")
    ap.add_argument("--limit", type=float, default=300.0, help="seconds per measurement")
    ap.add_argument("--no-run", action="store_true", help="skip the replanning runs")
    args = ap.parse_args()
    specs = [FAMILIES[i] for i in args.only] if args.only else QUICK
    print(json.dumps({"date": time.strftime("%Y-%m-%d"), "limit_s": args.limit}))
    print(f"machine: {platform.machine()}, {mp.cpu_count()} cores, python {sys.version.split()[0]}")
    print()
    print(
        "| instance | τ^0 s, canonical=False | τ^0 s, canonical | ratio | solver calls "
        "(False / canonical) | makespan | moves (False / canonical) |"
    )
    print("|---|---|---|---|---|---|---|")
    for spec in specs:
        rows: dict[bool, list[dict[str, Any]]] = {False: [], True: []}
        for _ in range(args.repeat):
            for canonical in (False, True):  # interleaved: the same load for both
                rows[canonical].append(_isolated(_first_call_job, (spec, canonical), args.limit))
        if not all("wall_s" in r for rs in rows.values() for r in rs):
            print(f"| {_label(spec)} | {rows} | | | | | |", flush=True)
            continue
        med = {c: statistics.median(r["wall_s"] for r in rs) for c, rs in rows.items()}
        print(
            f"| {_label(spec)} | {med[False]:.2f} | {med[True]:.2f} | "
            f"{med[True] / med[False]:.2f}× | {rows[False][0]['calls']} / {rows[True][0]['calls']} "
            f"| {rows[True][0]['value']} | {rows[False][0]['moves']} / {rows[True][0]['moves']} |",
            flush=True,
        )
    if args.no_run:
        return
    print()
    print("| instance | planner | calls | median s / call | median s / later call | total s |")
    print("|---|---|---|---|---|---|")
    for spec in specs:
        for canonical in (False, True):
            r = _isolated(_run_job, (spec, canonical), args.limit)
            name = "canonical" if canonical else "canonical=False"
            if "calls" not in r:
                print(f"| {_label(spec)} | {name} | {r['status']} | | | |", flush=True)
                continue
            print(
                f"| {_label(spec)} | {name} | {r['calls']} | {r['median_s']:.3f} | "
                f"{r['later_median_s']:.3f} | {r['total_s']:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
