"""``syncguard simulate SCENARIO``: run the plan–execute loop with the real planner."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import check_directory, load_or_exit, write_json
from syncguard.cli.exit_codes import BAD_INPUT, OK
from syncguard.executor import Run, fixed, random_level, run_data, run_with
from syncguard.executor.serialize import outcome_data
from syncguard.model import DisturbanceError
from syncguard.planner import SyncPlanner

EXAMPLE = """\b
Example:
  syncguard simulate scenario.yaml --out run.json \\
      --random-disturbances 0.2 --seed 1
"""


def simulate(
    scenario: Annotated[
        str, typer.Argument(metavar="SCENARIO", help="Scenario file.", show_default=False)
    ],
    random_disturbances: Annotated[
        float | None,
        typer.Option(
            "--random-disturbances",
            metavar="LEVEL",
            help="Instead of the schedule: at each step, disturb each agent of the envelope "
            "with probability LEVEL (0 to 1), within the envelope.",
            show_default=False,
        ),
    ] = None,
    seed: Annotated[
        int, typer.Option("--seed", metavar="N", help="Seed of the random disturbances.")
    ] = 0,
    out_file: Annotated[
        str | None,
        typer.Option(
            "--out",
            metavar="FILE",
            help="Also write the run record (JSON) to FILE, for 'syncguard trace render'.",
            show_default=False,
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Run the mission to its horizon: execute, recover, sync and replan, step by step.

    Disturbances come from the scenario's schedule or, with --random-disturbances, are drawn
    at random within its envelope. Prints the task time, the aborts, disturbances, recoveries,
    sync events and planner calls.

    Exit status: 0 when the run ran (aborted or not), 2 for bad input.
    """
    sc = load_or_exit(scenario)
    mission = sc.mission
    err = output.stderr()
    if out_file is not None:
        check_directory(out_file)  # before the run, not after it
    if random_disturbances is not None:
        if not 0.0 <= random_disturbances <= 1.0:
            err.print("--random-disturbances: the level must be between 0 and 1", markup=False)
            raise typer.Exit(BAD_INPUT)
        if mission.envelope is None:
            err.print(
                f"{scenario}: disturbances.envelope: --random-disturbances needs an envelope",
                markup=False,
            )
            raise typer.Exit(BAD_INPUT)
        source = random_level(random_disturbances, seed)
    else:
        source = fixed(mission.schedule)
    planner = SyncPlanner(mission)
    try:
        result = run_with(mission, planner, source)
    except DisturbanceError as exc:
        err.print(f"{scenario}: disturbances.schedule: {exc}", markup=False)
        raise typer.Exit(BAD_INPUT) from None
    summary = run_summary(result, planner)
    if out_file is not None:
        write_json(out_file, run_data(mission, result), what="run record")
    if as_json:
        output.stdout().print(json.dumps(summary, indent=1), markup=False)
    else:
        print_summary(mission.name, summary)
    raise typer.Exit(OK)


def run_summary(result: Run, planner: SyncPlanner) -> dict[str, object]:
    calls = [r for r in result.records if r.planner_called]
    return {
        "mission": result.mission_name,
        **outcome_data(result.outcome),
        "sync_events": [{"step": r.step, "agents": list(r.synced)} for r in result.records],
        "disturbances": [
            {
                "step": r.step,
                "agent": d.event.agent,
                "intended": str(d.intended),
                "actual": str(d.actual),
            }
            for r in result.records
            for d in r.disturbances
        ],
        "recoveries": [
            {"step": rc.step, "agent": rc.agent, "n_star": rc.n_star}
            for r in result.records
            for rc in r.recoveries
        ],
        "replans": {
            "calls": len(calls),
            "failed": [{"step": r.step, "why": r.explanation} for r in calls if not r.plan_found],
            "solve_seconds": round(sum(res.stats.solve_seconds for _, res in planner.calls), 3),
            "build_seconds": round(sum(res.stats.build_seconds for _, res in planner.calls), 3),
        },
    }


def _abort_line(row: dict[str, object]) -> str:
    """``step 0, all agents: no initial plan: ...`` (no agent: the whole run aborted) or
    ``step 5, agent A2: ...``."""
    who = "all agents" if row["agent"] is None else f"agent {row['agent']}"
    return f"step {row['step']}, {who}: {row['reason']}"


LABELS = {"n_star": "n* ="}
"""How a JSON key of the summary reads in the text (the others read as they are)."""


def _row_line(row: dict[str, object]) -> str:
    """``step 2, agent A2, intended D1/e4, actual e3/e4``; a missing value reads ``none``."""
    return ", ".join(f"{LABELS.get(k, k)} {'none' if v is None else v}" for k, v in row.items())


def print_summary(name: str, s: dict[str, object]) -> None:
    """The summary as text; never prints Python's ``None`` for a missing value."""
    out = output.stdout()
    task_time = s["task_time"]
    verdict = f"task time {task_time}" if task_time is not None else "task not completed"
    out.print(f"{name}: {verdict}{' (aborted)' if s['aborted'] else ''}", markup=False)
    for key, line in (
        ("aborts", _abort_line),
        ("disturbances", _row_line),
        ("recoveries", _row_line),
    ):
        rows = s[key]
        assert isinstance(rows, list)
        out.print(f"{key}: {len(rows) or 'none'}", markup=False)
        for row in rows:
            out.print("  " + line(row), markup=False)
    events = s["sync_events"]
    assert isinstance(events, list)
    out.print("sync events (step: agents in sync):", markup=False)
    for row in events:
        out.print(f"  {row['step']}: {' '.join(row['agents']) or 'none'}", markup=False)
    replans = s["replans"]
    assert isinstance(replans, dict)
    out.print(
        f"replans: {replans['calls']} planner calls, {len(replans['failed'])} without a plan; "
        f"build {replans['build_seconds']} s, solve {replans['solve_seconds']} s",
        markup=False,
    )
    for row in replans["failed"]:
        why = row["why"] or "no plan (no explanation given)"
        out.print(f"  step {row['step']}: {why}", markup=False)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "simulate",
        cls=helptext.Command,
        short_help="Run a mission step by step with the real planner.",
        epilog=EXAMPLE,
    )(simulate)
