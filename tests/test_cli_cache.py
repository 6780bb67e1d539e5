"""``syncguard cache info|clear`` and ``verify --cache DIR`` / ``--no-cache``: the same output
with a cold cache, a warm one and none; the second run asks no solver."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from syncguard.cli.main import run
from syncguard.planner import store

ROOT = Path(__file__).resolve().parents[1]
FIG2 = str(ROOT / "case_studies" / "fig2_demo" / "scenario.yaml")
E1 = str(ROOT / "tests" / "data" / "examples" / "e1_line_depot.yaml")


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _entries(directory: Path) -> int:
    return store.PlanStore(directory).info().entries


def test_info_and_clear(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "cache", "info", "--cache", str(tmp_path))
    assert code == 0, err
    root = tmp_path / "syncguard-planner-cache-1"
    assert out.splitlines()[0] == f"planner cache: {root}"
    assert out.splitlines()[1] == "0 entries, 0 B (at most 512.0 MiB)"
    assert re.fullmatch(r"planner version: 0\.1\.0\+[0-9a-f]{16}", out.splitlines()[2])
    other = tmp_path / "mine.txt"
    other.write_text("kept")
    code, out, _ = cli(capsys, "cache", "clear", "--cache", str(tmp_path))
    assert code == 0 and out == f"removed 0 entries from {root}\n"
    assert other.read_text() == "kept"  # only the cache's own subdirectory is touched


def test_cache_must_be_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, out, err = cli(capsys, "cache", "info", "--cache", str(blocker))
    assert code == 2 and out == ""
    assert err == f"--cache {blocker}: not a directory\n"


def test_info_reads_the_environment(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SYNCGUARD_CACHE_DIR", str(tmp_path / "env"))
    code, out, _ = cli(capsys, "cache", "info")
    assert code == 0 and str(tmp_path / "env") in out.splitlines()[0]
    monkeypatch.delenv("SYNCGUARD_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    code, out, _ = cli(capsys, "cache", "info")
    assert code == 0 and str(tmp_path / "xdg" / "syncguard") in out.splitlines()[0]


def _verify(capsys: pytest.CaptureFixture[str], tmp: Path, *extra: str) -> tuple[int, str, str]:
    args = ["verify", FIG2, E1, "--format", "json", "--out-dir", str(tmp / "traces"), *extra]
    return cli(capsys, *args)


def test_verify_reads_what_it_wrote_and_says_the_same(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cache = tmp_path / "cache"
    cold = _verify(capsys, tmp_path, "--cache", str(cache), "--jobs", "1")
    entries = sorted(store.PlanStore(cache).root.glob("*/*.json"))
    assert cold[0] == 0 and len(entries) > 20, cold[2]
    for path in entries:
        os.utime(path, (1, 1))
    warm = _verify(capsys, tmp_path, "--cache", str(cache), "--jobs", "2")
    none = _verify(capsys, tmp_path, "--no-cache")
    assert cold == warm == none  # the same verdicts, traces and bytes
    assert sorted(store.PlanStore(cache).root.glob("*/*.json")) == entries  # nothing new
    # every answer was read back (a read marks its entry as used)
    assert all(path.stat().st_mtime > 1 for path in entries)


def test_no_cache_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SYNCGUARD_CACHE_DIR", str(tmp_path / "env"))
    monkeypatch.delenv("SYNCGUARD_NO_CACHE")
    code, _, err = cli(capsys, "verify", E1, "--no-cache", "--out-dir", str(tmp_path / "t"))
    assert code == 0, err
    assert not (tmp_path / "env").exists()
    code, _, err = cli(capsys, "verify", E1, "--out-dir", str(tmp_path / "t"))
    assert code == 0, err
    assert _entries(tmp_path / "env") > 0  # the environment's directory by default


def test_cache_and_no_cache_exclude_each_other(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = cli(capsys, "verify", E1, "--cache", str(tmp_path), "--no-cache")
    assert (code, out, err) == (2, "", "--cache and --no-cache exclude each other\n")


def test_a_corrupt_entry_warns_and_changes_nothing(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    # capfd: the warning comes from the worker process, on the terminal's standard error
    cache = tmp_path / "cache"
    cold = _verify(capfd, tmp_path, "--cache", str(cache), "--jobs", "1")
    victim = sorted(store.PlanStore(cache).root.glob("*/*.json"))[0]
    victim.write_text("{ not json")
    code, out, err = _verify(capfd, tmp_path, "--cache", str(cache), "--jobs", "1")
    assert (code, out) == cold[:2]
    assert f"syncguard: warning: planner cache: {victim}: ignored (" in err
    assert victim.read_text().startswith('{"format":"syncguard-planner-cache/1"')  # replaced


@pytest.mark.parametrize("command", ["info", "clear", "verify"])
@pytest.mark.parametrize("name", ["x" * 300, ""])
def test_a_cache_name_the_system_refuses_is_bad_usage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, name: str
) -> None:
    scenario = Path(__file__).parent / "data" / "examples" / "e3_no_energy.yaml"
    args = ["cache", command] if command != "verify" else ["verify", str(scenario)]
    code, _, err = cli(
        capsys, *args, "--cache", name, *(["--out-dir", str(tmp_path)] * (command == "verify"))
    )
    assert code == 2, err
    assert err.startswith("--cache") and "internal error" not in err
    assert ("File name too long" in err) if name else ("not an empty name" in err)
