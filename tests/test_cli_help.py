"""``-h`` of every command reads cleanly; usage errors hint at the option meant; no ``None``."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
import typer

from syncguard.cli.main import build_app, run

ROOT = Path(__file__).resolve().parents[1]
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
NO_ENERGY = ROOT / "tests" / "data" / "examples" / "e3_no_energy.yaml"

OPTIONS: dict[tuple[str, ...], set[str]] = {
    (): {"--version", "-h", "--help"},
    ("validate",): {"-q", "--quiet"},
    ("plan",): {"--json", "--timeout"},
    ("simulate",): {"--random-disturbances", "--seed", "--out", "--json"},
    ("verify",): {"--property", "--agent", "--format", "--out-dir", "--timeout"},
    ("trace",): set(),
    ("trace", "show"): {"--agent", "--steps", "--changes"},
    ("trace", "replay"): {"--scenario"},
    ("trace", "render"): {"-o", "--out", "--scenario"},
    ("render",): {"-o", "--out"},
    ("sweep",): {"--levels", "--seeds", "--first-seed", "--jobs", "--csv", "--png"},
    ("estimate",): {"--of", "--agent", "--runs", "--width", "--at-least", "--seed", "--csv"},
    ("schema",): set(),
    ("cache",): set(),
    ("cache", "info"): {"--cache"},
    ("cache", "clear"): {"--cache"},
}
"""Every option each command had before its help was rewritten (tests and the README use them)."""

FLAGS = [("plan", "--json"), ("simulate", "--json"), ("validate", "--quiet")]
FLAGS += [("trace show", "--changes")]

TYPE_PLACEHOLDER = re.compile(r"<(bool|str|int|float|path|list\[[^\]]*\]|[a-z]+ range)>")
BRACE_METAVAR = re.compile(r"\{[\w.]+\}")
WIDTHS = (60, 80, 100, 140)


def command_paths() -> list[tuple[str, ...]]:
    """Every command and sub-command of the application, the root first."""
    root: Any = typer.main.get_command(build_app())
    paths: list[tuple[str, ...]] = []

    def walk(cmd: Any, path: tuple[str, ...]) -> None:
        paths.append(path)
        for name, sub in getattr(cmd, "commands", {}).items():
            walk(sub, (*path, name))

    walk(root, ())
    return paths


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_every_command_is_covered() -> None:
    assert sorted(command_paths()) == sorted(OPTIONS)


@pytest.mark.parametrize("path", sorted(OPTIONS), ids=lambda p: " ".join(p) or "syncguard")
@pytest.mark.parametrize("width", WIDTHS)
def test_help_is_clean(
    path: tuple[str, ...],
    width: int,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("COLUMNS", str(width))
    code, out, err = cli(capsys, *path, "-h")
    assert code == 0, err
    assert out.startswith(f"Usage: syncguard {' '.join((*path, ''))}".replace("  ", " "))
    assert "<bool>" not in out
    assert not TYPE_PLACEHOLDER.search(out), TYPE_PLACEHOLDER.search(out)
    assert "``" not in out
    assert not BRACE_METAVAR.search(out), BRACE_METAVAR.search(out)
    assert "\x1b" not in out  # no colour, no terminal codes
    limit = min(width, 100)
    long = [line for line in out.splitlines() if len(line) > limit]
    assert not long, long
    assert not [line for line in out.splitlines() if line.rstrip().endswith("-")]  # no split words
    for option in OPTIONS[path] | {"-h", "--help"}:
        assert re.search(rf"(^|[\s,]){re.escape(option)}([\s,]|$)", out), option


@pytest.mark.parametrize("path", sorted(OPTIONS), ids=lambda p: " ".join(p) or "syncguard")
def test_help_is_the_same_with_no_color(
    path: tuple[str, ...], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    monkeypatch.delenv("NO_COLOR", raising=False)
    _, plain, _ = cli(capsys, *path, "-h")
    monkeypatch.setenv("NO_COLOR", "1")
    monkeypatch.setenv("TERM", "dumb")
    _, no_color, _ = cli(capsys, *path, "-h")
    assert plain == no_color


def test_the_command_list_has_one_line_per_command(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "80")
    _, out, _ = cli(capsys, "-h")
    listed = out.split("Commands:\n", 1)[1].split("\n\n", 1)[0].splitlines()
    names = [line.split()[0] for line in listed]
    assert names == [
        "validate",
        "plan",
        "simulate",
        "verify",
        "trace",
        "render",
        "sweep",
        "estimate",
        "schema",
        "cache",
    ]
    assert not [line for line in listed if line.endswith("...")]  # nothing cut short


def test_metavars_and_flags(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COLUMNS", "100")
    expected = {
        ("verify",): [
            "Usage: syncguard verify [OPTIONS] FILE...",
            "--property PROPERTY",
            "--agent AGENT",
            "--format FORMAT",
            "--out-dir DIR",
            "--timeout SECONDS",
        ],
        ("validate",): ["Usage: syncguard validate [OPTIONS] FILE..."],
        ("simulate",): ["SCENARIO", "--random-disturbances LEVEL", "--seed N", "--out FILE"],
        ("sweep",): ["--seeds N", "--jobs N", "--csv FILE", "--png FILE"],
        ("trace", "show"): ["Usage: syncguard trace show [OPTIONS] TRACE", "--agent AGENT"],
        ("trace", "render"): ["-o, --out FILE", "--scenario FILE"],
        ("render",): ["-o, --out FILE"],
    }
    for path, parts in expected.items():
        _, out, _ = cli(capsys, *path, "-h")
        for part in parts:
            assert part in out, (path, part)
    for command, flag in FLAGS:
        _, out, _ = cli(capsys, *command.split(), "-h")
        # the option's own line: the flag followed by its help, no value placeholder
        assert re.search(rf"^  (-\w, )?{flag}  ", out, re.MULTILINE), (command, flag)


def test_verify_json_hints_at_format_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "verify", str(FIG2), "--json")
    assert code == 2
    assert "No such option: --json (did you mean '--format json'?)" in err
    assert "Try 'syncguard verify -h' for help." in err
    assert out == ""


def test_format_on_a_json_command_hints_at_json(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("plan", "simulate"):
        code, _, err = cli(capsys, command, str(FIG2), "--format", "json")
        assert code == 2
        assert "No such option: --format (did you mean '--json'?)" in err


def test_close_option_names_are_suggested(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, "verify", str(FIG2), "--out-dri", "x")
    assert code == 2 and "No such option: --out-dri (did you mean '--out-dir'?)" in err
    code, _, err = cli(capsys, "trace", "show", "t.json", "--agnet", "A1")
    assert code == 2 and "(did you mean '--agent'" in err  # the closest first
    code, _, err = cli(capsys, "verify", str(FIG2), "--zzz")
    assert code == 2 and "No such option: --zzz" in err and "did you mean" not in err


def test_simulate_without_an_initial_plan_prints_no_none(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, err = cli(capsys, "simulate", str(NO_ENERGY))
    assert code == 0, err
    assert "None" not in out
    assert "step 0, all agents: no initial plan: " in out


def test_simulate_summary_names_agents(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "simulate", str(FIG2))
    assert code == 0
    assert "None" not in out
    assert "step 2, agent A2, intended D1/e4, actual e3/e4" in out
