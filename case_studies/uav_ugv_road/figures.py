"""Reproduce the paper's Fig. 3 and Fig. 4 on the UAV–UGV road mission.

    python -m case_studies.uav_ugv_road.figures fig3 [--levels 0,0.05,0.1,0.2] [--seeds 6]
    python -m case_studies.uav_ugv_road.figures fig4 [--max-seeds 12]

Fig. 3 (disturbance level vs task time, aborted runs, whether Theorem 2's conditions held) is
`syncguard sweep` on the mission; it writes figures/fig3_sweep.csv and figures/fig3_sweep.png.

Fig. 4 (one UAV's plan at four moments: in sync; out of sync, the plan changed only beyond the
sync state; changed again; after a disturbance, recovering through a depot) needs a run in which
one UAV shows all four. The scheduled gust gives the last one; the search tries seeded random
gusts (level 0.3) until a UAV has two out-of-sync steps at which the planner changed its plan
only beyond its next sync step, followed by a recovery whose path passes a depot. It writes
figures/fig4_revisions.png and figures/fig4_moments.json (which run, agent and steps).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from syncguard.cli.plots import plan_snapshots, sweep_plot
from syncguard.executor import Run, fixed, random_level, run_with
from syncguard.model import Mission, next_sync_step
from syncguard.scenario import load_scenario
from syncguard.verifier.search import CachingPlanner
from syncguard.verifier.sweep import COLUMNS, sweep

HERE = Path(__file__).parent
SCENARIO = HERE / "scenario.yaml"
FIGURES = HERE / "figures"
LEVEL = 0.3


def changed_beyond_sync(mission: Mission, run: Run, agent: str) -> list[int]:
    """Steps at which ``agent`` is out of sync and the planner's new plan for it differs from
    the previous plan only after the agent's next sync step (Alg. 3 at work)."""
    i = mission.index(agent)
    out = []
    for rec in run.records[1:]:
        k = rec.step
        if agent in rec.synced or rec.plan is None or not rec.plan_found:
            continue
        new = rec.plan.project(agent)
        old = run.records[k - 1].plan
        eigen = rec.eigen[i]
        if old is None or eigen is None:
            continue
        k_star = next_sync_step(mission, rec.plan, agent, k)
        if k_star is None:
            continue
        before = all(new.at(t) == eigen.at(t) for t in range(k, k_star + 1))
        after = any(new.at(t) != old.project(agent).at(t) for t in range(k_star + 1, new.end + 1))
        if before and after:
            out.append(k)
    return out


def recovery_through_depot(mission: Mission, run: Run, agent: str) -> int | None:
    """The first step after which ``agent``'s recovery path reaches a depot (that step)."""
    depots = mission.graph.region("depot")
    for rec in run.records:
        for r in rec.recoveries:
            if r.agent == agent:
                for j, s in enumerate(r.path):
                    if s.node in depots and j > 0:
                        return rec.step + j
    return None


def fig4(max_seeds: int) -> dict[str, object]:
    mission = load_scenario(SCENARIO).mission
    planner = CachingPlanner(mission)
    uavs = [a.name for a in mission.agents if a.kind == "uav"]
    candidates: list[tuple[str, Run]] = [
        ("the scheduled gust", run_with(mission, planner, fixed(mission.schedule)))
    ]
    best: tuple[int, str, str, Run, list[int], int | None] | None = None
    seed = 0
    while True:
        for label, run in candidates:
            for agent in uavs:
                changes = changed_beyond_sync(mission, run, agent)
                depot = recovery_through_depot(mission, run, agent)
                late = [k for k in changes if k != depot]
                score = min(len(late), 2) + (1 if depot is not None else 0)
                if best is None or score > best[0]:
                    best = (score, label, agent, run, late, depot)
        if (best is not None and best[0] >= 3) or seed >= max_seeds:
            break
        candidates = [
            (
                f"random gusts at level 0.15, seed {seed}",
                run_with(mission, planner, random_level(0.15, seed)),
            )
        ]
        print(f"searched seed {seed}", file=sys.stderr, flush=True)
        seed += 1
    assert best is not None
    score, label, agent, run, late, depot = best
    moments = [(0, "a: all in sync at the depot")]
    for n, k in enumerate(late[:2]):
        tag = (
            "b: out of sync, plan changed only beyond the sync state"
            if n == 0
            else ("c: changed again beyond the sync state")
        )
        moments.append((k, tag))
    if depot is not None:
        moments.append((depot, "d: after a disturbance, recovered through a depot"))
    FIGURES.mkdir(exist_ok=True)
    plan_snapshots(
        mission,
        run.records,
        agent,
        moments,
        str(FIGURES / "fig4_revisions.png"),
        region_styles={"road": "#777777", "depot": "#1f77b4"},
    )
    info: dict[str, object] = {
        "run": label,
        "agent": agent,
        "moments": [{"step": k, "caption": c} for k, c in moments],
        "complete": score >= 3,
    }
    (FIGURES / "fig4_moments.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def fig3(levels: list[float], seeds: int, jobs: int) -> None:
    rows = sweep(
        str(SCENARIO),
        levels,
        range(seeds),
        jobs=jobs,
        on_row=lambda r: print(
            f"level {r.level} seed {r.seed}: {r.task_time}", file=sys.stderr, flush=True
        ),
    )
    FIGURES.mkdir(exist_ok=True)
    lines = [",".join(COLUMNS)] + [",".join(r.csv_cells()) for r in rows]
    (FIGURES / "fig3_sweep.csv").write_text("\n".join(lines) + "\n")
    mission = load_scenario(SCENARIO).mission
    sweep_plot(
        rows,
        mission.horizon,
        f"{mission.name}: disturbance vs task time",
        str(FIGURES / "fig3_sweep.png"),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("figure", choices=["fig3", "fig4"])
    ap.add_argument("--levels", default="0,0.05,0.1,0.2")
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--max-seeds", type=int, default=12)
    args = ap.parse_args()
    if args.figure == "fig3":
        fig3([float(x) for x in args.levels.split(",")], args.seeds, args.jobs)
    else:
        print(json.dumps(fig4(args.max_seeds), indent=1))


if __name__ == "__main__":
    main()
