"""The report of ``syncguard simulate``: what happened in a run, as JSON data
(:func:`run_summary`) and as text (:func:`summary_lines`)."""

from __future__ import annotations

from syncguard.executor import Run
from syncguard.executor.serialize import outcome_data
from syncguard.planner import SyncPlanner


def run_summary(result: Run, planner: SyncPlanner) -> dict[str, object]:
    """Task time and aborts, sync events, disturbances, recoveries and the planner's calls.

    Returns
    -------
    dict
        The JSON summary printed by ``simulate --json``.
    """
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


def summary_lines(name: str, s: dict[str, object]) -> list[str]:
    """The summary :func:`run_summary` of mission ``name`` as lines of text; never Python's
    ``None`` for a missing value."""
    task_time = s["task_time"]
    verdict = f"task time {task_time}" if task_time is not None else "task not completed"
    lines = [f"{name}: {verdict}{' (aborted)' if s['aborted'] else ''}"]
    for key, line in (
        ("aborts", _abort_line),
        ("disturbances", _row_line),
        ("recoveries", _row_line),
    ):
        rows = s[key]
        assert isinstance(rows, list)
        lines.append(f"{key}: {len(rows) or 'none'}")
        lines.extend("  " + line(row) for row in rows)
    events = s["sync_events"]
    assert isinstance(events, list)
    lines.append("sync events (step: agents in sync):")
    lines.extend(f"  {row['step']}: {' '.join(row['agents']) or 'none'}" for row in events)
    replans = s["replans"]
    assert isinstance(replans, dict)
    lines.append(
        f"replans: {replans['calls']} planner calls, {len(replans['failed'])} without a plan; "
        f"build {replans['build_seconds']} s, solve {replans['solve_seconds']} s"
    )
    for row in replans["failed"]:
        why = row["why"] or "no plan (no explanation given)"
        lines.append(f"  step {row['step']}: {why}")
    return lines


__all__ = ["LABELS", "run_summary", "summary_lines"]
