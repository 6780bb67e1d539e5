"""File paths are printed as data: an escape sequence or a bidirectional override in a file
name is shown escaped, never sent to the terminal; an empty file name is bad input."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from syncguard.cli.main import run
from syncguard.views.printable import UNPRINTABLE, printable

E3 = Path(__file__).parent / "data" / "examples" / "e3_no_energy.yaml"


def test_printable_escapes_what_acts_on_a_terminal() -> None:
    assert printable("a\x1b[31mb\x07\r") == "a\\x1b[31mb\\x07\\x0d"
    assert printable("x\u202ey\u2066") == "x\\u202ey\\u2066"
    assert printable("tab\tnew\nline é 日本") == "tab\tnew\nline é 日本"


@given(st.text())
def test_printable_leaves_nothing_that_acts(text: str) -> None:
    shown = printable(text)
    assert not UNPRINTABLE.search(shown)
    if not UNPRINTABLE.search(text):
        assert shown == text


@pytest.mark.parametrize("command", ["validate", "verify"])
def test_a_file_name_with_control_characters_is_shown_escaped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    path = tmp_path / "e\x1b[31mred\x1b[0m\u202e.yaml"
    shutil.copy(E3, path)
    extra = ["--out-dir", str(tmp_path / "t")] if command == "verify" else []
    code = run([command, str(path), *extra])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "\x1b" not in out + err and "\u202e" not in out + err
    assert "e\\x1b[31mred\\x1b[0m\\u202e.yaml" in out


@pytest.mark.parametrize("command", ["validate", "verify", "plan"])
def test_an_empty_file_name_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    extra = ["--out-dir", str(tmp_path / "t")] if command == "verify" else []
    code = run([command, "", *extra])
    _, err = capsys.readouterr()
    assert code == 2, err
    assert "no such file (the file name is empty)" in err
    assert "internal error" not in err
