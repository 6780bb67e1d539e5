"""``syncguard sweep SCENARIO``: the Fig. 3 experiment (disturbance level vs task time)."""

from __future__ import annotations

import csv
import io
import os
import sys
import tempfile
from pathlib import Path
from typing import Annotated

import typer

from syncguard.cli import output
from syncguard.cli.common import load_or_exit
from syncguard.cli.exit_codes import BAD_INPUT, OK
from syncguard.verifier.sweep import COLUMNS, SweepRow, sweep


def _levels(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise typer.BadParameter("levels are numbers separated by commas, e.g. 0,0.1,0.2") from None
    if not values or any(not 0.0 <= v <= 1.0 for v in values):
        raise typer.BadParameter("every level must be between 0 and 1")
    return values


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def sweep_command(
    scenario: Annotated[str, typer.Argument(help="Scenario file (with an envelope).")],
    levels: Annotated[
        str, typer.Option("--levels", help="Disturbance levels, comma-separated, in [0, 1].")
    ] = "0,0.05,0.1,0.2,0.3",
    seeds: Annotated[
        int, typer.Option("--seeds", min=1, help="Runs per level (seeds 0..N-1).")
    ] = 10,
    first_seed: Annotated[int, typer.Option("--first-seed", help="First seed.")] = 0,
    jobs: Annotated[int, typer.Option("--jobs", min=1, help="Worker processes.")] = os.cpu_count()
    or 1,
    csv_path: Annotated[str, typer.Option("--csv", help="CSV file to write.")] = "sweep.csv",
    png_path: Annotated[
        str | None, typer.Option("--png", help="Plot to write (PNG); none if omitted.")
    ] = None,
) -> None:
    """Run many seeded simulations over a grid of disturbance levels (Fig. 3).

    Writes a CSV with one row per run (seed, level, task time, aborted, whether Theorem 2's
    conditions held) and optionally a PNG plot. The same seeds give the same CSV.
    """
    sc = load_or_exit(scenario)
    err = output.stderr()
    if sc.mission.envelope is None:
        err.print(f"{scenario}: disturbances.envelope: a sweep needs an envelope", markup=False)
        raise typer.Exit(BAD_INPUT)
    grid_levels = _levels(levels)
    targets = [Path(csv_path)] + ([Path(png_path)] if png_path else [])
    for target in targets:
        if not target.parent.exists():
            err.print(f"{target}: directory {target.parent} does not exist", markup=False)
            raise typer.Exit(BAD_INPUT)
    total = len(grid_levels) * seeds
    done = 0

    def progress(row: SweepRow) -> None:
        nonlocal done
        done += 1
        if sys.stderr.isatty():
            err.print(
                f"\r{done}/{total} runs (level {row.level:g}, seed {row.seed})",
                end="",
                markup=False,
            )

    rows = sweep(
        scenario, grid_levels, range(first_seed, first_seed + seeds), jobs=jobs, on_row=progress
    )
    if sys.stderr.isatty():
        err.print("", markup=False)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for row in rows:
        writer.writerow(row.csv_cells())
    _atomic_write(Path(csv_path), buf.getvalue().encode())
    if png_path:
        from syncguard.cli.plots import sweep_plot

        fd, tmp = tempfile.mkstemp(dir=Path(png_path).parent, suffix=".png")
        os.close(fd)
        try:
            sweep_plot(
                rows, sc.mission.horizon, f"{sc.mission.name}: disturbance vs task time", tmp
            )
            os.replace(tmp, png_path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    out = output.stdout()
    out.print(
        f"{scenario}: {len(rows)} runs → {csv_path}" + (f", {png_path}" if png_path else ""),
        markup=False,
    )
    for level in grid_levels:
        at = [r for r in rows if r.level == level]
        times = [r.task_time for r in at if r.task_time is not None and not r.aborted]
        mean = f"{sum(times) / len(times):.1f}" if times else "–"
        aborted = sum(1 for r in at if r.aborted)
        held = sum(1 for r in at if r.conditions_held)
        out.print(
            f"  level {level:g}: mean task time {mean}, {aborted}/{len(at)} aborted, "
            f"Theorem 2's conditions held in {held}/{len(at)}",
            markup=False,
        )
    raise typer.Exit(OK)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("sweep")(sweep_command)
