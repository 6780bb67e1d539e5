"""The cost of each unit of one check's split search, and what it predicts for P workers.

Runs the check's first unit (the undisturbed pass, τ^0 included) and then every subtree in
order, in this process, and times each. ``--fresh`` clears 𝒪's per-process answers before
every subtree, as if each ran on a worker of its own that shares nothing (no planner cache):
an upper bound of a unit's cost on a cluster; without it, later subtrees reuse the answers of
earlier ones, as one worker (or workers sharing a planner cache) would: a lower bound.

The projection for P workers is the first unit followed by the subtrees handed out in order
to whichever worker is free first (what ``verify`` does), and its limit, for any P, the first
unit plus the longest subtree::

    .venv/bin/python -m benchmarks.bench_subtrees case_studies/uav_ugv_road/scenario_deep.yaml \
        --property sync --agent A1 --fresh --workers 1 2 4 8 16 64

Prints a Markdown table. The check's budget and the planner cache are off.
"""

from __future__ import annotations

import argparse
import heapq
import os
import time

os.environ.setdefault("SYNCGUARD_NO_CACHE", "1")

from syncguard.model.properties import PropertySpec
from syncguard.planner import cache
from syncguard.scenario import load_scenario
from syncguard.verifier.check import Begun, CheckJob, begin_check, check_subtree


def schedule(first: float, parts: list[float], workers: int) -> float:
    """Wall time of ``first`` then ``parts`` handed out in order to the first free worker."""
    free = [first] * workers
    heapq.heapify(free)
    for cost in parts:
        heapq.heappush(free, heapq.heappop(free) + cost)
    return max(free)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--property", required=True)
    parser.add_argument("--agent")
    parser.add_argument("--fresh", action="store_true")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2, 4, 8, 16, 64])
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    spec = PropertySpec(args.property, args.agent)
    job = CheckJob(scenario, spec, started=time.monotonic())
    start = time.monotonic()
    begun = begin_check(job)
    first = time.monotonic() - start
    if not isinstance(begun, Begun):
        print(f"one unit: {begun.status} in {first:.1f} s")
        return
    costs: list[float] = []
    for subtree in begun.split.subtrees:
        if args.fresh:
            cache._ANSWERS.clear()
        cap = begun.cap(subtree, {})
        assert cap is not None
        t = time.monotonic()
        check_subtree(job, subtree, cap, fold=begun.fold)
        costs.append(time.monotonic() - t)
    total = first + sum(costs)
    ordered = sorted(costs)
    print(f"first unit {first:.1f} s; {len(costs)} subtrees, {sum(costs):.1f} s in all")
    print(
        f"subtree s: median {ordered[len(ordered) // 2]:.2f}, max {ordered[-1]:.2f}, "
        f"min {ordered[0]:.2f}"
    )
    print("\n| workers | projected wall s | speed-up over 1 |\n|---|---|---|")
    for p in args.workers:
        wall = schedule(first, costs, p)
        print(f"| {p} | {wall:.1f} | {total / wall:.2f}× |")
    print(f"| ∞ | {first + max(costs):.1f} | {total / (first + max(costs)):.2f}× |")


if __name__ == "__main__":
    main()
