"""Reproduce the paper's Fig. 3 and Fig. 4 on the UAV–UGV road mission.

    python -m case_studies.uav_ugv_road.figures fig3 [--levels 0,0.05,0.1,0.2] [--seeds 6]
    python -m case_studies.uav_ugv_road.figures fig4

Fig. 3 (disturbance level vs task time, aborted runs, whether Theorem 2's conditions held) is
`syncguard sweep` on the mission; it writes figures/fig3_sweep.csv and figures/fig3_sweep.png.

Fig. 4 (a UAV's plan at four moments: in sync; out of sync, the plan changed only beyond the
sync state; a disturbance; recovered through a depot) uses the run of the scenario's scheduled
gust. In that run the planner changes an out-of-sync UAV's plan beyond its sync state only at
one step, and for another UAV than the one the gust hits, so panel (b) shows that UAV (the
envelope allows one gust per run; a search over 30 seeded random gusts found no run in which a
single UAV shows all four moments). It writes figures/fig4_revisions.png and
figures/fig4_moments.json (agent and step of each panel).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from syncguard.executor import Run, fixed, run_with
from syncguard.model import Mission, next_sync_step
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import load_scenario
from syncguard.verifier.sweep import COLUMNS, sweep
from syncguard.views.plots import plan_snapshots, sweep_plot

HERE = Path(__file__).parent
SCENARIO = HERE / "scenario.yaml"
FIGURES = HERE / "figures"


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


def fig4() -> dict[str, object]:
    """The run of the scheduled gust: the UAV it hits recovers through a depot; the panels
    show it in sync at the start, a UAV whose plan the planner changed only beyond its sync
    state, the gust with the recovery it plans, and the UAV at the depot, in sync again."""
    mission = load_scenario(SCENARIO).mission
    run = run_with(mission, CachingPlanner(mission), fixed(mission.schedule))
    hit = mission.schedule[0].agent
    depot = recovery_through_depot(mission, run, hit)
    gust = mission.schedule[0].step
    uavs = [a.name for a in mission.agents if a.kind == "uav"]
    changes = sorted((k, a) for a in uavs for k in changed_beyond_sync(mission, run, a))
    moments: list[tuple[int, str] | tuple[int, str, str]] = [(0, "a: in sync at the depot")]
    if changes:
        k, other = changes[0]
        moments.append((k, "b: out of sync; plan changed only beyond its sync state", other))
    moments.append((gust, "c: a gust; the recovery runs through a depot"))
    if depot is not None:
        moments.append((depot, "d: recovered through the depot, in sync again"))
    FIGURES.mkdir(exist_ok=True)
    plan_snapshots(
        mission,
        run.records,
        hit,
        moments,
        str(FIGURES / "fig4_revisions.png"),
        region_styles={"road": "#777777", "depot": "#1f77b4"},
    )
    panels = [
        {"step": m[0], "caption": m[1], "agent": m[2] if len(m) > 2 else hit}  # type: ignore[misc]
        for m in moments
    ]
    info: dict[str, object] = {
        "run": "the scenario's schedule (one gust)",
        "moments": panels,
        "plan_changes_beyond_sync": [{"step": k, "agent": a} for k, a in changes],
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
    args = ap.parse_args()
    if args.figure == "fig3":
        fig3([float(x) for x in args.levels.split(",")], args.seeds, args.jobs)
    else:
        print(json.dumps(fig4(), indent=1))


if __name__ == "__main__":
    main()
