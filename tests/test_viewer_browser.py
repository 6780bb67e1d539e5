"""The HTML trace viewer in headless Chromium (Debian's ``/usr/bin/chromium``; no download).

Run ``python tests/test_viewer_browser.py docs/viewer.png`` to make the README's screenshot.
"""

from __future__ import annotations

import io
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from syncguard.cli.main import run
from syncguard.verifier.trace import records_from_data
from syncguard.views.trace_table import joint_state, plan_state, state_text

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ROOT = Path(__file__).resolve().parent.parent
ROAD_TRACE = ROOT / "case_studies/uav_ugv_road/traces/scenario_deep.0.sync.trace.json"
ROAD_SCENARIO = ROOT / "case_studies/uav_ugv_road/scenario_deep.yaml"
FIG2_TRACE = ROOT / "case_studies/fig2_demo/traces/scenario.10.recoverability.trace.json"
FIG2_SCENARIO = ROOT / "case_studies/fig2_demo/scenario.yaml"

pytestmark = pytest.mark.skipif(
    not CHROMIUM.exists(),
    reason="needs Debian's chromium at /usr/bin/chromium (apt-get install chromium; CI has it)",
)


def render(trace: Path, scenario: Path, out: Path) -> Path:
    assert run(["trace", "render", str(trace), "-o", str(out), "--scenario", str(scenario)]) == 0
    return out


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package")
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("viewer")
    return {
        "road": render(ROAD_TRACE, ROAD_SCENARIO, d / "road.html"),
        "fig2": render(FIG2_TRACE, FIG2_SCENARIO, d / "fig2.html"),
    }


class Page:
    """A page opened from a file:// URL, with every request and script error recorded."""

    def __init__(self, browser: Any, html: Path) -> None:
        self.context = browser.new_context(viewport={"width": 1500, "height": 1000})
        self.page = self.context.new_page()
        self.requests: list[str] = []
        self.errors: list[str] = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.goto(html.as_uri())
        self.page.wait_for_selector("#map [data-agent]")

    def step(self) -> int:
        return int(self.page.get_attribute("#step-label", "data-step"))

    def node(self, agent: str) -> str:
        return str(self.page.get_attribute(f'#map [data-agent="{agent}"]', "data-node"))

    def cell(self, agent: str, field: str) -> str:
        return str(
            self.page.inner_text(f'#state-table td[data-agent="{agent}"][data-field="{field}"]')
        )

    def close(self) -> None:
        self.context.close()


@pytest.fixture
def road(browser: Any, pages: dict[str, Path]) -> Iterator[Page]:
    p = Page(browser, pages["road"])
    yield p
    assert p.errors == []
    p.close()


def trace_of(path: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(path.read_text("utf-8"))
    return data


def expected_row(trace: dict[str, Any], i: int, agent: str) -> dict[str, str]:
    """What the state table says for ``agent`` at record ``i`` (plans as held before it)."""
    agents = tuple(trace["agents"])
    steps = records_from_data(trace["steps"], agents)
    rec, held = steps[i], steps[i - 1] if i > 0 else steps[0]
    k, index = rec.step, agents.index(agent)
    return {
        "realized": state_text(rec.realized[index]),
        "eigen": state_text(plan_state(held.eigen[index], k)),
        "belief": state_text(plan_state(held.beliefs[index], k)),
        "plan": state_text(joint_state(held.plan, agent, k)),
        "sync": "yes" if agent in rec.synced else "no",
    }


def assert_step_shown(p: Page, trace: dict[str, Any], i: int) -> None:
    rec = trace["steps"][i]
    assert p.step() == rec["step"]
    assert p.page.input_value("#step-slider") == str(i)
    for agent in trace["agents"]:
        assert p.node(agent) == rec["realized"][agent]["node"], (agent, rec["step"])
        for field, value in expected_row(trace, i, agent).items():
            assert p.cell(agent, field) == value, (agent, field, rec["step"])


def test_map_lanes_and_table_exist(road: Page) -> None:
    trace = trace_of(ROAD_TRACE)
    page = road.page
    for sel in ("#map", "#lanes", "#state-table", "#step-slider", "#step-label"):
        assert page.is_visible(sel), sel
    assert page.locator("#map [data-map-node]").count() == 17 * 17
    assert page.locator('#map [data-region="road"]').count() == 1
    assert page.locator("#map .site").count() == 9
    assert page.locator("#map .agent").count() == len(trace["agents"])
    assert page.locator("#state-table tbody tr").count() == len(trace["agents"])
    assert page.locator("#lanes .col").count() == len(trace["steps"])
    k = trace["violation"]["step"]
    assert f"Violation at step {k}, agent A1" in page.inner_text("#violation-bar")
    assert_step_shown(road, trace, 0)
    # the selected agent (the violation's) has its four paths drawn
    assert page.input_value("#agent-select") == "A1"
    for kind in ("realized", "eigen", "belief", "plan"):
        assert page.locator(f'#map [data-path="{kind}"]').count() == 1, kind


def test_slider_and_arrow_keys_follow_the_trace(road: Page) -> None:
    trace = trace_of(ROAD_TRACE)
    page = road.page
    page.fill("#step-slider", "7")
    page.dispatch_event("#step-slider", "input")
    assert_step_shown(road, trace, 7)
    before = {a: road.node(a) for a in trace["agents"]}
    page.click("#title")  # focus off the slider: the page's own arrow keys
    page.keyboard.press("ArrowRight")
    assert_step_shown(road, trace, 8)
    after = {a: road.node(a) for a in trace["agents"]}
    assert before != after  # somebody moved from step 7 to 8
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    assert_step_shown(road, trace, 10)
    page.keyboard.press("ArrowLeft")
    assert_step_shown(road, trace, 9)
    # the slider itself takes the arrow keys too
    page.focus("#step-slider")
    page.keyboard.press("ArrowRight")
    assert_step_shown(road, trace, 10)
    # the timeline: clicking a step goes there
    page.click('#lanes .col[data-step="25"]')
    assert_step_shown(road, trace, 25)
    assert page.get_attribute("#lanes-cursor", "data-step") == "25"


def test_play_advances_and_pauses(road: Page) -> None:
    page = road.page
    page.click("#play")
    page.wait_for_function("() => Number(document.body.dataset.step) >= 2", timeout=5000)
    page.click("#play")
    stopped = road.step()
    page.wait_for_timeout(900)
    assert road.step() == stopped > 0


def test_jump_to_violation(road: Page) -> None:
    trace = trace_of(ROAD_TRACE)
    road.page.click("#jump-to-violation")
    k = trace["violation"]["step"]
    assert road.step() == k
    i = next(j for j, r in enumerate(trace["steps"]) if r["step"] == k)
    assert_step_shown(road, trace, i)
    assert "VIOLATION" in road.cell("A1", "events")
    assert road.cell("A1", "sync") == "no"


def test_selecting_an_agent_redraws_its_plans(road: Page) -> None:
    page = road.page  # A0 is not the violation's agent, and its plan at step 3 moves (G0's waits)
    page.select_option("#agent-select", "A0")
    page.fill("#step-slider", "3")
    page.dispatch_event("#step-slider", "input")
    assert page.locator('#state-table tr.selected[data-agent="A0"]').count() == 1
    points = page.get_attribute('#map [data-path="eigen"]', "points")
    assert points and len(points.split()) > 3


def test_disturbance_and_recovery_drawn(browser: Any, pages: dict[str, Path]) -> None:
    p = Page(browser, pages["fig2"])
    try:
        trace = trace_of(FIG2_TRACE)
        p.page.click("#jump-to-violation")
        assert p.step() == trace["violation"]["step"] == 1
        assert p.page.locator("#map .disturbance").count() == 1
        assert "n*=5" in p.page.text_content("#map .recovery text")
        assert_step_shown(p, trace, 1)
        assert p.errors == []
    finally:
        p.close()


def distinct_colours(png: bytes) -> int:
    image_mod = pytest.importorskip("PIL.Image", reason="Pillow, to decode the screenshot")
    img = image_mod.open(io.BytesIO(png)).convert("RGB")
    colours = img.getcolors(maxcolors=1 << 20)
    return len(colours) if colours is not None else 1 << 20


def screenshot(browser: Any, html: Path, out: Path | None = None) -> bytes:
    """The page at its violation's step, as PNG."""
    p = Page(browser, html)
    try:
        p.page.click("#jump-to-violation")
        png: bytes = p.page.screenshot(full_page=True)
        if out is not None:
            out.write_bytes(png)
        return png
    finally:
        p.close()


def test_screenshot_is_not_blank(browser: Any, pages: dict[str, Path], tmp_path: Path) -> None:
    png = screenshot(browser, pages["road"], tmp_path / "road.png")
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000
    assert distinct_colours(png) > 200


def test_no_network_request(browser: Any, pages: dict[str, Path], tmp_path: Path) -> None:
    record = tmp_path / "run.json"
    assert run(["simulate", str(FIG2_SCENARIO), "--out", str(record)]) == 0
    run_page = render(record, FIG2_SCENARIO, tmp_path / "run.html")
    for html in (pages["road"], pages["fig2"], run_page):
        p = Page(browser, html)
        try:
            p.page.click("#play")
            p.page.wait_for_timeout(300)
            p.page.keyboard.press("End")
            p.page.wait_for_load_state("networkidle")
            assert p.requests, "the page load itself is a request"
            bad = [u for u in p.requests if not u.startswith(("file://", "data:"))]
            assert bad == [], bad
            assert p.errors == []
        finally:
            p.close()


def test_run_record_page(browser: Any, tmp_path: Path) -> None:
    record = tmp_path / "run.json"
    assert run(["simulate", str(FIG2_SCENARIO), "--out", str(record)]) == 0
    p = Page(browser, render(record, FIG2_SCENARIO, tmp_path / "run.html"))
    try:
        assert "No violation: a run record" in p.page.inner_text("#violation-bar")
        assert p.page.is_disabled("#jump-to-violation")
        data = json.loads(record.read_text("utf-8"))
        p.page.keyboard.press("End")
        assert_step_shown(p, data, len(data["steps"]) - 1)
        assert p.errors == []
    finally:
        p.close()


HOSTILE = ROOT / "tests" / "data" / "hostile" / "html_names.yaml"


def test_hostile_names_give_no_link_and_run_no_script(browser: Any, tmp_path: Path) -> None:
    """The map, the plan versions and the viewer of a scenario whose names are HTML and
    graphviz markup (``<a xlink:href="javascript:alert(1)">``, ``<img src=...>``), opened in
    Chromium and every element clicked: no dialog, no navigation, no request but the file,
    no link target anywhere, and the names shown as text."""
    import shutil

    if shutil.which("dot") is None:
        pytest.skip("needs graphviz's dot")
    traces = tmp_path / "traces"
    assert run(["verify", str(HOSTILE), "--out-dir", str(traces)]) == 0
    (trace,) = traces.glob("*.trace.json")
    files = [tmp_path / "map.svg", tmp_path / "plans.svg", tmp_path / "view.html"]
    assert run(["render", str(HOSTILE), "-o", str(files[0])]) == 0
    for out in files[1:]:
        assert run(["trace", "render", str(trace), "-o", str(out), "--scenario", str(HOSTILE)]) == 0
    for path in files:
        context = browser.new_context(viewport={"width": 1200, "height": 900})
        page = context.new_page()
        dialogs: list[str] = []
        requests: list[str] = []
        errors: list[str] = []
        page.on("dialog", lambda d, seen=dialogs: (seen.append(d.message), d.dismiss()))
        page.on("request", lambda r, seen=requests: seen.append(r.url))
        page.on("pageerror", lambda e, seen=errors: seen.append(str(e)))
        try:
            page.goto(path.as_uri())
            page.wait_for_load_state("load")
            links = page.evaluate(
                """() => Array.from(document.querySelectorAll('*')).flatMap(e =>
                    Array.from(e.attributes).filter(a => /(^|:)href$|^src$|^on/i.test(a.name))
                        .map(a => e.tagName + ' ' + a.name + '=' + a.value))"""
            )
            assert links == [], links
            assert (
                page.evaluate("() => document.querySelectorAll('img, image, iframe').length") == 0
            )
            count = page.evaluate("() => document.querySelectorAll('svg *, body *').length")
            for i in range(min(count, 400)):  # click everything there is (the pages are small)
                page.evaluate(
                    "i => { const e = document.querySelectorAll('svg *, body *')[i];"
                    " if (e) e.dispatchEvent(new MouseEvent('click', {bubbles: true})); }",
                    i,
                )
            page.wait_for_timeout(200)
            assert dialogs == [], dialogs
            assert page.url.split("#")[0] == path.as_uri()  # no navigation (the viewer keeps
            # its step and agent in the fragment)
            assert [u for u in requests if u != path.as_uri()] == []
            assert errors == []
            text = page.evaluate("() => document.documentElement.textContent")
            assert "<B>n2</B>" in text or "&lt;B&gt;n2&lt;/B&gt;" in text, path.name
        finally:
            context.close()


if __name__ == "__main__":  # python tests/test_viewer_browser.py docs/viewer.png
    import os
    import tempfile

    from playwright.sync_api import sync_playwright

    target = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/viewer.png").resolve()
    os.chdir(ROOT)  # relative paths in the page
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = render(
            ROAD_TRACE.relative_to(ROOT), ROAD_SCENARIO.relative_to(ROOT), Path(tmp) / "v.html"
        )
        screenshot(b, page, target)
        b.close()
    print(f"wrote {target}")
