"""Graph renders with graphviz: plan versions of traces, scenario maps (``syncguard render``)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import graphviz
import pytest

from syncguard.cli.main import run
from syncguard.model import Agent, Graph, Mission
from syncguard.model.exceptions import SyncguardError, TraceError
from syncguard.scenario import load_scenario
from syncguard.verifier.trace import RunRecord, load_trace, load_trace_or_run
from syncguard.views.dot import GraphvizNotFound, RenderError
from syncguard.views.plan_versions import VIOLATION, plan_versions, render_plan_versions
from syncguard.views.scenario_map import render_scenario, scenario_dot

ROOT = Path(__file__).resolve().parent.parent
TRACES = sorted(ROOT.glob("case_studies/*/traces/*.trace.json"))
SHARED = Path("/work/shared/examples")
SCENARIOS = sorted(
    [
        *ROOT.glob("case_studies/*/scenario*.yaml"),
        *(ROOT / "tests" / "data" / "examples").glob("*.yaml"),
        *(SHARED.glob("*.yaml") if SHARED.is_dir() else []),
    ]
)
FIG2 = ROOT / "case_studies" / "fig2_demo"
FIG2_SYNC = FIG2 / "traces" / "scenario.4.sync.trace.json"
ROAD = ROOT / "case_studies" / "uav_ugv_road" / "scenario.yaml"
MALFORMED = ROOT / "tests" / "data" / "malformed"

needs_dot = pytest.mark.skipif(
    shutil.which("dot") is None or shutil.which("neato") is None,
    reason="graphviz's programs are not installed",
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _load(path: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(path.read_text("utf-8"))
    return data


def _svg_text(path: Path) -> str:
    """All text of an SVG file (it must parse as XML)."""
    root = ET.parse(path).getroot()
    assert root.tag.endswith("svg")
    return " ".join(t for t in root.itertext())


def _no_temp_files(directory: Path) -> None:
    assert not [p for p in directory.iterdir() if p.name.endswith(".tmp")]


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_corpus_is_there() -> None:
    assert len(TRACES) >= 4
    assert any("uav_ugv_road" in str(p) for p in TRACES)
    assert len(SCENARIOS) >= 6


# -- plan versions ---------------------------------------------------------------------------


@needs_dot
@pytest.mark.parametrize("trace_path", TRACES, ids=lambda p: f"{p.parent.parent.name}/{p.name}")
def test_every_case_study_trace_renders(trace_path: Path, tmp_path: Path) -> None:
    trace = _load(trace_path)
    typed = load_trace(trace_path)
    svg = tmp_path / "plans.svg"
    png = tmp_path / "plans.png"
    assert render_plan_versions(typed, str(svg)) == [str(svg)]
    assert render_plan_versions(typed, str(png)) == [str(png)]
    assert png.read_bytes()[:8] == PNG_MAGIC
    text = _svg_text(svg)
    for agent in trace["agents"]:
        assert agent in text
    assert "planner" in text
    assert f"violation at step {trace['violation']['step']}" in text
    _no_temp_files(tmp_path)


def test_plan_versions_of_the_fig2_sync_trace() -> None:
    """Hand-checked against the trace: A2 is pushed at step 2 and recovers (n* = 4); A1 and
    A2 sync at depots at steps 4 (both), 5 (A1), 6 and 7 (A2); G syncs every step."""
    pv = plan_versions(load_trace(FIG2_SYNC))
    assert pv.agents == ("G", "A1", "A2")
    assert pv.steps == tuple(range(9))
    assert all(c.new for c in pv.planner)
    assert [c.plan_start for c in pv.planner] == list(range(9))
    new = {a: [k for k, c in enumerate(pv.lanes[a]) if c.new] for a in pv.agents}
    assert new == {"G": list(range(9)), "A1": [0, 4, 5], "A2": [0, 2, 4, 6, 7]}
    assert [c.version for c in pv.lanes["A2"]] == [0, 0, 1, 1, 2, 2, 3, 4, 4]
    a2 = pv.lanes["A2"][2]
    assert (a2.origin, a2.n_star, a2.node, a2.violation, a2.source) == (
        "recovery",
        4,
        "e1",
        True,
        None,
    )
    assert pv.lanes["A1"][6].source == 5  # A1 still flies τ^5 at step 6
    assert set(pv.deliveries) == {(k, "G") for k in range(9)} | {
        (0, "A1"),
        (0, "A2"),
        (4, "A1"),
        (4, "A2"),
        (5, "A1"),
        (6, "A2"),
        (7, "A2"),
    }
    assert (pv.violation_step, pv.violation_agent) == (2, "A2")


def test_plan_versions_dot_source(tmp_path: Path) -> None:
    out = tmp_path / "plans.dot"
    assert render_plan_versions(load_trace(FIG2_SYNC), str(out)) == [str(out)]
    src = out.read_text("utf-8")
    assert src.startswith("digraph plan_versions {")
    # rows: P (planner), A0 = G, A1 = A1, A2 = A2; columns 0..8
    for row in ("P", "A0", "A1", "A2"):
        for j in range(9):
            assert f"  {row}_{j} [" in src
    # sync deliveries: planner at step k -> the agent's new version at step k
    edges = {line.split(" [")[0].strip() for line in src.splitlines() if "#1f5fbf" in line}
    expected = {f"P_{k} -> A0_{k}" for k in range(9)} | {
        f"P_{k} -> A{i}_{k}" for k, i in [(0, 1), (0, 2), (4, 1), (4, 2), (5, 1), (6, 2), (7, 2)]
    }
    assert edges == expected
    # the recovery and the violation at step 2
    a2_2 = next(line for line in src.splitlines() if line.startswith("  A2_2 ["))
    assert "n*=4" in a2_2 and VIOLATION in a2_2 and 'penwidth="3"' in a2_2
    assert '"2 ✗"' in src
    # one rank per step, rows kept in order
    assert "{ rank=same; step_2; P_2; A0_2; A1_2; A2_2; }" in src
    assert "step_2 -> P_2 -> A0_2 -> A1_2 -> A2_2 [style=invis];" in src


@needs_dot
def test_a_simulate_run_record_renders(tmp_path: Path) -> None:
    record = tmp_path / "run.json"
    assert run(["simulate", str(FIG2 / "scenario.yaml"), "--out", str(record)]) == 0
    data = _load(record)
    typed = load_trace_or_run(record)
    assert isinstance(typed, RunRecord) and typed.to_data() == data
    pv = plan_versions(typed)
    assert pv.violation_step is None
    assert pv.title == "fig2-demo"
    out = tmp_path / "run.svg"
    render_plan_versions(typed, str(out))
    text = _svg_text(out)
    assert all(a in text for a in data["agents"])
    assert "violation at step" not in text


def test_not_a_trace_or_run_record_is_a_located_trace_error(tmp_path: Path) -> None:
    """What the renderers draw is decoded first, by the one reader of the format."""
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "syncguard-trace/1"}', "utf-8")
    with pytest.raises(TraceError, match="required property"):
        load_trace_or_run(bad)
    run_record = tmp_path / "run.json"
    run_record.write_text(
        '{"mission": "m", "agents": ["A"], "horizon": 1, "steps": [{"step": 0}], '
        '"outcome": {"task_time": null, "aborted": false, "aborts": []}}',
        "utf-8",
    )
    with pytest.raises(TraceError, match=r"steps\[0\]"):
        load_trace_or_run(run_record)


def test_bad_output_paths(tmp_path: Path) -> None:
    trace = load_trace(FIG2_SYNC)
    with pytest.raises(RenderError, match="does not exist"):
        render_plan_versions(trace, str(tmp_path / "missing" / "x.svg"))
    with pytest.raises(RenderError, match=r"use \.svg, \.png or \.dot"):
        render_plan_versions(trace, str(tmp_path / "x.pdf"))
    assert not list(tmp_path.iterdir())
    assert issubclass(RenderError, SyncguardError)


# -- scenario maps -------------------------------------------------------------------------


def _scenario_id(path: Path) -> str:
    return f"{path.parent.name}/{path.name}"


@needs_dot
@pytest.mark.parametrize("scenario", SCENARIOS, ids=_scenario_id)
def test_every_scenario_renders(
    scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mission = load_scenario(scenario).mission
    svg = tmp_path / "map.svg"
    png = tmp_path / "map.png"
    code, out, err = cli(capsys, "render", str(scenario), "-o", str(svg))
    assert (code, err) == (0, "")
    assert f"wrote {svg}" in out
    assert cli(capsys, "render", str(scenario), "-o", str(png))[0] == 0
    assert png.read_bytes()[:8] == PNG_MAGIC
    text = _svg_text(svg)
    assert mission.name in text
    for agent in mission.agent_names:
        assert agent in text
    for site in mission.all_sites:
        assert site.id in text
    for region in mission.graph.regions:
        assert f"region {region}" in text
    _no_temp_files(tmp_path)


def test_scenario_dot_small_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "map.dot"
    assert cli(capsys, "render", str(FIG2 / "scenario.yaml"), "-o", str(out))[0] == 0
    src = out.read_text("utf-8")
    assert src.startswith("graph scenario {")
    mission = load_scenario(FIG2 / "scenario.yaml").mission
    for v in mission.graph.nodes:
        assert f'  "{v}" [' in src
    for a, b in mission.graph.edges:
        assert f'  "{a}" -- "{b}";' in src
    lines = {line.split(" [")[0].strip().strip('"'): line for line in src.splitlines()}
    # pinned at the coordinates (0.9 in per unit here), labelled with their names
    assert 'pos="0.000,0.900!"' in lines["D0"] and 'label="D0"' in lines["D0"]
    assert 'pos="4.500,0.000!"' in lines["e5"]
    assert "start G, A1, A2" in lines["D0"]
    # depots are the sync locations: squares with two rings; D0 is in four regions
    for depot in ("D0", "D1", "D2", "D3"):
        assert 'shape="square"' in lines[depot] and 'peripheries="2"' in lines[depot]
    assert 'style="striped"' in lines["D0"]
    assert 'shape="square"' not in lines["r1"]
    # task sites: outlined and labelled with id and kinds
    assert "north [uav]" in lines["n5"] and 'penwidth="2.5"' in lines["n5"]
    assert "south [uav]" in lines["e5"]
    assert "region road (7 nodes)" in src and "sync location" in src


def test_scenario_dot_large_map_is_sparse() -> None:
    mission = load_scenario(ROAD).mission
    src, engine = scenario_dot(mission)
    assert engine == "neato"
    node_lines = [
        line for line in src.splitlines() if line.startswith('  "') and " -- " not in line
    ]
    assert len(node_lines) == 289
    assert all('label=""' in line for line in node_lines)  # no names inside the nodes
    labelled = [line for line in node_lines if "xlabel=" in line]
    # labels only where they matter: the two start nodes and one per task site
    assert 2 <= len(labelled) <= 2 + len(mission.all_sites)
    assert sum("start " in line for line in labelled) == 2
    for site in mission.all_sites:
        assert sum(f"{site.id} [uav]" in line for line in labelled) == 1


@needs_dot
def test_a_mission_without_coordinates_uses_dot(tmp_path: Path) -> None:
    graph = Graph(("a", "b", "c"), (("a", "b"), ("b", "c")), regions={"base": frozenset({"a"})})
    mission = Mission(
        "nocoords",
        3,
        graph,
        (Agent(name="U", kind="uav", start="a", nodes=frozenset(graph.nodes)),),
    )
    src, engine = scenario_dot(mission)
    assert engine == "dot" and "pos=" not in src
    out = tmp_path / "m.svg"
    assert render_scenario(mission, str(out)) == [str(out)]
    assert "U (uav) start at a" in _svg_text(out)


# -- command errors ------------------------------------------------------------------------


def test_render_bad_scenario_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = MALFORMED / "horizon_string.yaml"
    out = tmp_path / "map.svg"
    code, _, err = cli(capsys, "render", str(bad), "-o", str(out))
    assert code == 2
    assert f"{bad}:" in err and "horizon" in err
    assert not out.exists()
    code, _, err = cli(capsys, "render", str(tmp_path / "nope.yaml"), "-o", str(out))
    assert code == 2 and "nope.yaml" in err


def test_render_into_a_missing_directory_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "no" / "map.svg"
    code, _, err = cli(capsys, "render", str(FIG2 / "scenario.yaml"), "-o", str(out))
    assert code == 2 and "does not exist" in err
    assert not (tmp_path / "no").exists()
    code, _, err = cli(capsys, "render", str(FIG2 / "scenario.yaml"), "-o", str(tmp_path / "m.jpg"))
    assert code == 2 and ".svg, .png or .dot" in err
    code, _, err = cli(capsys, "render", str(FIG2 / "scenario.yaml"))
    assert code == 2


def test_a_failed_render_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Atomic writes: when graphviz fails nothing is written, an old file stays whole."""
    out = tmp_path / "map.svg"
    out.write_text("old", "utf-8")

    def fail(self: graphviz.Source, *args: object, **kwargs: object) -> bytes:
        raise graphviz.CalledProcessError(1, ["dot"], stderr=b"Error: syntax error")

    monkeypatch.setattr(graphviz.Source, "pipe", fail)
    mission = load_scenario(FIG2 / "scenario.yaml").mission
    with pytest.raises(RenderError, match="graphviz failed: Error: syntax error"):
        render_scenario(mission, str(out))
    assert out.read_text("utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["map.svg"]


# -- without graphviz ---------------------------------------------------------------------


def test_missing_dot_in_process(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def missing(self: graphviz.Source, *args: object, **kwargs: object) -> bytes:
        raise graphviz.ExecutableNotFound(["dot", "-Tsvg"])

    monkeypatch.setattr(graphviz.Source, "pipe", missing)
    out = tmp_path / "plans.svg"
    with pytest.raises(GraphvizNotFound) as info:
        render_plan_versions(load_trace(FIG2_SYNC), str(out))
    exc = info.value
    assert isinstance(exc, SyncguardError) and isinstance(exc, RuntimeError)
    assert exc.written == (str(tmp_path / "plans.dot"),)
    assert "apt-get install graphviz" in str(exc) and "brew install graphviz" in str(exc)
    assert "graphviz.org" in str(exc)
    assert not out.exists()
    assert (tmp_path / "plans.dot").read_text("utf-8").startswith("digraph plan_versions {")


def _run_without_graphviz(tmp_path: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """``python -m syncguard ARGS`` with a ``PATH`` that holds no graphviz program."""
    empty = tmp_path / "empty-bin"
    empty.mkdir(exist_ok=True)
    return subprocess.run(
        [sys.executable, "-m", "syncguard", *args],
        env={**os.environ, "PATH": str(empty)},
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )


def _assert_missing_graphviz(proc: subprocess.CompletedProcess[str], out: Path) -> None:
    """Exit 2, the message (graphviz missing, nothing written, the ``.dot`` to use instead, how
    to install graphviz), nothing on standard output, and no file written: neither ``out`` nor
    the ``.dot`` source next to it that older versions wrote unasked."""
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    err = " ".join(proc.stderr.split())
    assert err.startswith(f"syncguard: {out}: graphviz is missing (its program "), err
    assert "was not found), so nothing was written" in err
    assert f"use -o {out.with_suffix('.dot')} for the graphviz source" in err
    assert "apt-get install graphviz" in err
    assert "brew install graphviz" in err
    assert "graphviz.org" in err
    assert proc.stdout == ""
    assert sorted(p.name for p in out.parent.iterdir()) == ["empty-bin"]


def test_missing_dot_command_exits_2(tmp_path: Path) -> None:
    """``render -o map.png`` with no graphviz on PATH: exit 2, what to do instead, and no file
    written (not the ``map.dot`` it used to write next to the requested file)."""
    out = tmp_path / "map.png"
    proc = _run_without_graphviz(tmp_path, "render", str(ROAD), "-o", str(out))
    _assert_missing_graphviz(proc, out)


def test_missing_dot_trace_render_exits_2(tmp_path: Path) -> None:
    """``trace render TRACE -o plans.svg`` with no graphviz on PATH: exit 2 (not an internal
    error), what to do instead, and no file written (not a ``plans.dot``)."""
    trace = sorted((ROOT / "case_studies" / "fig2_demo" / "traces").glob("*.trace.json"))[0]
    out = tmp_path / "plans.svg"
    proc = _run_without_graphviz(tmp_path, "trace", "render", str(trace), "-o", str(out))
    _assert_missing_graphviz(proc, out)
    assert "its program 'dot' was not found" in " ".join(proc.stderr.split())
    # the suggestion works without graphviz
    dot = out.with_suffix(".dot")
    proc = _run_without_graphviz(tmp_path, "trace", "render", str(trace), "-o", str(dot))
    assert proc.returncode == 0, proc.stderr
    assert dot.read_text("utf-8").startswith("digraph plan_versions {")
