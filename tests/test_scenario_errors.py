"""Malformed scenario files: every problem is located (file:line:col: field: message), exit 2.

Each file in ``tests/data/malformed/`` starts with one or more comment lines
``# expect: LINE FIELD: FRAGMENT`` (``-`` for no field) naming the problems it must produce.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from syncguard.cli.main import run
from syncguard.model import ModelError, ScenarioError
from syncguard.scenario import load_scenario, parse_scenario

DATA = Path(__file__).parent / "data"
MALFORMED = sorted((DATA / "malformed").glob("*.yaml"))
EXPECT = re.compile(r"^# expect: (\d+) (\S+): (.*)$")


def expectations(path: Path) -> list[tuple[int, str, str]]:
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        match = EXPECT.match(line)
        if not match:
            break
        out.append((int(match.group(1)), match.group(2), match.group(3)))
    return out


def validate(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(["validate", *args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_there_are_enough_malformed_files() -> None:
    assert len(MALFORMED) >= 35
    for path in MALFORMED:
        assert expectations(path), f"{path.name} has no '# expect:' header"


@pytest.mark.parametrize("path", MALFORMED, ids=[p.stem for p in MALFORMED])
def test_malformed_file_is_located(capsys: pytest.CaptureFixture[str], path: Path) -> None:
    name = str(path)
    code, out, err = validate(capsys, name)
    assert code == 2
    assert "Traceback" not in out + err
    assert "ok" not in out
    for line, field, fragment in expectations(path):
        subject = "" if field == "-" else re.escape(field) + ": "
        pattern = rf"^{re.escape(name)}:{line}:\d+: {subject}.*{re.escape(fragment)}"
        assert re.search(pattern, err, re.M), f"expected {line} {field}: {fragment!r} in\n{err}"
    # every reported line is located
    for reported in err.strip().splitlines():
        assert re.match(rf"^{re.escape(name)}:\d+:\d+: ", reported), reported


@pytest.mark.parametrize("path", MALFORMED, ids=[p.stem for p in MALFORMED])
def test_api_raises_scenario_error_with_positions(path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    problems = info.value.problems
    assert problems
    lines = path.read_text(encoding="utf-8").count("\n") + 1
    for problem in problems:
        assert problem.file == str(path)
        assert 1 <= problem.line <= lines
        assert problem.column >= 1


def test_several_problems_are_all_reported() -> None:
    path = DATA / "malformed" / "several_problems.yaml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    fields = {p.field for p in info.value.problems}
    assert {
        "horizon",
        "agents.U.energy.capcity",
        "agents.G.start",
        "sync.U[0].at",
        "tasks[0].at[0]",
        "tasks[1].id",
        "disturbances.schedule[0].step",
        "check[0]",
    } <= fields
    lines = [p.line for p in info.value.problems]
    assert lines == sorted(lines)


def test_missing_file_is_line_zero(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    code, _, err = validate(capsys, str(missing))
    assert code == 2
    assert f"{missing}: no such file" in err
    with pytest.raises(ScenarioError) as info:
        load_scenario(missing)
    assert info.value.problems[0].line == 0


def test_non_utf8_file_is_line_zero(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("format: syncguard/1\nname: caf\xe9\n".encode("latin-1"))
    code, _, err = validate(capsys, str(path))
    assert code == 2
    assert "not UTF-8" in err
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert (info.value.problems[0].line, info.value.problems[0].column) == (0, 0)


def test_directory_is_reported(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = validate(capsys, str(tmp_path))
    assert code == 2
    assert "directory" in err


def test_nothing_in_the_file_is_executed(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    text = (
        "format: syncguard/1\n"
        f"name: !!python/object/apply:os.system ['touch {marker}']\n"
        "horizon: 2\n"
        "graph: {grid: {width: 1, height: 1}}\n"
        "agents: {U: {kind: uav, start: '0,0'}}\n"
    )
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "evil.yaml")
    assert not marker.exists()
    assert info.value.problems[0].field == "name"
    assert info.value.problems[0].line == 2


def test_alias_bomb_is_refused_quickly() -> None:
    lines = ["format: syncguard/1", "a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        prev = f"*a{i - 1}"
        lines.append(f"a{i}: &a{i} [{', '.join([prev] * 10)}]")
    with pytest.raises(ScenarioError) as info:
        parse_scenario("\n".join(lines) + "\n", "bomb.yaml")
    assert any("too large" in p.message for p in info.value.problems)


def test_recursive_alias_is_reported() -> None:
    text = "format: syncguard/1\nname: &x [*x]\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "loop.yaml")
    assert any("recursive" in p.message for p in info.value.problems)


def test_model_error_is_converted_to_a_problem(monkeypatch: pytest.MonkeyPatch) -> None:
    import syncguard.scenario.loader as loader

    def broken(spec: object) -> None:
        raise ModelError("something the checks missed")

    monkeypatch.setattr(loader, "build_mission", broken)
    text = (DATA / "examples" / "e3_no_energy.yaml").read_text(encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "e3.yaml")
    assert "something the checks missed" in str(info.value)
    assert info.value.problems[0].line >= 1


def test_scenario_error_message_lists_every_problem() -> None:
    text = "format: syncguard/1\nname: 1\nhorizon: x\ngraph: {grid: {width: 1, height: 1}}\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "s.yaml")
    message = str(info.value)
    assert "s.yaml:2:7: name:" in message
    assert "s.yaml:3:10: horizon:" in message
    assert "agents: missing required key" in message
