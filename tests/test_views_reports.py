"""The text reports of syncguard.views (verify, plan, simulate, sweep) as data, without the CLI:
tables and plain lines, never printed by the views themselves."""

from __future__ import annotations

import io
import json
from pathlib import Path

from rich.console import Console
from rich.table import Table

from syncguard.executor import fixed, run_with
from syncguard.model.constraints import PlanningProblem
from syncguard.model.exceptions import Problem
from syncguard.planner import Solution, SyncPlanner, solve
from syncguard.planner.oracle import SolveStats, Unknown
from syncguard.scenario import CheckEntry, Location, load_scenario
from syncguard.verifier import PropertySpec, check
from syncguard.verifier.isolate import CheckFailure
from syncguard.verifier.report import CheckResult, FileResult
from syncguard.verifier.sweep import COLUMNS, SweepRow
from syncguard.views.plan_report import plan_json, plan_table, plan_text
from syncguard.views.progress import progress_bar
from syncguard.views.run_report import run_summary, summary_lines
from syncguard.views.sweep_report import level_line, sweep_csv, sweep_lines
from syncguard.views.verify_text import summary_table, text_report, totals_line

FIRST = Path(__file__).parent.parent / "docs" / "examples" / "first_mission.yaml"
INFEASIBLE = Path(__file__).parent / "data" / "examples" / "e3_no_energy.yaml"


def _plain(renderable: object) -> str:
    console = Console(file=io.StringIO(), width=200, soft_wrap=True, highlight=False)
    console.print(renderable)
    out = console.file
    assert isinstance(out, io.StringIO)
    return out.getvalue()


def test_verify_text_report_of_a_violation_and_an_error() -> None:
    sc = load_scenario(FIRST)
    spec = PropertySpec(name="theorem2")
    verdict = check(sc, spec)
    assert verdict.status == "violated"
    ok = CheckResult(
        str(FIRST),
        0,
        CheckEntry(spec, None, Location(27, 5)),
        verdict=verdict,
        trace_path="t/x.json",
    )
    failure = CheckFailure("kaboom", seconds=0.25)
    boom = CheckResult(
        str(FIRST), 1, CheckEntry(PropertySpec(name="plan"), "holds"), failure=failure
    )
    bad = FileResult("bad.yaml", problems=(Problem("bad.yaml", 1, 1, "x", "y"),))
    files = [FileResult(str(FIRST), checks=(ok, boom)), bad]
    blocks = text_report(files, "t")
    assert isinstance(blocks[0], Table)
    assert blocks[1] == ""
    assert str(blocks[2]).startswith(f"{FIRST}:27:5: theorem2: violated: ")
    assert blocks[3] == "  trace: t/x.json"
    assert blocks[4] == f"{FIRST}: plan: error (expected holds): internal error: kaboom"
    total = totals_line(files, "t")
    assert blocks[-1] == total
    assert total.startswith("2 check(s) in 2 file(s): 0 holds, 1 violated, 1 error; ")
    assert "0 of 1 as expected; 1 file(s) with problems; 1 trace(s) in t; " in total
    table = _plain(summary_table(files))
    assert "(scenario)" in table and "invalid" in table and "✗" in table


def test_verify_text_report_without_notes_has_no_blank_line() -> None:
    blocks = text_report([FileResult("a.yaml")], "t")
    assert blocks[1:] == ["0 check(s) in 1 file(s): 0 holds, 0 violated; 0.00 s"]


def test_plan_text_and_json() -> None:
    mission = load_scenario(FIRST).mission
    problem = PlanningProblem.initial(mission)
    result = solve(problem, seed=mission.planner.seed)
    assert isinstance(result, Solution)
    blocks = plan_text(problem, result)
    assert blocks[0] == "first-mission: plan from step 0 to 10; makespan = 8 (optimal)"
    assert isinstance(blocks[1], Table)
    assert blocks[2:4] == ["sync steps (* in the table):", "  U: 0, 6, 7"]
    assert blocks[4] == "sites:"
    assert str(blocks[-1]).startswith("solver: ")
    assert "0,1/e6*" in _plain(plan_table(mission, result.plan))
    data = json.loads(plan_json("f.yaml", problem, result))
    assert data["status"] == "plan" and data["sync_steps"] == {"U": [0, 6, 7]}
    assert list(data) == [
        "scenario",
        "status",
        "objective",
        "plan",
        "sync_steps",
        "sites",
        "solver",
    ]


def test_plan_text_and_json_without_a_plan() -> None:
    mission = load_scenario(INFEASIBLE).mission
    problem = PlanningProblem.initial(mission)
    result = solve(problem, seed=mission.planner.seed)
    [line] = plan_text(problem, result)
    assert isinstance(line, str) and line.startswith(f"{mission.name}: no plan from step 0")
    assert json.loads(plan_json("f.yaml", problem, result))["status"] == "infeasible"
    unknown = Unknown("timeout", SolveStats(0.0, 0.0, 1))
    assert plan_text(problem, unknown) == [f"{mission.name}: the solver gave no answer: timeout"]
    assert plan_json("f.yaml", problem, unknown) == (
        '{"scenario": "f.yaml", "status": "unknown", "reason": "timeout"}'
    )


def test_run_summary_lines_say_none_not_None() -> None:
    mission = load_scenario(FIRST).mission
    planner = SyncPlanner(mission)
    summary = run_summary(run_with(mission, planner, fixed(mission.schedule)), planner)
    lines = summary_lines(mission.name, summary)
    assert lines[0].startswith(f"{mission.name}: ")
    assert "sync events (step: agents in sync):" in lines
    assert not any("None" in line for line in lines)
    hand: dict[str, object] = {
        "task_time": None,
        "aborted": True,
        "aborts": [{"step": 0, "agent": None, "reason": "no initial plan"}],
        "disturbances": [],
        "recoveries": [{"step": 2, "agent": "U", "n_star": None}],
        "sync_events": [{"step": 0, "agents": []}],
        "replans": {
            "calls": 1,
            "failed": [{"step": 0, "why": None}],
            "build_seconds": 0.1,
            "solve_seconds": 0.2,
        },
    }
    assert summary_lines("m", hand) == [
        "m: task not completed (aborted)",
        "aborts: 1",
        "  step 0, all agents: no initial plan",
        "disturbances: none",
        "recoveries: 1",
        "  step 2, agent U, n* = none",
        "sync events (step: agents in sync):",
        "  0: none",
        "replans: 1 planner calls, 1 without a plan; build 0.1 s, solve 0.2 s",
        "  step 0: no plan (no explanation given)",
    ]


def test_sweep_csv_and_lines() -> None:
    rows = [
        SweepRow(0, 0.0, 8, False, True, 0, 0),
        SweepRow(1, 0.0, 9, False, True, 1, 1),
        SweepRow(0, 0.5, None, True, False, 2, 0),
    ]
    assert sweep_csv(rows).splitlines() == [
        ",".join(COLUMNS),
        "0,0,8,false,true,0,0",
        "1,0,9,false,true,1,1",
        "0,0.5,,true,false,2,0",
    ]
    assert level_line(0.5, rows) == (
        "  level 0.5: mean task time –, 1/1 aborted, Theorem 2's conditions held in 0/1"
    )
    assert sweep_lines("s.yaml", rows, [0.0, 0.5], ["a.csv", "b.png"]) == [
        "s.yaml: 3 runs → a.csv, b.png",
        "  level 0: mean task time 8.5, 0/2 aborted, Theorem 2's conditions held in 2/2",
        level_line(0.5, rows),
    ]


def test_progress_bar_is_silent_off_a_terminal() -> None:
    out = io.StringIO()
    with progress_bar(Console(file=out), "verify", 2) as bar:
        bar.describe("first")
        bar.advance()
    assert out.getvalue() == ""
