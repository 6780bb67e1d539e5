"""The outputs of ``syncguard sweep``: the CSV of its runs and the summary per level (the
plot is :func:`syncguard.views.plots.sweep_plot`)."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence

from syncguard.verifier.sweep import COLUMNS, SweepRow


def sweep_csv(rows: Sequence[SweepRow]) -> str:
    """The CSV text: a header of :data:`~syncguard.verifier.sweep.COLUMNS`, a line per run."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(row.csv_cells())
    return buf.getvalue()


def level_line(level: float, rows: Sequence[SweepRow]) -> str:
    """Mean task time of the completed runs at ``level``, aborts and Theorem 2's conditions."""
    at = [r for r in rows if r.level == level]
    times = [r.task_time for r in at if r.task_time is not None and not r.aborted]
    mean = f"{sum(times) / len(times):.1f}" if times else "–"
    aborted = sum(1 for r in at if r.aborted)
    held = sum(1 for r in at if r.conditions_held)
    return (
        f"  level {level:g}: mean task time {mean}, {aborted}/{len(at)} aborted, "
        f"Theorem 2's conditions held in {held}/{len(at)}"
    )


def sweep_lines(
    scenario: str,
    rows: Sequence[SweepRow],
    levels: Sequence[float],
    written: Sequence[str],
) -> list[str]:
    """What ``sweep`` prints: the runs and the files ``written``, then a line per level."""
    head = f"{scenario}: {len(rows)} runs → {', '.join(written)}"
    return [head, *(level_line(level, rows) for level in levels)]


__all__ = ["level_line", "sweep_csv", "sweep_lines"]
