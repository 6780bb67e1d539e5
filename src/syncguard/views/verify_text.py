"""The text report of ``syncguard verify``: a table of verdicts, a note per failed or
non-holding check, and a totals line.

:func:`text_report` is the whole report as blocks (a rich table and plain-text lines) for the
command line to print; the machine-readable formats are in :mod:`syncguard.verifier.report`.
"""

from __future__ import annotations

from collections import Counter

from rich.table import Table
from rich.text import Text

from syncguard.verifier.report import CheckResult, FileResult
from syncguard.views.printable import printable

MARKS = {True: "✓", False: "✗", None: "-"}
"""The match column: as expected, not as expected, no ``expect`` given."""

COLUMNS = (
    ("file", "left"),
    ("property", "left"),
    ("verdict", "left"),
    ("expect", "left"),
    ("match", "center"),
    ("time", "right"),
)


def summary_table(files: list[FileResult]) -> Table:
    """One row per file × check: file, property, verdict, expect, match mark, time.

    Returns
    -------
    rich.table.Table
        A borderless table; an invalid file has one ``(scenario)`` row.
    """
    table = Table(box=None, pad_edge=False, show_edge=False)
    for name, justify in COLUMNS:
        table.add_column(name, justify=justify)  # type: ignore[arg-type]
    for f in files:
        if f.problems:
            table.add_row(Text(printable(f.path)), "(scenario)", "invalid", "", MARKS[False], "")
        for c in f.checks:
            table.add_row(  # paths and labels are data: never read as rich markup
                Text(printable(f.path)),
                Text(c.label),
                c.status,
                c.expect or "",
                MARKS[c.matches] if c.verdict is not None else MARKS[False],
                f"{c.seconds:.2f} s",
            )
    return table


def note_lines(f: FileResult, c: CheckResult) -> list[str]:
    """``FILE:LINE:COL: LABEL: STATUS (expected E): REASON`` and the trace written, if any."""
    where = f"{f.path}:{c.line}:{c.column}" if c.line else f.path
    expect = f" (expected {c.expect})" if c.expect is not None and c.matches is False else ""
    lines = [f"{where}: {c.label}: {c.status}{expect}: {c.reason}"]
    if c.trace_path is not None:
        lines.append(f"  trace: {c.trace_path}")
    return lines


def totals_line(files: list[FileResult], out_dir: str) -> str:
    """Counts of the verdicts, how many were as expected, bad files, traces, total time."""
    checks = [c for f in files for c in f.checks]
    counts = Counter(c.status for c in checks)
    order = ("holds", "violated", "vacuous", "unknown", "error")
    parts = [f"{counts[s]} {s}" for s in order if counts[s] or s in ("holds", "violated")]
    expected = [c for c in checks if c.expect is not None]
    text = f"{len(checks)} check(s) in {len(files)} file(s): " + ", ".join(parts)
    if expected:
        good = sum(1 for c in expected if c.matches)
        text += f"; {good} of {len(expected)} as expected"
    bad = sum(1 for f in files if f.problems)
    if bad:
        text += f"; {bad} file(s) with problems"
    written = sum(1 for c in checks if c.trace_path)
    if written:
        text += f"; {written} trace(s) in {out_dir}"
    text += decided_by(checks)
    return text + f"; {sum(c.seconds for c in checks):.2f} s"


def decided_by(checks: list[CheckResult]) -> str:
    """``; plans: own (10), every-optimal (1); engine: explicit (10), symbolic (1)``: which
    plans the verdicts speak of and which engine decided them (docs/design.md §5)."""
    if not checks:
        return ""
    plans: Counter[str] = Counter(c.spec.plans for c in checks)
    engines: Counter[str] = Counter(
        c.verdict.coverage.method for c in checks if c.verdict is not None
    )

    def counted(counts: Counter[str]) -> str:
        return ", ".join(f"{name} ({n})" for name, n in sorted(counts.items()))

    text = f"; plans: {counted(plans)}"
    return text + (f"; engine: {counted(engines)}" if engines else "")


def text_report(files: list[FileResult], out_dir: str) -> list[Table | str]:
    """The report in print order: the table, a blank line and the notes (if any), the totals.

    Returns
    -------
    list[rich.table.Table | str]
        Strings are plain text (no markup), one line each.
    """
    noted = [(f, c) for f in files for c in f.checks if c.status != "holds" or c.failed]
    notes = [line for f, c in noted for line in note_lines(f, c)]
    blank = [""] if notes else []
    return [summary_table(files), *blank, *notes, totals_line(files, out_dir)]


__all__ = ["MARKS", "decided_by", "note_lines", "summary_table", "text_report", "totals_line"]
