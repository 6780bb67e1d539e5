"""``syncguard trace render TRACE -o view.html``: the self-contained HTML viewer (no browser)."""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import pytest

from syncguard.cli.main import run
from syncguard.views.viewer import script_json

ROOT = Path(__file__).resolve().parent.parent
FIG2 = ROOT / "case_studies" / "fig2_demo"
ROAD = ROOT / "case_studies" / "uav_ugv_road"
FIG2_TRACES = sorted((FIG2 / "traces").glob("*.trace.json"))
ROAD_TRACES = sorted((ROAD / "traces").glob("*.trace.json"))


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def scenario_of(trace: Path) -> Path:
    data = json.loads(trace.read_text("utf-8"))
    return ROOT / data["scenario"]["path"]


def embedded(html: str) -> dict[str, Any]:
    m = re.search(r'<script type="application/json" id="trace-data">(.*?)</script>', html, re.S)
    assert m, "no embedded data"
    data: dict[str, Any] = json.loads(m.group(1))
    return data


def assert_self_contained(html: str) -> None:
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", html, re.I)
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.I)
    assert not re.search(r"<link\b", html, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?https?:", html, re.I)
    assert "fetch(" not in html and "XMLHttpRequest" not in html
    # the only </script> closings are those of the two script elements
    assert html.count("</script>") == 2


@pytest.mark.parametrize("trace", FIG2_TRACES + ROAD_TRACES, ids=lambda p: p.name)
def test_every_case_study_trace_renders(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, trace: Path
) -> None:
    out = tmp_path / "view.html"
    code, stdout, err = cli(
        capsys, "trace", "render", str(trace), "-o", str(out), "--scenario", str(scenario_of(trace))
    )
    assert code == 0, err
    assert f"wrote {out}" in stdout
    html = out.read_text("utf-8")
    assert_self_contained(html)
    for ident in (
        'id="map"',
        'id="lanes"',
        'id="state-table"',
        'id="step-slider"',
        'id="step-label"',
        'id="jump-to-violation"',
    ):
        assert ident in html
    data = embedded(html)
    original = json.loads(trace.read_text("utf-8"))
    assert data["kind"] == "trace"
    assert data["steps"] == original["steps"]
    assert data["violation"] == original["violation"]
    assert data["agents"] == original["agents"]
    assert data["headline"].startswith(f"Violation at step {original['violation']['step']}")
    assert data["map"]["layout"] == "coords"
    nodes = data["map"]["nodes"]
    for rec in original["steps"]:
        for state in rec["realized"].values():
            assert state["node"] in nodes
    assert data["map"]["edges"] and data["map"]["sites"]
    assert not data["warnings"]


def test_map_has_regions_sync_and_sites(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    trace = ROAD_TRACES[0]
    out = tmp_path / "road.html"
    assert (
        cli(
            capsys,
            "trace",
            "render",
            str(trace),
            "-o",
            str(out),
            "--scenario",
            str(scenario_of(trace)),
        )[0]
        == 0
    )
    m = embedded(out.read_text("utf-8"))["map"]
    assert len(m["nodes"]) == 17 * 17
    assert set(m["regions"]) == {"road", "depot"}
    assert m["nodes"]["3,3"] == [3.0, 3.0]
    assert m["sync"]["A1"]["regions"] == ["depot"] and m["sync"]["A1"]["with"] == ["G0"]
    assert {s["id"] for s in m["sites"]} >= {"road1", "road9"}
    assert m["kinds"]["G0"] == "ugv"


def test_scenario_found_from_the_trace(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Without --scenario the path recorded in the trace is used (relative to the cwd)."""
    monkeypatch.chdir(ROOT)
    out = tmp_path / "v.html"
    code, _, err = cli(capsys, "trace", "render", str(FIG2_TRACES[0]), "-o", str(out))
    assert code == 0, err
    data = embedded(out.read_text("utf-8"))
    assert data["map"]["layout"] == "coords" and not data["warnings"]


def test_missing_scenario_is_a_warning_and_a_schematic_map(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "v.html"
    trace = tmp_path / "t.json"  # outside the repository: its scenario is nowhere to be found
    trace.write_bytes(FIG2_TRACES[0].read_bytes())
    code, _, err = cli(capsys, "trace", "render", str(trace), "-o", str(out))
    assert code == 0
    assert "not found" in err and "--scenario FILE" in err
    data = embedded(out.read_text("utf-8"))
    assert data["map"]["layout"] == "schematic" and data["warnings"]
    assert data["steps"][0]["realized"]["G"]["node"] in data["map"]["nodes"]


def test_run_record_renders(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    scenario = FIG2 / "scenario.yaml"
    record = tmp_path / "run.json"
    assert run(["simulate", str(scenario), "--out", str(record)]) == 0
    capsys.readouterr()
    out = tmp_path / "run.html"
    code, _, err = cli(
        capsys, "trace", "render", str(record), "-o", str(out), "--scenario", str(scenario)
    )
    assert code == 0, err
    html = out.read_text("utf-8")
    assert_self_contained(html)
    data = embedded(html)
    assert data["kind"] == "run" and data["violation"] is None
    assert data["headline"].lower().startswith("no violation: a run record")
    assert data["steps"] == json.loads(record.read_text("utf-8"))["steps"]
    assert data["map"]["layout"] == "coords"
    # without --scenario: still a page, with a warning
    code, _, err = cli(capsys, "trace", "render", str(record), "-o", str(out))
    assert code == 0 and "--scenario" in err


def test_script_json_escapes_closing_tags() -> None:
    text = script_json({"what": "</script><script>alert(1)</script> <!-- & \u2028"})
    assert "</" not in text and "<!--" not in text and "\u2028" not in text
    assert json.loads(text)["what"] == "</script><script>alert(1)</script> <!-- & \u2028"


def test_hostile_strings_stay_inside_the_data(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    trace = json.loads(FIG2_TRACES[0].read_text("utf-8"))
    trace["violation"]["what"] = "</script><script>window.pwned=1</script>"
    src = tmp_path / "t.json"
    src.write_text(json.dumps(trace), "utf-8")
    out = tmp_path / "v.html"
    assert (
        cli(
            capsys,
            "trace",
            "render",
            str(src),
            "-o",
            str(out),
            "--scenario",
            str(scenario_of(FIG2_TRACES[0])),
        )[0]
        == 0
    )
    html = out.read_text("utf-8")
    assert html.count("</script>") == 2
    assert embedded(html)["violation"]["what"] == trace["violation"]["what"]


def test_bad_trace_exit_2_located(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "v.html"
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "syncguard-trace/1",\n "steps": [}', "utf-8")
    code, _, err = cli(capsys, "trace", "render", str(bad), "-o", str(out))
    assert code == 2 and f"{bad}:2:" in err and "invalid JSON" in err
    trace = json.loads(FIG2_TRACES[0].read_text("utf-8"))
    del trace["steps"][1]["realized"]
    bad.write_text(json.dumps(trace), "utf-8")
    code, _, err = cli(capsys, "trace", "render", str(bad), "-o", str(out))
    assert code == 2 and f"{bad}: steps[1]: 'realized' is a required property" in err
    code, _, err = cli(capsys, "trace", "render", str(tmp_path / "none.json"), "-o", str(out))
    assert code == 2 and "no such file" in err
    record = {"mission": "m", "agents": ["A"], "horizon": 2, "steps": [{"step": 0}], "outcome": {}}
    bad.write_text(json.dumps(record), "utf-8")
    code, _, err = cli(capsys, "trace", "render", str(bad), "-o", str(out))
    assert code == 2 and f"{bad}: steps[0]:" in err
    assert not out.exists()


def test_output_problems_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    trace = str(FIG2_TRACES[0])
    missing = tmp_path / "no" / "such" / "dir" / "v.html"
    code, _, err = cli(capsys, "trace", "render", trace, "-o", str(missing))
    assert code == 2 and "does not exist" in err
    assert not missing.parent.exists()
    code, _, err = cli(capsys, "trace", "render", trace, "-o", str(tmp_path / "v.txt"))
    assert code == 2 and "unknown output type" in err
    assert list(tmp_path.iterdir()) == []


def test_write_is_atomic(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A failure while writing leaves the old file as it was and no temporary file."""
    from syncguard.views import files

    out = tmp_path / "v.html"
    out.write_text("old", "utf-8")

    def fail(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", fail)
    code, _, err = cli(
        capsys,
        "trace",
        "render",
        str(FIG2_TRACES[0]),
        "-o",
        str(out),
        "--scenario",
        str(scenario_of(FIG2_TRACES[0])),
    )
    assert code == 2 and "cannot write" in err and "No space left" in err
    assert out.read_text("utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["v.html"]


@pytest.mark.parametrize(
    "name", ["__DATA__", "/*__JS__*/", "__TITLE__ /*__CSS__*/", "__DATA__ /*__JS__*/"]
)
def test_a_mission_named_like_a_placeholder_keeps_the_page_whole(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str
) -> None:
    """The template is filled in one pass: a name holding a placeholder's text is data."""
    trace = FIG2_TRACES[0]
    text = scenario_of(trace).read_text("utf-8")
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(
        re.sub(r"(?m)^name: .*$", f"name: {json.dumps(name)}", text, count=1), "utf-8"
    )
    code, _, err = cli(capsys, "verify", str(scenario), "--out-dir", str(tmp_path / "t"))
    assert code in (0, 1), err
    produced = sorted((tmp_path / "t").glob("*.trace.json"))
    assert produced
    out = tmp_path / "view.html"
    code, _, err = cli(capsys, "trace", "render", str(produced[0]), "-o", str(out))
    assert code == 0, err
    html = out.read_text("utf-8")
    assert_self_contained(html)
    assert embedded(html)["scenario"]["name"] == name
    # the viewer's code and style are in the page, not the placeholders
    assert "/*__JS__*/" not in html.split("<script>", 1)[1]
    assert "<style>\n/*__CSS__*/" not in html
    assert "function" in html.split("<script>", 1)[1]
