"""𝒪 on its two back ends, z3 and CaDiCaL (python-sat), in the same run.

Two measurements, each call of 𝒪 in its own process (a hard time limit; z3 and CaDiCaL
interleaved, so both see the same machine load):

- ``first``: the step-0 call τ^0 of the road mission (case_studies/uav_ugv_road/scenario.yaml)
  and of the planner families of ``benchmarks/bench_planner.py``, repeated ``--repeat`` times
  per back end: median wall seconds of :func:`solve`, its build / solve split and calls;
- ``replan``: the planning calls of a disturbed run (random disturbances at level 0.1, seed 0;
  the road mission with its own envelope, the families with the one of
  ``benchmarks/bench_canonical.py``), collected once, then every call that takes z3 at least
  ``--hard`` seconds timed again on both: per call and the geometric mean of the ratios.

Every pair of answers is compared (plan, value, optimal flag): a difference is printed as
``DIFFERENT`` (it would be a bug, since 𝒪's answers are settled by sat/unsat alone).

    .venv/bin/python -m benchmarks.bench_backends first --repeat 3
    .venv/bin/python -m benchmarks.bench_backends replan --hard 0.5
"""

from __future__ import annotations

import argparse
import copyreg
import hashlib
import json
import math
import multiprocessing as mp
import pickle
import platform
import statistics
import sys
import tempfile
import time
import types
from pathlib import Path
from typing import Any

from benchmarks.bench_planner import FAMILIES, _isolated, _label

ROAD = "case_studies/uav_ugv_road/scenario.yaml"
BACKENDS = ("z3", "cadical")
Spec = tuple[int, int, int, int, bool]


# planning problems hold read-only mappings (graph regions): pickled as their dicts, so the
# calls of a run can be handed to the timing processes
def _proxy(items: dict[Any, Any]) -> types.MappingProxyType[Any, Any]:
    return types.MappingProxyType(items)


copyreg.pickle(types.MappingProxyType, lambda m: (_proxy, (dict(m),)))


def _problem(instance: str | Spec) -> Any:
    from benchmarks.instances import grid_mission, initial_problem
    from syncguard.model.constraints import PlanningProblem
    from syncguard.scenario import load_scenario

    if isinstance(instance, str):
        return PlanningProblem.initial(load_scenario(instance).mission)
    size, agents, horizon, sites, energy = instance
    return initial_problem(grid_mission(size, agents, horizon, sites, energy=energy, seed=0))


def _fingerprint(result: Any) -> str:
    """What must agree between the back ends: the plan, value and flag (or the kind)."""
    from syncguard.planner import Solution

    if isinstance(result, Solution):
        text = repr((result.plan, result.value, result.optimal))
    else:
        text = type(result).__name__
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _solve_job(problem_file: str, index: int, backend: str, q: Any) -> None:
    from syncguard.planner.oracle import solve

    with open(problem_file, "rb") as f:
        problem = pickle.load(f)[index]
    t0 = time.perf_counter()
    result = solve(problem, seed=problem.mission.planner.seed, backend=backend)
    wall = time.perf_counter() - t0
    q.put(
        {
            "wall_s": wall,
            "build_s": result.stats.build_seconds,
            "solve_s": result.stats.solve_seconds,
            "calls": result.stats.solver_calls,
            "value": getattr(result, "value", None),
            "print": _fingerprint(result),
        }
    )


def _collect_job(instance: str | Spec, problem_file: str, q: Any) -> None:
    """Run the instance's mission with random disturbances and store its planning calls."""
    from syncguard.executor import random_level, run_with
    from syncguard.model import Envelope, Mission
    from syncguard.planner import SyncPlanner

    mission = _problem(instance).mission
    if not isinstance(instance, str):
        uavs = tuple(a.name for a in mission.agents if a.kind == "uav")
        mission = Mission(
            mission.name,
            mission.horizon,
            mission.graph,
            mission.agents,
            mission.sync,
            mission.tasks,
            envelope=Envelope(uavs, 1, mission.horizon - 1, 1, 0, 3),
        )
    planner = SyncPlanner(mission)
    run_with(mission, planner, random_level(0.1, 0))
    problems = [p for p, _ in planner.calls]
    seconds = [r.stats.build_seconds + r.stats.solve_seconds for _, r in planner.calls]
    with open(problem_file, "wb") as f:
        pickle.dump(problems, f)
    q.put({"calls": len(problems), "seconds": seconds})


def _name(instance: str | Spec) -> str:
    return Path(instance).parent.name if isinstance(instance, str) else _label(instance)


def _pair(problem_file: str, index: int, repeat: int, limit: float) -> dict[str, list[Any]]:
    rows: dict[str, list[Any]] = {b: [] for b in BACKENDS}
    for _ in range(repeat):
        for backend in BACKENDS:  # interleaved: the same load for both
            rows[backend].append(_isolated(_solve_job, (problem_file, index, backend), limit))
    return rows


def _median(rows: list[dict[str, Any]], key: str) -> float | None:
    values = [r[key] for r in rows if key in r]
    return statistics.median(values) if len(values) == len(rows) else None


def _agree(rows: dict[str, list[Any]]) -> str:
    prints = {r.get("print") for rs in rows.values() for r in rs}
    return "same" if len(prints) == 1 and None not in prints else "DIFFERENT"


def first(instances: list[str | Spec], repeat: int, limit: float) -> None:
    print(
        "| instance | z3 s | cadical s | z3 / cadical | build s (z3 / cad) | solve s (z3 / cad) "
        "| calls (z3 / cad) | value | answers |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for instance in instances:
            problem_file = str(Path(tmp) / "p.pickle")
            with open(problem_file, "wb") as f:
                pickle.dump([_problem(instance)], f)
            rows = _pair(problem_file, 0, repeat, limit)
            wall = {b: _median(rows[b], "wall_s") for b in BACKENDS}
            if wall["z3"] is None or wall["cadical"] is None:
                status = {b: [r.get("status") for r in rows[b]] for b in BACKENDS}
                print(f"| {_name(instance)} | {status} | | | | | | | |", flush=True)
                continue
            build = {b: _median(rows[b], "build_s") for b in BACKENDS}
            solve_s = {b: _median(rows[b], "solve_s") for b in BACKENDS}
            print(
                f"| {_name(instance)} | {wall['z3']:.2f} | {wall['cadical']:.2f} | "
                f"{wall['z3'] / wall['cadical']:.2f}× | {build['z3']:.2f} / {build['cadical']:.2f}"
                f" | {solve_s['z3']:.2f} / {solve_s['cadical']:.2f} | {rows['z3'][0]['calls']} / "
                f"{rows['cadical'][0]['calls']} | {rows['z3'][0]['value']} | {_agree(rows)} |",
                flush=True,
            )


def replan(instances: list[str | Spec], hard: float, repeat: int, limit: float) -> None:
    ratios: list[float] = []
    totals = {b: 0.0 for b in BACKENDS}
    print("| instance | call | step | z3 s | cadical s | z3 / cadical | answers |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for instance in instances:
            problem_file = str(Path(tmp) / f"{len(ratios)}-{time.monotonic_ns()}.pickle")
            info = _isolated(_collect_job, (instance, problem_file), 20 * limit)
            if "calls" not in info:
                print(f"| {_name(instance)} | collecting: {info} | | | | | |", flush=True)
                continue
            with open(problem_file, "rb") as f:
                problems = pickle.load(f)
            for index, seconds in enumerate(info["seconds"]):
                if seconds < hard:
                    continue
                rows = _pair(problem_file, index, repeat, limit)
                wall = {b: _median(rows[b], "wall_s") for b in BACKENDS}
                if wall["z3"] is None or wall["cadical"] is None:
                    print(f"| {_name(instance)} | {index} | | {rows} | | | |", flush=True)
                    continue
                ratios.append(wall["z3"] / wall["cadical"])
                for b in BACKENDS:
                    totals[b] += wall[b] or 0.0
                print(
                    f"| {_name(instance)} | {index} | {problems[index].step} | {wall['z3']:.2f} | "
                    f"{wall['cadical']:.2f} | {ratios[-1]:.2f}× | {_agree(rows)} |",
                    flush=True,
                )
    if ratios:
        geo = math.exp(sum(math.log(r) for r in ratios) / len(ratios))
        print()
        print(
            f"{len(ratios)} hard calls (z3 ≥ {hard} s in the collecting run): total z3 "
            f"{totals['z3']:.1f} s, cadical {totals['cadical']:.1f} s "
            f"({totals['z3'] / totals['cadical']:.2f}×); geometric mean of z3 / cadical "
            f"{geo:.2f}×"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("mode", choices=["first", "replan"])
    ap.add_argument("--only", type=int, nargs="*", help="indices into FAMILIES (default: all)")
    ap.add_argument("--no-road", action="store_true", help="leave out the road mission")
    ap.add_argument("--repeat", type=int, default=3, help="calls per back end")
    ap.add_argument("--hard", type=float, default=0.5, help="replan: least z3 seconds")
    ap.add_argument("--limit", type=float, default=600.0, help="seconds per call")
    args = ap.parse_args()
    specs = [FAMILIES[i] for i in args.only] if args.only is not None else FAMILIES
    instances: list[str | Spec] = [*([] if args.no_road else [ROAD]), *specs]
    print(json.dumps({"date": time.strftime("%Y-%m-%d"), "mode": args.mode, "limit_s": args.limit}))
    import pysat
    import z3

    print(
        f"machine: {platform.machine()}, {mp.cpu_count()} cores, python "
        f"{sys.version.split()[0]}, z3 {z3.get_version_string()}, python-sat {pysat.__version__}"
    )
    print()
    if args.mode == "first":
        first(instances, args.repeat, args.limit)
    else:
        replan(instances, args.hard, args.repeat, args.limit)


if __name__ == "__main__":
    main()
