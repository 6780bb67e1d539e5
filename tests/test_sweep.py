"""``syncguard sweep``: one CSV row per real run, reproducible, and a plot."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from syncguard.cli.main import run
from syncguard.scenario import load_scenario
from syncguard.verifier.sweep import COLUMNS, run_one, sweep

FIG2 = Path(__file__).parents[1] / "case_studies" / "fig2_demo" / "scenario.yaml"


def test_sweep_rows_come_from_real_runs() -> None:
    rows = sweep(str(FIG2), [0.0, 1.0], range(3), jobs=1)
    assert [(r.level, r.seed) for r in rows] == [
        (0.0, 0),
        (0.0, 1),
        (0.0, 2),
        (1.0, 0),
        (1.0, 1),
        (1.0, 2),
    ]
    undisturbed = [r for r in rows if r.level == 0.0]
    # level 0: the undisturbed run of the storyline: task time 5, nothing happens
    assert {(r.task_time, r.aborted, r.disturbances, r.conditions_held) for r in undisturbed} == {
        (5, False, 0, True)
    }
    # level 1: every run takes the envelope's one event
    assert all(r.disturbances == 1 for r in rows if r.level == 1.0)
    mission = load_scenario(FIG2).mission
    assert run_one(mission, 1.0, 2) == rows[-1]


def test_sweep_is_the_same_with_more_workers() -> None:
    one = sweep(str(FIG2), [0.5], range(4), jobs=1)
    two = sweep(str(FIG2), [0.5], range(4), jobs=2)
    assert one == two


def test_sweep_command_writes_csv_and_png(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out_csv, out_png = tmp_path / "s.csv", tmp_path / "s.png"
    args = ["sweep", str(FIG2), "--levels", "0,0.5", "--seeds", "3", "--jobs", "1"]
    assert run([*args, "--csv", str(out_csv), "--png", str(out_png)]) == 0
    first = out_csv.read_text()
    rows = list(csv.reader(first.splitlines()))
    assert tuple(rows[0]) == COLUMNS
    assert len(rows) == 1 + 2 * 3
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out_png.stat().st_size > 10_000
    assert run([*args, "--csv", str(out_csv)]) == 0
    assert out_csv.read_text() == first  # same seeds, same CSV
    assert "level 0: mean task time 5.0, 0/3 aborted" in capsys.readouterr().out


def test_sweep_bad_levels_exit_2(tmp_path: Path) -> None:
    assert run(["sweep", str(FIG2), "--levels", "0,2", "--csv", str(tmp_path / "x.csv")]) == 2
    assert not (tmp_path / "x.csv").exists()
    assert run(["sweep", str(FIG2), "--csv", str(tmp_path / "no" / "x.csv")]) == 2
