"""``syncguard sweep SCENARIO``: the Fig. 3 experiment (disturbance level vs task time)."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from typing import Annotated

import typer
from rich.console import Console

from syncguard.cli import helptext, output
from syncguard.cli.common import (
    MAX_JOBS,
    OptionValueError,
    check_directory,
    exit_130_on_ctrl_c,
    fail,
    load_or_exit,
    shown_value,
    whole_option,
    write_file,
)
from syncguard.cli.exit_codes import OK
from syncguard.scenario import Scenario
from syncguard.verifier.sweep import SweepRow, sweep
from syncguard.views.sweep_report import sweep_csv, sweep_lines


def _levels(text: str) -> list[float]:
    """The levels of ``--levels``, or the one-line usage error (exit 2)."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise OptionValueError(
            "--levels: levels are numbers separated by commas, e.g. 0,0.1,0.2, "
            f"not {shown_value(text)!r}"
        ) from None
    if not values or any(not 0.0 <= v <= 1.0 for v in values):  # nan is refused too
        raise OptionValueError(
            f"--levels: every level must be between 0 and 1, not {shown_value(text)}"
        )
    return values


EXAMPLE = """\b
Example:
  syncguard sweep scenario.yaml --seeds 8 --png fig3.png
"""

ScenarioArg = Annotated[
    str,
    typer.Argument(
        metavar="SCENARIO",
        help="Scenario file with a disturbance envelope.",
        show_default=False,
    ),
]
LevelsOpt = Annotated[
    str,
    typer.Option(
        "--levels",
        metavar="LEVELS",
        help="Disturbance levels between 0 and 1, separated by commas.",
    ),
]
MAX_SEEDS = 1_000_000
"""The most runs per level ``--seeds`` takes."""
SeedsOpt = Annotated[
    int,
    typer.Option(
        "--seeds",
        metavar="N",
        help=f"Runs per level (at most {MAX_SEEDS}), with seeds from --first-seed on.",
        parser=whole_option("--seeds", low=1, high=MAX_SEEDS),
    ),
]
FirstSeedOpt = Annotated[
    int,
    typer.Option(
        "--first-seed", metavar="N", help="The first seed.", parser=whole_option("--first-seed")
    ),
]
CPUS = min(os.cpu_count() or 1, MAX_JOBS)
"""The default of ``--jobs``."""
JobsOpt = Annotated[
    int,
    typer.Option(
        "--jobs",
        metavar="N",
        help=f"Worker processes (at most {MAX_JOBS}).",
        show_default="the number of CPUs",
        parser=whole_option("--jobs", low=1, high=MAX_JOBS),
    ),
]
CsvOpt = Annotated[str, typer.Option("--csv", metavar="FILE", help="CSV file to write.")]
PngOpt = Annotated[
    str | None,
    typer.Option(
        "--png", metavar="FILE", help="Also draw the plot to FILE (PNG).", show_default=False
    ),
]


def sweep_command(
    scenario: ScenarioArg,
    levels: LevelsOpt = "0,0.05,0.1,0.2,0.3",
    seeds: SeedsOpt = 10,
    first_seed: FirstSeedOpt = 0,
    jobs: JobsOpt = CPUS,
    csv_path: CsvOpt = "sweep.csv",
    png_path: PngOpt = None,
) -> None:
    """Run many seeded simulations over a grid of disturbance levels (the paper's Fig. 3).

    Writes a CSV with one row per run (seed, level, task time, aborted, whether Theorem 2's
    conditions held) and, with --png, a plot. The same seeds give the same CSV.

    Exit status: 0, 2 for bad input (no envelope, a bad level, an output file that cannot be
    written), 130 when interrupted and 143 when terminated (every worker is stopped and no
    file is written).
    """
    with exit_130_on_ctrl_c(end_line=True):
        _sweep(scenario, levels, seeds, first_seed, jobs, csv_path, png_path)
    raise typer.Exit(OK)


def _sweep(
    scenario: str,
    levels: str,
    seeds: int,
    first_seed: int,
    jobs: int,
    csv_path: str,
    png_path: str | None,
) -> None:
    """:func:`sweep_command`: the runs, then the files and the summary."""
    sc = load_or_exit(scenario)
    if sc.mission.envelope is None:
        raise fail(f"{scenario}: disturbances.envelope: a sweep needs an envelope")
    grid_levels = _levels(levels)
    written = [csv_path] + ([png_path] if png_path is not None else [])
    for target in written:
        check_directory(target)  # before the runs, not after them
    err = output.stderr()
    seed_range = range(first_seed, first_seed + seeds)
    on_row = _progress(err, len(grid_levels) * seeds)
    rows = sweep(scenario, grid_levels, seed_range, jobs=jobs, on_row=on_row)
    if sys.stderr.isatty():
        err.print("", markup=False)
    # both drawn before either is written: a failure or a Ctrl-C while drawing writes nothing
    table = sweep_csv(rows)
    picture = _plot(sc, rows) if png_path is not None else None
    write_file(csv_path, table, what="CSV")
    if png_path is not None and picture is not None:
        write_file(png_path, picture, what="plot")
    output.print_blocks(output.stdout(), sweep_lines(scenario, rows, grid_levels, written))


def _progress(err: Console, total: int) -> Callable[[SweepRow], None]:
    """A callback that counts the runs on a terminal's standard error, in place."""
    done = 0

    def show(row: SweepRow) -> None:
        nonlocal done
        done += 1
        if sys.stderr.isatty():
            text = f"\r{done}/{total} runs (level {row.level:g}, seed {row.seed})"
            err.print(text, end="", markup=False)

    return show


def _plot(sc: Scenario, rows: list[SweepRow]) -> bytes:
    """The sweep's plot as PNG bytes."""
    from syncguard.views.plots import sweep_png  # matplotlib only for a picture

    title = f"{sc.mission.name}: disturbance vs task time"
    return sweep_png(rows, sc.mission.horizon, title)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "sweep",
        cls=helptext.Command,
        short_help="Simulate seeded runs over disturbance levels (Fig. 3).",
        epilog=EXAMPLE,
    )(sweep_command)
