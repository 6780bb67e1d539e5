"""Verifier benchmarks: coverage and time per property on the case studies.

    .venv/bin/python -m benchmarks.bench_verify                      # fig2 demo + examples
    .venv/bin/python -m benchmarks.bench_verify case_studies/uav_ugv_road/scenario.yaml

For every scenario, every property of docs/design.md §5 is checked (with the scenario's own `check:`
parameters where it has them, defaults otherwise) and one Markdown row is printed per check.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

from syncguard.scenario import load_scenario
from syncguard.verifier import PropertySpec, check

DEFAULT = [
    "case_studies/fig2_demo/scenario.yaml",
    "tests/data/examples/e1_line_depot.yaml",
    "tests/data/examples/e2_rendezvous_alg1.yaml",
]


def specs_for(path: str) -> list[PropertySpec]:
    sc = load_scenario(path)
    out = [
        PropertySpec(c.property, c.agent, c.from_step, c.assume, c.max_steps, c.until_sync)
        for c in sc.checks
    ]
    names = {s.name for s in out}
    uav = next((a.name for a in sc.mission.agents if not sc.mission.always_in_sync(a.name)), None)
    extra = [PropertySpec("plan"), PropertySpec("theorem1"), PropertySpec("theorem2")]
    if uav is not None:
        extra += [PropertySpec("sync", uav), PropertySpec("satisfaction", uav)]
    extra.append(PropertySpec("recoverability", until_sync=True))
    out += [s for s in extra if s.name not in names]
    return out


def _count(n: int | None) -> str:
    return "–" if n is None else str(n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("scenarios", nargs="*", default=DEFAULT)
    ap.add_argument("--budget", type=float, default=1800.0, help="seconds per check")
    args = ap.parse_args()
    print(
        f"date {time.strftime('%Y-%m-%d')}, {platform.machine()}, python {sys.version.split()[0]}"
    )
    print()
    print("| scenario | property | verdict | runs | states | solver calls | cache hits | seconds |")
    print("|---|---|---|---|---|---|---|---|")
    for path in args.scenarios:
        sc = load_scenario(path)
        for spec in specs_for(path):
            t0 = time.perf_counter()
            v = check(sc, spec, budget_seconds=args.budget)
            dt = time.perf_counter() - t0
            cov = v.coverage
            runs = cov.runs if cov.runs is not None else cov.disturbances
            print(
                f"| {Path(path).name} | {spec.label()} | {v.status} | {_count(runs)} | "
                f"{_count(cov.states)} | {_count(cov.solver_calls)} | "
                f"{_count(cov.cache_hits)} | {dt:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
