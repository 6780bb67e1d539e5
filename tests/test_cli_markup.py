"""Names and paths are printed as data: rich markup in them is shown, never interpreted."""

from __future__ import annotations

from pathlib import Path

import pytest

from syncguard.cli.main import run

FIRST = Path(__file__).resolve().parent.parent / "docs" / "examples" / "first_mission.yaml"
NAME = "U[bold red]x[/]"


def _hostile(tmp_path: Path) -> Path:
    text = FIRST.read_text("utf-8")
    for old, new in (
        ("  U: {kind: uav", f'  "{NAME}": {{kind: uav'),
        ("  U: [", f'  "{NAME}": ['),
        ("agents: [U]", f'agents: ["{NAME}"]'),
        ("agent: U}", f'agent: "{NAME}"}}'),
    ):
        assert old in text
        text = text.replace(old, new)
    directory = tmp_path / "[bold]dir[red]"
    directory.mkdir()
    path = directory / "m.yaml"
    path.write_text(text, "utf-8")
    return path


def test_markup_in_names_and_paths_is_printed_as_written(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = _hostile(tmp_path)
    assert run(["validate", str(path)]) == 0
    assert run(["plan", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"{path}: ok" in out
    assert NAME in out.splitlines()[2]  # the plan table's header
    code = run(["verify", str(path), "--property", "plan", "--out-dir", str(tmp_path / "t")])
    assert code == 0
    out = capsys.readouterr().out
    assert str(path) in out


def test_a_table_with_a_name_that_breaks_markup_still_prints(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    text = FIRST.read_text("utf-8").replace("  G: {kind: ugv", '  "[/]": {kind: ugv')
    text = text.replace("with: [G]", 'with: ["[/]"]').replace("{with: G}", '{with: "[/]"}')
    path = tmp_path / "m.yaml"
    path.write_text(text, "utf-8")
    assert run(["plan", str(path)]) == 0
    assert "[/]" in capsys.readouterr().out
