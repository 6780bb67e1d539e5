"""Names in a scenario hold no control character or bidirectional override, and a message
never prints one raw (they would act on the terminal, a CI log or a page instead of show)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncguard.model import ScenarioError
from syncguard.scenario import load_scenario
from syncguard.scenario.yaml_nodes import format_path

FIRST = Path(__file__).resolve().parent.parent / "docs" / "examples" / "first_mission.yaml"
CONTROLS = [
    chr(c)
    for c in (*range(0x20), *range(0x7F, 0xA0), *range(0x202A, 0x202F), *range(0x2066, 0x206A))
]


def _yaml_escape(ch: str) -> str:
    return f"\\u{ord(ch):04x}"


@pytest.mark.parametrize(
    ("old", "where"),
    [("name: first-mission", "name"), ("  U: {kind: uav", "agents"), ("  - {id: ne,", "tasks")],
)
@settings(max_examples=25, deadline=None)
@given(ch=st.sampled_from(CONTROLS))
def test_a_control_character_in_a_name_is_a_located_error_that_does_not_echo_it(
    tmp_path_factory: pytest.TempPathFactory, old: str, where: str, ch: str
) -> None:
    text = FIRST.read_text("utf-8")
    esc = _yaml_escape(ch)
    new = {
        "name": f'name: "first{esc}mission"',
        "agents": f'  "U{esc}": {{kind: uav',
        "tasks": f'  - {{id: "n{esc}e",',
    }[where]
    assert old in text
    path = tmp_path_factory.mktemp("n") / "s.yaml"
    path.write_text(text.replace(old, new, 1), "utf-8")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    lines = [str(p) for p in err.value.problems]
    assert any(f"a name must not contain control characters (U+{ord(ch):04X}" in s for s in lines)
    assert not any(ch in s for s in lines)


def test_format_path_escapes_control_characters() -> None:
    assert format_path(("agents", "U\x1b[31m", "kind")) == "agents.U\\x1b[31m.kind"
    assert format_path(("tasks", 0, "id")) == "tasks[0].id"
    assert format_path(("agents", "A\u202eB")) == "agents.A\\u202eB"
