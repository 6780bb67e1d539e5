"""Where ``trace replay`` and ``trace render`` find a trace's recorded scenario: relative to the
trace's directory and its ancestors first, then the current directory; by SHA-256 when several
candidates exist; a message naming what was tried (and ``--scenario FILE``) when none does.
Every test runs from a temporary current directory."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

from syncguard.cli.main import run

ROOT = Path(__file__).resolve().parent.parent
E1 = ROOT / "tests" / "data" / "examples" / "e1_line_depot.yaml"
FIG2_TRACE = ROOT / "case_studies" / "fig2_demo" / "traces" / "scenario.4.sync.trace.json"
ROAD_TRACE = ROOT / "case_studies" / "uav_ugv_road" / "traces" / "scenario_deep.0.sync.trace.json"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def embedded(html: str) -> dict[str, Any]:
    m = re.search(r'<script type="application/json" id="trace-data">(.*?)</script>', html, re.S)
    assert m, "no embedded data"
    data: dict[str, Any] = json.loads(m.group(1))
    return data


@pytest.fixture()
def project(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> Path:
    """``project/cases/e1.yaml`` and a sync trace of it that ``verify``, run in ``project``,
    wrote to ``project/checked/in/traces/`` (recorded path ``cases/e1.yaml``, relative to
    the project root, three levels above the trace). The current directory is then ``elsewhere``."""
    root = tmp_path / "project"
    (root / "cases").mkdir(parents=True)
    shutil.copy(E1, root / "cases" / "e1.yaml")
    monkeypatch.chdir(root)
    out = "checked/in/traces"
    assert (
        run(["verify", "cases/e1.yaml", "--property", "sync", "--agent", "U", "--out-dir", out])
        == 1
    )
    trace = root / out / "e1.0.sync.trace.json"
    assert json.loads(trace.read_text("utf-8"))["scenario"]["path"] == "cases/e1.yaml"
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    capsys.readouterr()
    return root


TRACE = Path("checked/in/traces/e1.0.sync.trace.json")


def test_checked_in_trace_replays_from_another_directory(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The issue's case: a case-study trace records a path relative to the repository root."""
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, "trace", "replay", str(FIG2_TRACE))
    assert code == 0, out + err
    assert f"replayed against {ROOT / 'case_studies/fig2_demo/scenario.yaml'}" in out
    # a relative trace path from a directory below the repository root
    monkeypatch.chdir(ROOT / "docs")
    rel = Path("..") / FIG2_TRACE.relative_to(ROOT)
    code, out, err = cli(capsys, "trace", "replay", str(rel))
    assert code == 0, out + err


def test_road_trace_replays_from_a_subdirectory_in_a_subprocess(tmp_path: Path) -> None:
    """The command line of the issue, from a directory that is not the repository root."""
    import subprocess
    import sys

    rel = Path("..") / ROAD_TRACE.relative_to(ROOT)
    proc = subprocess.run(
        [sys.executable, "-m", "syncguard", "trace", "replay", str(rel)],
        cwd=ROOT / "docs",
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "confirmed" in proc.stdout


def test_checked_in_trace_renders_its_map_from_another_directory(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, "trace", "render", str(FIG2_TRACE), "-o", "v.html")
    assert code == 0, err
    assert "warning" not in err
    data = embedded((tmp_path / "v.html").read_text("utf-8"))
    assert data["map"]["layout"] == "coords" and not data["warnings"]
    assert data["scenario"]["path"] == str(ROOT / "case_studies" / "fig2_demo" / "scenario.yaml")


def test_found_relative_to_an_ancestor_of_the_trace(
    capsys: pytest.CaptureFixture[str], project: Path
) -> None:
    code, out, err = cli(capsys, "trace", "replay", str(project / TRACE))
    assert code == 0, out + err
    assert f"against {project / 'cases' / 'e1.yaml'}" in out


def test_found_relative_to_the_current_directory(
    capsys: pytest.CaptureFixture[str],
    project: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The trace moved away from the project; run from the project root, the cwd answers."""
    moved = tmp_path / "mail" / "t.json"
    moved.parent.mkdir()
    shutil.copy(project / TRACE, moved)
    monkeypatch.chdir(project)
    code, out, err = cli(capsys, "trace", "replay", str(moved))
    assert code == 0, out + err
    assert "against cases/e1.yaml" in out


def test_trace_directory_is_tried_before_the_current_directory(
    capsys: pytest.CaptureFixture[str], project: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Two genuine copies: the one near the trace wins over the current directory's."""
    other = project / "checked" / "cases"
    other.mkdir()
    shutil.copy(E1, other / "e1.yaml")
    monkeypatch.chdir(project)
    code, out, err = cli(capsys, "trace", "replay", str(TRACE))
    assert code == 0, out + err
    assert "against checked/cases/e1.yaml" in out


def test_sha256_picks_among_several_candidates(
    capsys: pytest.CaptureFixture[str], project: Path
) -> None:
    """A nearer file with the same relative path but other bytes is passed over."""
    decoy = project / "checked" / "in" / "cases" / "e1.yaml"
    decoy.parent.mkdir()
    decoy.write_text(E1.read_text("utf-8").replace("horizon: 6", "horizon: 7"), "utf-8")
    code, out, err = cli(capsys, "trace", "replay", str(project / TRACE))
    assert code == 0, out + err
    assert f"against {project / 'cases' / 'e1.yaml'}" in out
    # with the genuine one gone, the only candidate is used, and replay says it differs
    (project / "cases" / "e1.yaml").unlink()
    code, out, err = cli(capsys, "trace", "replay", str(project / TRACE))
    assert code == 1, out + err
    assert "SHA-256 differs" in out


def test_not_found_names_what_was_tried_and_suggests_scenario(
    capsys: pytest.CaptureFixture[str], project: Path, tmp_path: Path
) -> None:
    (project / "cases" / "e1.yaml").unlink()
    trace = project / TRACE
    code, out, err = cli(capsys, "trace", "replay", str(trace))
    assert code == 2 and not out
    message = " ".join(err.split())  # rich may wrap a long line
    assert message.startswith(f"{trace}: scenario cases/e1.yaml: not found relative to")
    assert f"tried {trace.parent}, {trace.parent.parent}," in message
    assert f"{project}, {tmp_path}," in message
    assert f"{tmp_path / 'elsewhere'} (the current directory)" in message
    assert message.endswith("give --scenario FILE")
    # --scenario is the way out
    code, out, err = cli(capsys, "trace", "replay", str(trace), "--scenario", str(E1))
    assert code == 0, out + err
    # render still draws a page, with the same explanation as a warning
    code, _, err = cli(capsys, "trace", "render", str(trace), "-o", "v.html")
    assert code == 0
    warning = " ".join(err.split())
    assert "warning: scenario cases/e1.yaml: not found relative to" in warning
    assert "give --scenario FILE for the map" in warning
    data = embedded((tmp_path / "elsewhere" / "v.html").read_text("utf-8"))
    assert data["map"]["layout"] == "schematic" and data["warnings"]


def test_absolute_recorded_path_that_is_gone(
    capsys: pytest.CaptureFixture[str], project: Path, tmp_path: Path
) -> None:
    data = json.loads((project / TRACE).read_text("utf-8"))
    gone = tmp_path / "gone" / "e1.yaml"
    data["scenario"]["path"] = str(gone)
    trace = tmp_path / "abs.json"
    trace.write_text(json.dumps(data), "utf-8")
    code, _, err = cli(capsys, "trace", "replay", str(trace))
    assert code == 2
    assert " ".join(err.split()) == f"{trace}: scenario {gone}: no such file; give --scenario FILE"
