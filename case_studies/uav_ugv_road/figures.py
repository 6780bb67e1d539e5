"""Reproduce the paper's Fig. 3 and Fig. 4 on the UAV–UGV road mission.

    python -m case_studies.uav_ugv_road.figures fig3 [--levels 0,0.05,0.1,0.2] [--seeds 6]
    python -m case_studies.uav_ugv_road.figures fig4

Fig. 3 (disturbance level vs task time, aborted runs, whether Theorem 2's conditions held) is
`syncguard sweep` on the mission; it writes figures/fig3_sweep.csv and figures/fig3_sweep.png.
Its gusts are drawn inside the verification envelope (one per run), so its x-axis is mostly
"when", not "how much".

    python -m case_studies.uav_ugv_road.figures fig3-random [--runs 40] [--levels ...]
    python -m case_studies.uav_ugv_road.figures fig3-random-plot

Fig. 3 as the paper ran it: the mission under a random disturbance model (FIG3_RANDOM: a gust
per UAV and step with probability LEVEL, any number per run), ``--runs`` seeded runs per level
(seed 0, runs 0.., the same random numbers at every level), through ``syncguard estimate``'s
runner; it writes figures/fig3_random.csv (one line per run) and figures/fig3_random.png (the
runs, and per level the share of runs that did the task by the horizon, whose Theorem 2
conditions held, and that aborted, each with its 95 % Clopper–Pearson interval), and prints
the table of case_studies/README.md. ``fig3-random-plot`` redraws the PNG and the table from the
CSV.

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
import csv
import io
import json
import statistics
import sys
import tempfile
from pathlib import Path

from syncguard.executor import Run, fixed, run_with
from syncguard.model import Mission, next_sync_step
from syncguard.planner import store
from syncguard.planner.cache import CachingPlanner
from syncguard.scenario import load_scenario
from syncguard.verifier.estimate import Question, estimate
from syncguard.verifier.statistics import proportion_interval
from syncguard.verifier.sweep import COLUMNS, SweepRow, sweep
from syncguard.views.estimate_report import RUN_COLUMNS, run_cells
from syncguard.views.plots import LevelShare, plan_snapshots, random_sweep_plot, sweep_plot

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


FIG3_RANDOM = (
    "  random:\n"
    "    uav: {probability: LEVEL, radius: {uniform: [0, 1]}, energy_loss: {uniform: [0, 2]}}\n"
)
"""The random model of the Fig. 3 redo: at each step each UAV is hit with probability LEVEL,
pushed 0 or 1 hop off its intended node and losing 0, 1 or 2 energy quanta (each equally
likely): any number of gusts per run, the paper's "disturbance level"."""
FIG3_RANDOM_COLUMNS = ("level", *RUN_COLUMNS)


def random_level_scenario(level: float, directory: Path) -> Path:
    """The road mission with :data:`FIG3_RANDOM` at ``level`` (no schedule, no checks), as a
    file in ``directory`` (``estimate``'s workers load the scenario from its path)."""
    text = SCENARIO.read_text("utf-8")
    text = text.split("\ncheck:")[0] + "\n"
    lines = [ln for ln in text.splitlines(keepends=True) if not ln.startswith("  schedule:")]
    text = "".join(lines).replace(
        "\n  envelope:", "\n" + FIG3_RANDOM.replace("LEVEL", f"{level:g}") + "  envelope:"
    )
    path = directory / f"road_random_{level:g}.yaml"
    path.write_text(text, "utf-8")
    return path


def fig3_random(levels: list[float], runs: int, jobs: int, cache: Path | None) -> list[list[str]]:
    """Fig. 3 redone under the random model: ``runs`` runs (seed 0, runs 0..runs-1, the same
    random numbers at every level) at each level; writes figures/fig3_random.csv and
    figures/fig3_random.png and returns the CSV rows."""
    rows: list[list[str]] = []
    with tempfile.TemporaryDirectory() as tmp, store.using(cache):
        for level in levels:
            sc = load_scenario(random_level_scenario(level, Path(tmp)))
            result = estimate(
                sc,
                Question("task", runs=runs),
                jobs=jobs,
                on_run=lambda done, met, lv=level: print(
                    f"level {lv:g}: {met}/{done} runs done the task", file=sys.stderr, flush=True
                ),
            )
            for o in result.outcomes:
                rows.append([f"{level:g}", *run_cells(o)])
            # after every level: a long computation keeps what it has
            FIGURES.mkdir(exist_ok=True)
            lines = [",".join(FIG3_RANDOM_COLUMNS)] + [",".join(r) for r in rows]
            (FIGURES / "fig3_random.csv").write_text("\n".join(lines) + "\n")
    print("\n".join(fig3_random_plot((FIGURES / "fig3_random.csv").read_text())))
    return rows


FIG3_SHARES = (
    ("met", "task done by the horizon"),
    ("conditions_held", "Theorem 2's conditions held"),
    ("aborted", "aborted"),
)


def fig3_random_plot(csv_text: str) -> list[str]:
    """figures/fig3_random.png from the CSV :func:`fig3_random` writes; returns a Markdown
    table of the levels (runs, each share of :data:`FIG3_SHARES` with its 95 % Clopper–Pearson
    interval, the mean task time of the runs that did the task)."""
    records = list(csv.DictReader(io.StringIO(csv_text)))
    rows = [
        SweepRow(
            seed=int(r["run"]),
            level=float(r["level"]),
            task_time=int(r["task_time"]) if r["task_time"] else None,
            aborted=r["aborted"] == "true",
            conditions_held=r["conditions_held"] == "true",
            disturbances=int(r["disturbances"]),
            recoveries=0,
        )
        for r in records
    ]
    levels = sorted({float(r["level"]) for r in records})
    shares: list[LevelShare] = []
    table = [
        "| level | runs | task done by H | conditions held | aborted | mean task time | "
        "gusts per run |",
        "|---|---|---|---|---|---|---|",
    ]
    for level in levels:
        mine = [r for r in records if float(r["level"]) == level]
        cells = [f"{level:g}", str(len(mine))]
        for column, label in FIG3_SHARES:
            k = sum(r[column] == "true" for r in mine)
            iv = proportion_interval(k, len(mine))
            shares.append(LevelShare(level, label, k, len(mine), iv))
            cells.append(f"{k}/{len(mine)} [{iv.low:.2f}, {iv.high:.2f}]")
        times = [int(r["task_time"]) for r in mine if r["met"] == "true" and r["task_time"]]
        cells.append(f"{statistics.mean(times):.1f}" if times else "–")
        cells.append(f"{statistics.mean(int(r['disturbances']) for r in mine):.1f}")
        table.append("| " + " | ".join(cells) + " |")
    mission = load_scenario(SCENARIO).mission
    random_sweep_plot(
        rows,
        shares,
        mission.horizon,
        f"{mission.name} under random gusts: disturbance level vs task time",
        str(FIGURES / "fig3_random.png"),
    )
    return table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("figure", choices=["fig3", "fig3-random", "fig3-random-plot", "fig4"])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--cache", type=Path, default=None, help="planner cache (default: none)")
    ap.add_argument(
        "--levels",
        default=None,
        help="default: 0,0.05,0.1,0.2 (fig3), 0,0.02,0.05,0.1,0.2 (fig3-random)",
    )
    ap.add_argument("--seeds", type=int, default=6)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    if args.figure == "fig3-random-plot":
        print("\n".join(fig3_random_plot((FIGURES / "fig3_random.csv").read_text())))
    elif args.figure == "fig3-random":
        levels = [float(x) for x in (args.levels or "0,0.02,0.05,0.1,0.2").split(",")]
        fig3_random(levels, args.runs, args.jobs, args.cache)
    elif args.figure == "fig3":
        levels = [float(x) for x in (args.levels or "0,0.05,0.1,0.2").split(",")]
        fig3(levels, args.seeds, args.jobs)
    else:
        print(json.dumps(fig4(), indent=1))


if __name__ == "__main__":
    main()
