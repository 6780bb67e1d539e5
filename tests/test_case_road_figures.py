"""The road mission's Fig. 3 redone under the random model
(``python -m case_studies.uav_ugv_road.figures fig3-random``): the level scenarios, the plot
and table made from the checked-in CSV, and that CSV's runs made again."""

from __future__ import annotations

import csv
import io
import statistics
from pathlib import Path

import pytest
from case_studies.uav_ugv_road import figures

from syncguard.scenario import load_scenario
from syncguard.verifier.estimate import Question, estimate
from syncguard.views.estimate_report import run_cells

CSV = figures.FIGURES / "fig3_random.csv"


def _records() -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(CSV.read_text("utf-8"))))


def test_a_level_scenario_is_the_mission_with_only_the_random_model(tmp_path: Path) -> None:
    original = load_scenario(figures.SCENARIO)
    sc = load_scenario(figures.random_level_scenario(0.05, tmp_path))
    mission = sc.mission
    assert sc.checks == () and sc.estimates == () and mission.schedule == ()
    assert mission.agents == original.mission.agents
    graph, same = mission.graph, original.mission.graph  # Graph compares by identity
    assert (graph.nodes, graph.edges, graph.regions) == (same.nodes, same.edges, same.regions)
    assert mission.envelope == original.mission.envelope  # verify's envelope is untouched
    model = mission.random_model
    assert model is not None
    (kind,) = model.kinds
    assert (kind.kind, kind.probability) == ("uav", 0.05)


def test_the_checked_in_csv_covers_every_level_with_the_stated_runs() -> None:
    records = _records()
    assert list(records[0]) == list(figures.FIG3_RANDOM_COLUMNS)
    levels = sorted({float(r["level"]) for r in records})
    assert levels == [0.0, 0.02, 0.05, 0.1, 0.2]
    for level in levels:
        runs = [int(r["run"]) for r in records if float(r["level"]) == level]
        assert runs == list(range(len(runs))) and len(runs) >= 20
    # no gust at level 0, and ten times the probability gives more gusts per run
    assert all(r["disturbances"] == "0" for r in records if float(r["level"]) == 0)
    mean = {
        level: statistics.mean(
            int(r["disturbances"]) for r in records if float(r["level"]) == level
        )
        for level in levels
    }
    assert mean[0.2] > mean[0.02] > 0


def test_the_plot_and_table_are_made_from_the_csv(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(figures, "FIGURES", tmp_path)
    table = figures.fig3_random_plot(CSV.read_text("utf-8"))
    png = tmp_path / "fig3_random.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    records = _records()
    levels = sorted({float(r["level"]) for r in records})
    assert len(table) == 2 + len(levels)
    for line, level in zip(table[2:], levels, strict=True):
        mine = [r for r in records if float(r["level"]) == level]
        met = sum(r["met"] == "true" for r in mine)
        assert line.startswith(f"| {level:g} | {len(mine)} | {met}/{len(mine)} [")


@pytest.mark.slow
def test_the_csv_runs_are_made_again(tmp_path: Path) -> None:
    """Two runs of the checked-in CSV (level 0.05, runs 0 and 1) made again from scratch:
    the figure is the executor's, not a hand-made table (runs are a fact of the scenario)."""
    sc = load_scenario(figures.random_level_scenario(0.05, tmp_path))
    result = estimate(sc, Question("task", runs=2), jobs=1)
    again = [["0.05", *run_cells(o)] for o in result.outcomes]
    recorded = [
        [r[c] for c in figures.FIG3_RANDOM_COLUMNS]
        for r in _records()
        if r["level"] == "0.05" and int(r["run"]) < 2
    ]
    assert again == recorded
