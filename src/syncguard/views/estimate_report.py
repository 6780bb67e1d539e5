"""The outputs of ``syncguard estimate``: text lines, the JSON document and the CSV of runs.

Nothing here depends on time or on the number of workers: the same scenario and options give
the same bytes.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from typing import Any

from syncguard.scenario import EstimateEntry, Scenario
from syncguard.verifier.estimate import Estimate, Question, RunOutcome
from syncguard.views.printable import printable

FORMAT = "syncguard-estimate/1"

_METHOD_NAMES = {"clopper-pearson": "Clopper–Pearson", "wilson": "Wilson"}

RUN_COLUMNS = ("run", "met", "vacuous", "aborted", "task_time", "conditions_held", "disturbances")


def _fraction(value: float) -> str:
    return f"{value:.3f}"


def estimate_lines(estimate: Estimate, entry: EstimateEntry | None = None) -> list[str]:
    """Two or three indented lines: the estimate with its interval, the runs (and the
    ``check:`` entry asked, if one did), the decision."""
    q = estimate.question
    lines = []
    what = printable(q.label().split(" >=")[0].split(" <=")[0])
    if estimate.interval is not None and estimate.probability is not None:
        iv = estimate.interval
        lines.append(
            f"  {what} = {_fraction(estimate.probability)}  "
            f"[{_fraction(iv.low)}, {_fraction(iv.high)}] at {iv.confidence:g} confidence "
            f"({_METHOD_NAMES[iv.method]})"
        )
    else:
        lines.append(f"  {what}: no run")
    runs = f"    {estimate.successes}/{estimate.runs} runs met it, seed {q.seed}"
    if estimate.aborted:
        runs += f"; {estimate.aborted} aborted"
    if estimate.vacuous:
        runs += f"; {estimate.vacuous} vacuous"
    if entry is not None:
        runs += f" (check[{entry.index}], line {entry.location.line})"
    lines.append(runs)
    if q.threshold is not None or estimate.status in ("unknown", "vacuous"):
        lines.append(f"    {estimate.status}: {estimate.reason}")
    return lines


def estimates_text(
    scenario: Scenario,
    estimates: Sequence[Estimate],
    entries: Sequence[EstimateEntry | None] = (),
) -> list[str]:
    """What ``estimate`` prints: the scenario, then each estimate (``entries[i]``: the
    ``check:`` entry that asked estimate ``i``, if one did)."""
    head = f"{printable(scenario.mission.name)} ({printable(scenario.path)}): random disturbances"
    out = [head]
    for i, e in enumerate(estimates):
        out.extend(estimate_lines(e, entries[i] if i < len(entries) else None))
    return out


def question_data(q: Question) -> dict[str, Any]:
    data: dict[str, Any] = {"of": q.event}
    if q.agent is not None:
        data["agent"] = q.agent
    if q.max_steps is not None:
        data["max_steps"] = q.max_steps
    if q.threshold is not None:
        data[q.direction] = q.threshold
        data["indifference"] = q.indifference
        data["alpha"] = q.alpha
        data["beta"] = q.beta
    if q.width is not None:
        data["width"] = q.width
    data["confidence"] = q.confidence
    data["interval"] = q.method
    data["max_runs" if q.sequential else "runs"] = q.limit
    data["seed"] = q.seed
    return data


def estimate_data(estimate: Estimate, entry: EstimateEntry | None = None) -> dict[str, Any]:
    iv = estimate.interval
    check = None
    if entry is not None:
        check = {"index": entry.index, "line": entry.location.line}
    return {
        "question": question_data(estimate.question),
        "check": check,
        "status": estimate.status,
        "reason": estimate.reason,
        "stopped_by": estimate.stopped_by,
        "runs": estimate.runs,
        "successes": estimate.successes,
        "probability": estimate.probability,
        "interval": None if iv is None else {"low": iv.low, "high": iv.high},
        "aborted": estimate.aborted,
        "vacuous": estimate.vacuous,
        "log_ratio": estimate.log_ratio,
    }


def estimates_json(
    scenario: Scenario,
    estimates: Sequence[Estimate],
    entries: Sequence[EstimateEntry | None] = (),
) -> dict[str, Any]:
    """The JSON document of ``estimate --format json`` (``format: syncguard-estimate/1``)."""
    return {
        "format": FORMAT,
        "scenario": {
            "path": scenario.path,
            "sha256": scenario.sha256,
            "name": scenario.mission.name,
        },
        "estimates": [
            estimate_data(e, entries[i] if i < len(entries) else None)
            for i, e in enumerate(estimates)
        ],
    }


def runs_csv(estimates: Sequence[Estimate]) -> str:
    """One line per run of each estimate (``estimate --csv``), with the estimate's number."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(("estimate", *RUN_COLUMNS))
    for i, e in enumerate(estimates):
        for o in e.outcomes:
            writer.writerow((str(i), *run_cells(o)))
    return buf.getvalue()


def run_cells(o: RunOutcome) -> list[str]:
    """The cells of :data:`RUN_COLUMNS` for one run."""
    return [
        str(o.run),
        str(o.met).lower(),
        str(o.vacuous).lower(),
        str(o.aborted).lower(),
        "" if o.task_time is None else str(o.task_time),
        str(o.conditions_held).lower(),
        str(o.disturbances),
    ]


__all__ = [
    "FORMAT",
    "RUN_COLUMNS",
    "estimate_data",
    "estimates_json",
    "estimates_text",
    "run_cells",
    "runs_csv",
]
