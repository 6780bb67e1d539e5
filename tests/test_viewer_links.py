"""The viewer's communication links (``links`` in the page's data, drawn as thin lines between
agents): per step, every pair of agents in range of each other under a range link (the agent
and its partner) or a relay (any two agents) of the scenario, on the trace's realized nodes.

- the data's links against a brute force written here (``math.dist`` of the scenario's
  coordinates, breadth-first search over the whole graph) on the traces ``syncguard verify``
  writes for tests/data/range/line_hops.yaml and tests/data/relay/line_relay.yaml;
- a page of a scenario without range links or relays is the page of before links, byte for
  byte (its SHA-256 pinned from the viewer before them), and its data has no ``links``;
- in headless Chromium (skipped without it), the page draws as many lines as the data says at
  every step, with the legend entry, and no script error.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from pathlib import Path
from typing import Any

import pytest

from bruteforce_planner import graph_hops
from syncguard.cli.main import run
from syncguard.model import InRange, Mission, Relay
from syncguard.scenario import load_scenario
from test_viewer_browser import ARGS

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).parent / "data"
CHROMIUM = Path("/usr/bin/chromium")

BEFORE = {
    # sha256 of the page `syncguard trace render TRACE -o OUT --scenario SCENARIO` wrote before
    # the viewer drew links (run from the repository's root with these relative paths)
    (
        "case_studies/fig2_demo/traces/scenario.10.recoverability.trace.json",
        "case_studies/fig2_demo/scenario.yaml",
    ): "01da29938fa3a1d9a9ee1f1e8dd0050062d5831e84f01f879ded758dad6834c0",
    (
        "case_studies/uav_ugv_road/traces/scenario_deep.0.sync.trace.json",
        "case_studies/uav_ugv_road/scenario_deep.yaml",
    ): "0e8c09f0da12f3f5482ad4c0000b97d68b2b0c476a54fd0f37d1cc52f3d55b4c",
}


def embedded(html: str) -> dict[str, Any]:
    m = re.search(r'<script type="application/json" id="trace-data">(.*?)</script>', html, re.S)
    assert m, "no embedded data"
    data: dict[str, Any] = json.loads(m.group(1))
    return data


def hops(mission: Mission, a: str, b: str) -> float:
    """Shortest path length between two nodes on the whole graph, by hand (the exhaustive
    planner's breadth-first search over the edge list)."""
    return graph_hops(mission.graph, a).get(b, math.inf)


def close(mission: Mission, clause: InRange | Relay, a: str, b: str) -> bool:
    if clause.metres is not None:
        return math.dist(mission.graph.coords[a], mission.graph.coords[b]) <= clause.metres
    assert clause.hops is not None
    return hops(mission, a, b) <= clause.hops


def brute_links(mission: Mission, steps: list[dict[str, Any]]) -> list[set[frozenset[str]]]:
    out = []
    for record in steps:
        nodes = {a: record["realized"][a]["node"] for a in mission.agent_names}
        pairs: set[frozenset[str]] = set()
        for agent, rule in mission.sync.items():
            for clause in rule:
                if isinstance(clause, InRange):
                    candidates = [(agent, clause.agent)]
                elif isinstance(clause, Relay):
                    candidates = list(itertools.combinations(mission.agent_names, 2))
                else:
                    continue
                for a, b in candidates:
                    if close(mission, clause, nodes[a], nodes[b]):
                        pairs.add(frozenset((a, b)))
        out.append(pairs)
    return out


def render(trace: Path, scenario: Path, out: Path) -> str:
    assert run(["trace", "render", str(trace), "-o", str(out), "--scenario", str(scenario)]) == 0
    return out.read_text("utf-8")


def verified_trace(scenario: Path, tmp_path: Path) -> Path:
    out = tmp_path / "traces"
    run(["verify", str(scenario), "--out-dir", str(out)])
    traces = sorted(out.glob("*.trace.json"))
    assert traces, f"verify wrote no trace for {scenario}"
    return traces[0]


SCENARIOS = [DATA / "range" / "line_hops.yaml", DATA / "relay" / "line_relay.yaml"]


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.stem)
def test_links_agree_with_brute_force(
    scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    trace = verified_trace(scenario, tmp_path)
    html = render(trace, scenario, tmp_path / "view.html")
    capsys.readouterr()
    data = embedded(html)
    mission = load_scenario(scenario).mission
    assert len(data["links"]) == len(data["steps"])
    got = [{frozenset(x["agents"]) for x in step} for step in data["links"]]
    assert got == brute_links(mission, data["steps"])
    for step in data["links"]:
        for x in step:  # agent order, each pair once, with the clauses that link it
            a, b = x["agents"]
            assert mission.agent_names.index(a) < mission.agent_names.index(b)
            assert x["by"] and len(set(x["by"])) == len(x["by"])
        assert len({tuple(x["agents"]) for x in step}) == len(step)
    assert len({frozenset(pairs) for pairs in got}) > 1  # the links change along the trace
    assert "drawLinks(cur)" in html and "communication link" in html
    assert "__LINKS_" not in html


def test_links_follow_the_realized_nodes_of_line_relay(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """line_relay: B on n0, R on n2 (2 m apart: linked at every step); U starts on n3 (1 m
    from R: linked at step 0) and the violating trace takes it east, out of range."""
    scenario = DATA / "relay" / "line_relay.yaml"
    data = embedded(render(verified_trace(scenario, tmp_path), scenario, tmp_path / "v.html"))
    capsys.readouterr()
    first = data["links"][0]
    assert [x["agents"] for x in first] == [["B", "R"], ["R", "U"]]
    assert first[0]["by"] == ["R: within 2 m of B", "U: relayed within 2 m (at most 1 relay)"]
    for record, step in zip(data["steps"], data["links"], strict=True):
        u = record["realized"]["U"]["node"]
        linked = ["R", "U"] in [x["agents"] for x in step]
        assert linked == (abs(int(u[1:]) - 2) <= 2)


@pytest.mark.parametrize("paths", sorted(BEFORE), ids=lambda p: Path(p[0]).name)
def test_pages_without_range_links_are_unchanged(
    paths: tuple[str, str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(ROOT)
    out = tmp_path / "view.html"
    trace, scenario = paths
    assert run(["trace", "render", trace, "-o", str(out), "--scenario", scenario]) == 0
    capsys.readouterr()
    html = out.read_bytes()
    assert "links" not in embedded(html.decode("utf-8"))
    assert b"drawLinks" not in html and b"__LINKS_" not in html
    assert hashlib.sha256(html).hexdigest() == BEFORE[paths]


@pytest.mark.skipif(not CHROMIUM.exists(), reason="needs Debian's chromium at /usr/bin/chromium")
def test_browser_draws_the_links(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package")
    scenario = DATA / "relay" / "line_relay.yaml"
    html_path = tmp_path / "relay.html"
    data = embedded(render(verified_trace(scenario, tmp_path), scenario, html_path))
    capsys.readouterr()
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        try:
            page = browser.new_page()
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(html_path.as_uri())
            page.wait_for_selector("#map [data-agent]")
            assert "communication link" in page.inner_text("#map-legend")
            for i, step in enumerate(data["links"]):
                page.evaluate(
                    "(i) => { const s = document.getElementById('step-slider');"
                    " s.value = String(i); s.dispatchEvent(new Event('input')); }",
                    i,
                )
                drawn = page.eval_on_selector_all(
                    "#map-links line.link", "ls => ls.map((l) => l.getAttribute('data-agents'))"
                )
                assert sorted(drawn) == sorted(" ".join(x["agents"]) for x in step), i
            assert errors == []
        finally:
            browser.close()
