"""Planner benchmarks: families over grid size, agents and horizon; per call term building,
solve time and peak memory; site encodings compared; the same instances by OR-Tools CP-SAT.

Each measurement runs in its own process (fresh memory high-water mark, a hard time limit).

    .venv/bin/python -m benchmarks.bench_planner --quick          # the small families
    .venv/bin/python -m benchmarks.bench_planner                   # everything (long)
    .venv/bin/python -m benchmarks.bench_planner --run-study       # median per replanning call

Results go to stdout as a Markdown table (paste into benchmarks/RESULTS.md).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import resource
import statistics
import sys
import time
from typing import Any

from benchmarks.instances import grid_mission, initial_problem

FAMILIES: list[tuple[int, int, int, int, bool]] = [
    # (grid size, agents, horizon, sites, energy)
    (7, 3, 20, 6, False),
    (7, 3, 20, 6, True),
    (11, 6, 30, 12, False),
    (11, 6, 30, 12, True),
    (17, 6, 40, 20, False),
    (17, 6, 40, 20, True),
    (17, 12, 40, 20, True),
    (25, 30, 40, 30, False),
    (25, 60, 40, 40, False),
]
QUICK = FAMILIES[:4]


def _z3_job(spec: tuple[int, int, int, int, bool], chain: bool, seed: int, q: Any) -> None:
    from syncguard.encodings import Unrolling, Z3Session
    from syncguard.planner import Solution
    from syncguard.planner.oracle import solve

    size, agents, horizon, sites, energy = spec
    mission = grid_mission(size, agents, horizon, sites, energy=energy, seed=seed)
    problem = initial_problem(mission)
    t0 = time.perf_counter()
    u = Unrolling(problem, site_chain=chain).build()
    t1 = time.perf_counter()
    Z3Session(u.text)
    t2 = time.perf_counter()
    result = solve(problem, site_chain=chain)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    q.put(
        {
            "text_s": t1 - t0,
            "parse_s": t2 - t1,
            "build_s": result.stats.build_seconds,
            "solve_s": result.stats.solve_seconds,
            "calls": result.stats.solver_calls,
            "value": result.value if isinstance(result, Solution) else None,
            "status": type(result).__name__,
            "rss_mb": rss,
            "lines": u.text.count("\n"),
        }
    )


def _cpsat_job(spec: tuple[int, int, int, int, bool], seed: int, q: Any) -> None:
    from benchmarks.cpsat_peer import solve_makespan
    from syncguard.encodings import Unrolling

    size, agents, horizon, sites, energy = spec
    mission = grid_mission(size, agents, horizon, sites, energy=energy, seed=seed)
    t0 = time.perf_counter()
    u = Unrolling(initial_problem(mission), site_chain=True).build()  # the peer reads the chains
    text_s = time.perf_counter() - t0
    r = solve_makespan(u)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    q.put(
        {
            "build_s": text_s + r.build_seconds,
            "solve_s": r.solve_seconds,
            "value": r.makespan,
            "status": r.status,
            "rss_mb": rss,
        }
    )


def _isolated(target: Any, args: tuple[Any, ...], limit: float) -> dict[str, Any]:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    proc = ctx.Process(target=target, args=(*args, q))
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.kill()
        proc.join()
        return {"status": f"timeout>{limit:.0f}s"}
    return q.get() if not q.empty() else {"status": f"crashed ({proc.exitcode})"}


def _label(spec: tuple[int, int, int, int, bool]) -> str:
    size, agents, horizon, sites, energy = spec
    extra = ", energy" if energy else ""
    return f"{size}×{size}, {agents} agents, H={horizon}, {sites} sites{extra}"


def _fmt(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:.2f}"
    return "–" if x is None else str(x)


def families(specs: list[tuple[int, int, int, int, bool]], limit: float, peer: bool) -> None:
    print(f"machine: {platform.machine()}, {mp.cpu_count()} cores, python {sys.version.split()[0]}")
    print()
    head = "| instance | encoding | build s | solve s | calls | build/solve | makespan | peak MB |"
    print(head)
    print("|---|---|---|---|---|---|---|---|")
    for spec in specs:
        name = _label(spec)
        for chain in (True, False):
            r = _isolated(_z3_job, (spec, chain, 0), limit)
            ratio = f"{100 * r['build_s'] / r['solve_s']:.0f} %" if r.get("solve_s") else "–"
            enc = "z3, site chain" if chain else "z3, flat site clause"
            print(
                f"| {name} | {enc} | {_fmt(r.get('build_s'))} | {_fmt(r.get('solve_s'))} | "
                f"{_fmt(r.get('calls'))} | {ratio} | {_fmt(r.get('value'))} | "
                f"{_fmt(r.get('rss_mb'))} |" + ("" if "build_s" in r else f" {r['status']}"),
                flush=True,
            )
        if peer:
            r = _isolated(_cpsat_job, (spec, 0), limit)
            print(
                f"| {name} | CP-SAT (1 worker) | {_fmt(r.get('build_s'))} | "
                f"{_fmt(r.get('solve_s'))} | – | – | {_fmt(r.get('value'))} | "
                f"{_fmt(r.get('rss_mb'))} |" + ("" if "build_s" in r else f" {r['status']}"),
                flush=True,
            )


def _study_job(
    spec: tuple[int, int, int, int, bool], level: float, seed: int, hint: bool, q: Any
) -> None:
    import dataclasses

    import syncguard.planner.planner as planner_module
    from syncguard.executor import random_level, run_with
    from syncguard.model import Envelope, Mission
    from syncguard.planner import SyncPlanner

    if not hint:  # the alternative to measure against: no reuse of the previous plan
        original = planner_module.planning_problem
        planner_module.planning_problem = lambda r: dataclasses.replace(original(r), hint=None)

    size, agents, horizon, sites, energy = spec
    base = grid_mission(size, agents, horizon, sites, energy=energy, seed=seed)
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
    run_with(mission, planner, random_level(level, seed))
    per_call = [r.stats.build_seconds + r.stats.solve_seconds for _, r in planner.calls]
    q.put(
        {
            "calls": len(per_call),
            "median_s": statistics.median(per_call),
            "max_s": max(per_call),
            "first_s": per_call[0],
            "total_s": sum(per_call),
            "build_share": sum(r.stats.build_seconds for _, r in planner.calls)
            / max(1e-9, sum(r.stats.solve_seconds for _, r in planner.calls)),
        }
    )


def run_study(specs: list[tuple[int, int, int, int, bool]], limit: float) -> None:
    print(
        "| instance | reuse | planner calls | median s / call | first call s | max s | "
        "total s | build/solve |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for spec in specs:
        name = _label(spec)
        for hint in (True, False):
            r = _isolated(_study_job, (spec, 0.1, 0, hint), limit)
            reuse = "previous plan as hint" if hint else "none"
            if "calls" not in r:
                print(f"| {name} | {reuse} | {r['status']} | | | | | |", flush=True)
                continue
            print(
                f"| {name} | {reuse} | {r['calls']} | {r['median_s']:.2f} | {r['first_s']:.2f} | "
                f"{r['max_s']:.2f} | {r['total_s']:.1f} | {100 * r['build_share']:.0f} % |",
                flush=True,
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="only the small families")
    ap.add_argument("--limit", type=float, default=900.0, help="seconds per measurement")
    ap.add_argument("--no-peer", action="store_true", help="skip CP-SAT")
    ap.add_argument("--run-study", action="store_true", help="median seconds per replanning call")
    ap.add_argument("--only", type=int, nargs="*", help="indices into FAMILIES")
    args = ap.parse_args()
    specs = QUICK if args.quick else FAMILIES
    if args.only:
        specs = [FAMILIES[i] for i in args.only]
    print(json.dumps({"date": time.strftime("%Y-%m-%d"), "limit_s": args.limit}))
    if args.run_study:
        run_study(specs, args.limit)
    else:
        families(specs, args.limit, not args.no_peer)


if __name__ == "__main__":
    main()
