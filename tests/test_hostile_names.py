"""Names that look like graphviz HTML-like labels are drawn as text, never as markup: a node,
region, agent, site or mission named ``<a xlink:href="javascript:...">`` or ``<img src=...>``
must not add a link, an image or a graphviz attribute to a picture."""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from syncguard.cli.main import run
from syncguard.scenario import load_scenario
from syncguard.views.dot import Html, attr_list, html_text
from syncguard.views.scenario_map import scenario_dot

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = ROOT / "tests" / "data" / "hostile" / "html_names.yaml"
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="needs graphviz's dot")

NAMES = ['<img src="/etc/passwd"/>', "<B>n2</B>", "<I>depot</I>", "<U>"]


def test_only_html_values_are_written_raw() -> None:
    assert attr_list(label="<B>x</B>") == '[label="<B>x</B>"]'
    assert attr_list(label=Html("<B>x</B>")) == "[label=<<B>x</B>>]"
    assert attr_list(label='a"b\\', tooltip=None) == '[label="a\\"b\\\\"]'


def test_the_map_source_quotes_every_name() -> None:
    dot, _ = scenario_dot(load_scenario(HOSTILE).mission)
    # an HTML-like label starts with label=<; none holds a name unescaped
    for html in re.findall(r"label=<(.*?)>\]?;?$", dot, flags=re.M):
        for name in NAMES:
            assert name not in html, html
    assert '"<img src=\\"/etc/passwd\\"/>"' in dot


def _no_markup(svg: str) -> None:
    root = ET.fromstring(svg)
    for element in root.iter():
        tag = element.tag.rsplit("}", 1)[-1]
        assert tag not in {"image", "img", "script", "foreignObject"}, tag
        links = [k for k in element.attrib if k.rsplit("}", 1)[-1] == "href"]
        assert not links, (tag, element.attrib)  # graphviz's own anchors carry titles only
    texts = "".join(t.text or "" for t in root.iter() if t.tag.endswith("text"))
    assert "<B>n2</B>" in texts  # the name, shown as it is


@needs_dot
def test_the_map_svg_has_no_injected_markup(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "map.svg"
    assert run(["render", str(HOSTILE), "-o", str(out)]) == 0, capsys.readouterr().err
    _no_markup(out.read_text())


@needs_dot
def test_the_plan_versions_svg_has_no_injected_markup(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    traces = tmp_path / "traces"
    assert run(["verify", str(HOSTILE), "--out-dir", str(traces)]) == 0, capsys.readouterr()
    (trace,) = traces.glob("*.trace.json")
    out = tmp_path / "plans.svg"
    code = run(["trace", "render", str(trace), "-o", str(out), "--scenario", str(HOSTILE)])
    assert code == 0, capsys.readouterr().err
    svg = out.read_text()
    _no_markup(svg)
    assert "&lt;U&gt;" in svg


def test_entities_and_backslashes_in_labels_are_escaped_for_graphviz() -> None:
    # graphviz decodes entities in string labels and halves backslashes in HTML-like ones
    assert attr_list(label="a&amp;b") == '[label="a&amp;amp;b"]'
    assert html_text("a&b\\c") == "a&amp;b\\\\c"


@needs_dot
def test_a_name_with_an_entity_and_backslashes_is_drawn_as_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (ROOT / "tests" / "data" / "examples" / "e1_line_depot.yaml").read_text("utf-8")
    text = text.replace("name: example-line-depot", "name: 'm&amp;b\\\\c'")
    text = text.replace("depot: [n2]", "'r&amp;\\\\x': [n2]").replace(
        "{at: depot}", "{at: 'r&amp;\\\\x'}"
    )
    scenario = tmp_path / "s.yaml"
    scenario.write_text(text, "utf-8")
    out = tmp_path / "map.svg"
    assert run(["render", str(scenario), "-o", str(out)]) == 0, capsys.readouterr().err
    root = ET.fromstring(out.read_text("utf-8"))
    texts = [t.text or "" for t in root.iter() if t.tag.endswith("text")]
    assert any(t.startswith("m&amp;b\\\\c") for t in texts), texts  # the title
    assert any("region r&amp;\\\\x" in t for t in texts), texts  # the legend
