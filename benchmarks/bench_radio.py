"""What radio links cost the planner: one replanning run per benchmark family (random gusts at
level 0.1, seed 0, as ``bench_planner --run-study``) under three sync rules for the UAVs —
co-location (``at: depot`` or ``with:`` its UGV, the families' own), a range link (``at: depot``
or ``within_hops: 1`` of its UGV) and a relay (``relay: {within_hops: 1}, ground: depot``).

Each run is its own process. The runs differ (other sync events, other replans), so read the
cost per planning call beside the number of calls.

    .venv/bin/python -m benchmarks.bench_radio            # the quick families
    .venv/bin/python -m benchmarks.bench_radio --only 0 1

Results go to stdout as a Markdown table (paste into benchmarks/RESULTS.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any

from benchmarks.bench_planner import FAMILIES, QUICK, _isolated, _label
from benchmarks.instances import grid_mission

RULES = ("co-location", "range link", "relay")


def _radio_job(spec: tuple[int, int, int, int, bool], rule: str, seed: int, q: Any) -> None:
    from syncguard.executor import random_level, run_with
    from syncguard.model import AtRegion, Envelope, InRange, Mission, Relay, WithAgent
    from syncguard.planner import SyncPlanner

    size, agents, horizon, sites, energy = spec
    base = grid_mission(size, agents, horizon, sites, energy=energy, seed=seed)
    depots = base.graph.region("depot")
    sync = {}
    for name, clauses in base.sync.items():
        partner = next(c.agent for c in clauses if isinstance(c, WithAgent))
        if rule == "co-location":
            sync[name] = clauses
        elif rule == "range link":
            sync[name] = (AtRegion("depot", depots), InRange(partner, hops=1))
        else:
            sync[name] = (Relay(hops=1, ground_name="depot", ground=depots),)
    uavs = tuple(a.name for a in base.agents if a.kind == "uav")
    mission = Mission(
        base.name,
        base.horizon,
        base.graph,
        base.agents,
        sync,
        base.tasks,
        envelope=Envelope(uavs, 1, horizon - 1, 1, 0, 3),
    )
    planner = SyncPlanner(mission)
    result = run_with(mission, planner, random_level(0.1, seed))
    per_call = [r.stats.build_seconds + r.stats.solve_seconds for _, r in planner.calls]
    synced = sum(len(r.synced) for r in result.records)
    q.put(
        {
            "calls": len(per_call),
            "median_s": statistics.median(per_call),
            "max_s": max(per_call),
            "total_s": sum(per_call),
            "synced": synced,
            "task_time": result.outcome.task_time,
        }
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--limit", type=float, default=900.0, help="seconds per run")
    ap.add_argument("--only", type=int, nargs="*", help="indices into bench_planner.FAMILIES")
    args = ap.parse_args()
    specs = [FAMILIES[i] for i in args.only] if args.only else QUICK
    print(json.dumps({"date": time.strftime("%Y-%m-%d"), "limit_s": args.limit}))
    print(
        "| instance | sync rule | planner calls | median s / call | max s | total s | "
        "agent-steps in sync | task time |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for spec in specs:
        for rule in RULES:
            r = _isolated(_radio_job, (spec, rule, 0), args.limit)
            if "calls" not in r:
                print(f"| {_label(spec)} | {rule} | {r['status']} | | | | | |", flush=True)
                continue
            print(
                f"| {_label(spec)} | {rule} | {r['calls']} | {r['median_s']:.2f} | "
                f"{r['max_s']:.2f} | {r['total_s']:.1f} | {r['synced']} | "
                f"{r['task_time'] if r['task_time'] is not None else '–'} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
