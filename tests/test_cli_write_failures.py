"""Output files that cannot be written (issue 13): ``simulate --out``, ``sweep --csv/--png``,
``render -o`` and ``trace render -o`` exit 2 with a message that names the path (never exit 4
or a traceback), write nothing half, and leave an existing file as it was; a ``/dev/null``-like
target is written into, never replaced; and without graphviz ``render -o map.svg`` and
``trace render -o plans.svg`` write no file at all (not a ``.dot`` the user never named)."""

from __future__ import annotations

import errno
import json
import os
import stat
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import typer

from syncguard.cli.common import check_directory, output_problem, write_file
from syncguard.cli.main import run
from syncguard.views import files

ROOT = Path(__file__).resolve().parents[1]
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
TRACE = ROOT / "case_studies" / "fig2_demo" / "traces" / "scenario.3.sync.trace.json"

Command = Callable[[str, Path], list[str]]
"""The arguments of a command that writes the file named by its first argument (any other file
it writes goes to the directory of the second)."""

SWEEP = ["sweep", str(FIG2), "--levels", "0", "--seeds", "1", "--jobs", "1"]
COMMANDS: dict[str, Command] = {
    "simulate --out": lambda out, _: ["simulate", str(FIG2), "--out", out],
    "sweep --csv": lambda out, _: [*SWEEP, "--csv", out],
    "sweep --png": lambda out, spare: [*SWEEP, "--csv", str(spare / "ok.csv"), "--png", out],
    "render -o .dot": lambda out, _: ["render", str(FIG2), "-o", out],
    "trace render -o .dot": lambda out, _: ["trace", "render", str(TRACE), "-o", out],
}
SUFFIX = {
    "simulate --out": ".json",
    "sweep --csv": ".csv",
    "sweep --png": ".png",
    "render -o .dot": ".dot",
    "trace render -o .dot": ".dot",
}


def cli(capsys: pytest.CaptureFixture[str], args: list[str]) -> tuple[int, str, str]:
    code = run(args)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def names(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir())


@pytest.fixture(params=sorted(COMMANDS))
def command(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def spare(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Where a command's other files go (``sweep --png``'s CSV), away from the test's."""
    return tmp_path_factory.mktemp("spare")


def _assert_refused(code: int, err: str, path: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert path in err, err  # named


def test_a_directory_in_the_way(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, spare: Path
) -> None:
    target = tmp_path / f"out{SUFFIX[command]}"
    target.mkdir()
    code, _, err = cli(capsys, COMMANDS[command](str(target), spare))
    _assert_refused(code, err, str(target))
    assert f"{target}: is a directory" in err
    assert names(tmp_path) == [target.name] and names(target) == []


def test_a_parent_that_is_a_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, spare: Path
) -> None:
    (tmp_path / "file").write_text("keep", "utf-8")
    target = tmp_path / "file" / f"out{SUFFIX[command]}"
    code, _, err = cli(capsys, COMMANDS[command](str(target), spare))
    _assert_refused(code, err, str(target))
    assert f"{tmp_path / 'file'} is a file, not a directory" in err
    assert names(tmp_path) == ["file"] and (tmp_path / "file").read_text("utf-8") == "keep"


def test_a_missing_directory(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, spare: Path
) -> None:
    target = tmp_path / "no" / "deeper" / f"out{SUFFIX[command]}"
    code, _, err = cli(capsys, COMMANDS[command](str(target), spare))
    _assert_refused(code, err, str(target))
    assert "does not exist" in err
    assert names(tmp_path) == []


def test_a_directory_name_too_long(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, spare: Path
) -> None:
    """Looking at the directory fails with ENAMETOOLONG (it was an internal error, exit 4;
    ``trace render`` looked at it with ``Path.is_dir``, which raised)."""
    target = tmp_path / ("d" * 300) / f"out{SUFFIX[command]}"
    code, _, err = cli(capsys, COMMANDS[command](str(target), spare))
    _assert_refused(code, err, str(target))
    assert "too long" in err
    assert names(tmp_path) == []


@pytest.fixture
def read_only(tmp_path: Path) -> Iterator[Path]:
    """A directory this process cannot create files in: one of mode 0555, or for root (whom
    modes do not stop) /sys."""
    directory = tmp_path / "ro"
    directory.mkdir()
    directory.chmod(0o555)
    try:
        if not os.access(directory, os.W_OK):
            yield directory
            return
        probe = Path("/sys") / ".syncguard-probe"
        try:
            probe.touch()
        except OSError:
            yield Path("/sys")
            return
        probe.unlink()  # pragma: no cover - a /sys that takes files
        pytest.skip("no directory here is read-only for this user")
    finally:
        directory.chmod(0o755)


def test_a_read_only_directory(
    capsys: pytest.CaptureFixture[str], command: str, read_only: Path, spare: Path
) -> None:
    target = read_only / f"syncguard-out{SUFFIX[command]}"
    code, _, err = cli(capsys, COMMANDS[command](str(target), spare))
    _assert_refused(code, err, str(target))
    assert "cannot write" in err and ("Permission denied" in err or "Read-only" in err), err
    assert not target.exists()
    if read_only.name == "ro":
        assert names(read_only) == []


def test_an_empty_file_name(capsys: pytest.CaptureFixture[str], command: str, spare: Path) -> None:
    code, _, err = cli(capsys, COMMANDS[command]("", spare))
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err, err


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk while the run record is written: exit 2, the old file as it was."""
    target = tmp_path / "run.json"
    target.write_text("old", "utf-8")

    def full(*_: object) -> None:  # the data written, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "replace", full)
    code, _, err = cli(capsys, COMMANDS["simulate --out"](str(target), tmp_path))
    _assert_refused(code, err, str(target))
    assert "No space left on device" in err
    assert target.read_text("utf-8") == "old" and names(tmp_path) == ["run.json"]


def test_an_unexpected_os_error_is_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An OSError the atomic writer does not turn into an OutputError is still a write
    failure (exit 2 naming the file), not an internal error."""

    def broken(*_: object, **__: object) -> None:
        raise OSError(errno.EIO, os.strerror(errno.EIO))

    monkeypatch.setattr(files, "write_atomic", broken)
    with pytest.raises(typer.Exit) as info:
        write_file(tmp_path / "x.csv", "a\n", what="CSV")
    assert info.value.exit_code == 2
    assert (
        capsys.readouterr().err
        == f"{tmp_path / 'x.csv'}: cannot write the CSV: {os.strerror(errno.EIO)}\n"
    )


def test_the_checks_before_the_work(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``check_directory`` (before a run) refuses what writing would refuse after it."""
    (tmp_path / "d").mkdir()
    (tmp_path / "f").write_text("", "utf-8")
    refused = {
        "": "'': the file name is empty",
        f"{tmp_path}/": f"{tmp_path}/: is a directory, not a file name",
        str(tmp_path / "d"): f"{tmp_path / 'd'}: is a directory",
        str(tmp_path / "f" / "x"): f"{tmp_path / 'f' / 'x'}: {tmp_path / 'f'} is a file, not a "
        "directory",
        str(tmp_path / "f" / "y" / "x"): f"{tmp_path / 'f' / 'y' / 'x'}: {tmp_path / 'f'} is a "
        "file, not a directory",
        str(tmp_path / "n" / "x"): f"{tmp_path / 'n' / 'x'}: directory {tmp_path / 'n'} does not "
        "exist",
    }
    for path, message in refused.items():
        assert output_problem(path) == message
        with pytest.raises(typer.Exit) as info:
            check_directory(path)
        assert info.value.exit_code == 2
        assert capsys.readouterr().err == message + "\n"
    assert output_problem(tmp_path / "new.json") is None
    assert output_problem(tmp_path / "f") is None  # an existing file is replaced


def test_simulate_refuses_a_directory_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import syncguard.cli.simulate_cmd as simulate_cmd

    def no_run(*_: object, **__: object) -> None:
        raise AssertionError("the run started")

    monkeypatch.setattr(simulate_cmd, "run_with", no_run)
    (tmp_path / "run.json").mkdir()
    code, _, err = cli(capsys, COMMANDS["simulate --out"](str(tmp_path / "run.json"), tmp_path))
    assert code == 2 and err == f"{tmp_path / 'run.json'}: is a directory\n"


# -- targets that are not regular files -----------------------------------------------------


def test_a_named_pipe_is_written_into_not_replaced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Like ``--out /dev/null`` or ``--out /dev/stdout``: the rename of the atomic writer
    would replace the device (as root, /dev/null itself) with a regular file."""
    fifo = tmp_path / "run.json"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    code, _, err = cli(capsys, COMMANDS["simulate --out"](str(fifo), tmp_path))
    reader.join(30)
    assert code == 0, err
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    assert json.loads(got[0])["outcome"]["aborted"] is False
    assert names(tmp_path) == ["run.json"]


def test_a_symbolic_link_is_followed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The file a link points to is replaced, the link stays a link."""
    (tmp_path / "real").mkdir()
    real = tmp_path / "real" / "run.json"
    real.write_text("old", "utf-8")
    link = tmp_path / "run.json"
    link.symlink_to(real)
    code, _, err = cli(capsys, COMMANDS["simulate --out"](str(link), tmp_path))
    assert code == 0, err
    assert link.is_symlink() and json.loads(real.read_text("utf-8"))["outcome"]
    assert names(tmp_path / "real") == ["run.json"]


# -- graphviz missing -------------------------------------------------------------------------


DRAWN = {
    "render": (lambda out: ["render", str(FIG2), "-o", out], "map", "graph scenario {"),
    "trace render": (
        lambda out: ["trace", "render", str(TRACE), "-o", out],
        "plans",
        "digraph plan_versions {",
    ),
}


@pytest.mark.parametrize("drawn", sorted(DRAWN))
@pytest.mark.parametrize("suffix", [".svg", ".png"])
def test_without_graphviz_no_file_is_written_that_was_not_asked_for(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    suffix: str,
    drawn: str,
) -> None:
    """``render -o map.svg`` and ``trace render -o plans.svg`` with no graphviz on PATH used to
    write (over) ``map.dot`` / ``plans.dot``."""
    args, stem, start = DRAWN[drawn]
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    dot = tmp_path / f"{stem}.dot"
    dot.write_text("the user's own file", "utf-8")
    out = tmp_path / f"{stem}{suffix}"
    code, stdout, err = cli(capsys, args(str(out)))
    assert code == 2, err
    text = " ".join(err.split())
    assert text.startswith(f"syncguard: {out}: graphviz is missing"), text
    assert f"use -o {dot}" in text and "apt-get install graphviz" in text
    assert stdout == ""
    assert dot.read_text("utf-8") == "the user's own file"
    assert names(tmp_path) == ["empty-bin", dot.name]
    # the suggestion works without graphviz
    code, stdout, err = cli(capsys, args(str(dot)))
    assert code == 0, err
    assert dot.read_text("utf-8").startswith(start)
    assert stdout == f"wrote {dot}\n"


E3 = ROOT / "tests" / "data" / "examples" / "e3_no_energy.yaml"


def test_verify_out_dir_must_be_named(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, ["verify", str(E3), "--out-dir", ""])
    assert code == 2 and err.strip() == "--out-dir: needs a directory, not an empty name"


@pytest.mark.parametrize("kind", ["file", "directory"])
def test_verify_never_replaces_a_file_that_is_not_a_trace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    out = tmp_path / "t"
    out.mkdir()
    target = out / "e3_no_energy.0.plan.trace.json"
    if kind == "file":
        target.write_text("my notes\n")
    else:
        target.mkdir()
    code, stdout, err = cli(capsys, ["verify", str(E3), "--out-dir", str(out)])
    assert code == 2, err
    assert f"--out-dir: {target} exists and is not a syncguard trace; not replaced" in err
    assert stdout == ""  # refused before any work
    assert target.read_text() == "my notes\n" if kind == "file" else target.is_dir()


def test_verify_replaces_its_own_earlier_trace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t"
    assert cli(capsys, ["verify", str(E3), "--out-dir", str(out)])[0] == 0
    first = (out / "e3_no_energy.0.plan.trace.json").read_bytes()
    assert cli(capsys, ["verify", str(E3), "--out-dir", str(out)])[0] == 0
    assert (out / "e3_no_energy.0.plan.trace.json").read_bytes() == first
