"""``syncguard sweep SCENARIO``: the Fig. 3 experiment (disturbance level vs task time)."""

from __future__ import annotations

import csv
import io
import os
import sys
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import check_directory, load_or_exit, write_file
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


EXAMPLE = """\b
Example:
  syncguard sweep scenario.yaml --seeds 8 --png fig3.png
"""


def sweep_command(
    scenario: Annotated[
        str,
        typer.Argument(
            metavar="SCENARIO",
            help="Scenario file with a disturbance envelope.",
            show_default=False,
        ),
    ],
    levels: Annotated[
        str,
        typer.Option(
            "--levels",
            metavar="LEVELS",
            help="Disturbance levels between 0 and 1, separated by commas.",
        ),
    ] = "0,0.05,0.1,0.2,0.3",
    seeds: Annotated[
        int,
        typer.Option(
            "--seeds", min=1, metavar="N", help="Runs per level, with seeds from --first-seed on."
        ),
    ] = 10,
    first_seed: Annotated[
        int, typer.Option("--first-seed", metavar="N", help="The first seed.")
    ] = 0,
    jobs: Annotated[
        int,
        typer.Option(
            "--jobs",
            min=1,
            metavar="N",
            help="Worker processes.",
            show_default="the number of CPUs",
        ),
    ] = os.cpu_count() or 1,
    csv_path: Annotated[
        str, typer.Option("--csv", metavar="FILE", help="CSV file to write.")
    ] = "sweep.csv",
    png_path: Annotated[
        str | None,
        typer.Option(
            "--png", metavar="FILE", help="Also draw the plot to FILE (PNG).", show_default=False
        ),
    ] = None,
) -> None:
    """Run many seeded simulations over a grid of disturbance levels (the paper's Fig. 3).

    Writes a CSV with one row per run (seed, level, task time, aborted, whether Theorem 2's
    conditions held) and, with --png, a plot. The same seeds give the same CSV.

    Exit status: 0, or 2 for bad input (no envelope, a bad level, a missing output directory).
    """
    sc = load_or_exit(scenario)
    err = output.stderr()
    if sc.mission.envelope is None:
        err.print(f"{scenario}: disturbances.envelope: a sweep needs an envelope", markup=False)
        raise typer.Exit(BAD_INPUT)
    grid_levels = _levels(levels)
    for target in [csv_path] + ([png_path] if png_path else []):
        check_directory(target)  # before the runs, not after them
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
    write_file(csv_path, buf.getvalue(), what="CSV")
    if png_path:
        from syncguard.views.plots import sweep_plot  # matplotlib only for a picture

        picture = io.BytesIO()
        title = f"{sc.mission.name}: disturbance vs task time"
        sweep_plot(rows, sc.mission.horizon, title, picture)
        write_file(png_path, picture.getvalue(), what="plot")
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
    app.command(
        "sweep",
        cls=helptext.Command,
        short_help="Simulate seeded runs over disturbance levels (Fig. 3).",
        epilog=EXAMPLE,
    )(sweep_command)
