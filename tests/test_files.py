"""The one atomic writer (syncguard.views.files): permissions, failures, Ctrl-C; and how the
commands report a file they cannot write (syncguard.cli.common: the message, exit 2)."""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
import typer

from syncguard.cli.common import check_directory, write_file, write_json
from syncguard.cli.main import run
from syncguard.model.exceptions import SyncguardError
from syncguard.views import files
from syncguard.views.files import OutputError, current_umask, write_atomic

ROOT = Path(__file__).resolve().parents[1]
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"


@contextmanager
def umask(mask: int) -> Iterator[None]:
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def names(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


@pytest.mark.parametrize(("mask", "expected"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_the_mode_follows_the_umask(tmp_path: Path, mask: int, expected: int) -> None:
    target = tmp_path / "out.json"
    with umask(mask):
        assert current_umask() == mask
        write_atomic(target, "{}\n", what="test file")
        assert mode(target) == expected
        target.chmod(0o600)  # replacing a file gives the new one the umask's mode too
        write_atomic(target, b"[]\n", what="test file", fsync=True)
        assert mode(target) == expected
    assert target.read_bytes() == b"[]\n"
    assert names(tmp_path) == ["out.json"]


def test_reading_the_umask_does_not_change_it() -> None:
    with umask(0o027):
        for _ in range(3):
            assert current_umask() == 0o027
        assert os.umask(0o027) == 0o027


def test_the_umask_without_proc(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where /proc/self/status cannot be read the umask is read by setting it back at once."""
    real_open = open

    def no_proc(file: object, *args: object, **kwargs: object) -> object:
        if file == "/proc/self/status":
            raise FileNotFoundError(file)
        return real_open(file, *args, **kwargs)  # type: ignore[call-overload]

    monkeypatch.setattr("builtins.open", no_proc)
    with umask(0o037):
        assert current_umask() == 0o037
        assert os.umask(0o037) == 0o037


def test_str_is_written_as_utf8(tmp_path: Path) -> None:
    target = tmp_path / "t.txt"
    write_atomic(str(target), "τ^0 — ✓\n", what="text")
    assert target.read_bytes() == "τ^0 — ✓\n".encode()


def test_a_failed_rename_leaves_the_old_file_and_no_temp_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "trace.json"
    target.write_text("old", "utf-8")

    def fail(src: str, dst: str) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(OutputError) as info:
        write_atomic(target, "new", what="trace")
    assert str(info.value) == f"{target}: cannot write the trace: No space left on device"
    assert isinstance(info.value, SyncguardError) and isinstance(info.value, OSError)
    assert capsys.readouterr().err == ""  # the writer prints nothing: the command does
    assert target.read_text("utf-8") == "old"
    assert names(tmp_path) == ["trace.json"]


def test_a_failed_write_leaves_no_temp_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def fail(fd: int, mode: int) -> None:
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(files.os, "fchmod", fail)
    with pytest.raises(OutputError, match="cannot write the CSV: Operation not permitted"):
        write_atomic(tmp_path / "x.csv", "a,b\n", what="CSV")
    assert names(tmp_path) == []


def test_ctrl_c_leaves_the_old_file_and_no_temp_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "run.json"
    target.write_text("old", "utf-8")

    def interrupt(src: str, dst: str) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(files.os, "replace", interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_atomic(target, "new", what="run record")
    assert target.read_text("utf-8") == "old"
    assert names(tmp_path) == ["run.json"]


def test_a_missing_directory_is_an_output_error(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "x.json"
    with pytest.raises(OutputError) as info:
        write_atomic(target, "{}", what="test file")
    assert str(info.value) == f"{target}: directory {target.parent} does not exist"
    with pytest.raises(OutputError, match="does not exist"):
        files.check_directory(target)
    files.check_directory(tmp_path / "x.json")
    assert names(tmp_path) == []


def test_a_directory_in_the_way_is_an_output_error(tmp_path: Path) -> None:
    (tmp_path / "x.json").mkdir()
    with pytest.raises(OutputError, match="cannot write the test file"):
        write_atomic(tmp_path / "x.json", "{}", what="test file")
    assert names(tmp_path) == ["x.json"]


def test_the_commands_print_the_message_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """syncguard.cli.common maps an OutputError to its message on stderr and exit code 2."""
    target = tmp_path / "no" / "x.json"
    for call in (
        lambda: write_file(target, "{}", what="test file"),
        lambda: write_json(str(target), {}),
        lambda: check_directory(target),
    ):
        with pytest.raises(typer.Exit) as info:
            call()
        assert info.value.exit_code == 2
        assert capsys.readouterr().err == f"{target}: directory {target.parent} does not exist\n"
    (tmp_path / "d.json").mkdir()
    with pytest.raises(typer.Exit) as info:
        write_file(tmp_path / "d.json", "{}", what="trace")
    assert info.value.exit_code == 2
    assert f"{tmp_path / 'd.json'}: cannot write the trace: " in capsys.readouterr().err
    assert names(tmp_path) == ["d.json"]


def test_write_json_is_a_thin_wrapper(tmp_path: Path) -> None:
    target = tmp_path / "d.json"
    with umask(0o022):
        write_json(str(target), {"a": [1, 2]})
    assert json.loads(target.read_text("utf-8")) == {"a": [1, 2]}
    assert target.read_text("utf-8").endswith("\n")
    assert mode(target) == 0o644


def test_simulate_out_honours_the_umask(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    record = tmp_path / "run.json"
    with umask(0o022):
        assert run(["simulate", str(FIG2), "--out", str(record)]) == 0
    capsys.readouterr()
    assert mode(record) == 0o644
    assert names(tmp_path) == ["run.json"]
