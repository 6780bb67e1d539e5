"""The ``validate`` and ``schema`` commands and the top-level exit-code handling."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

import syncguard
from syncguard.cli.main import run
from syncguard.scenario import scenario_json_schema

DATA = Path(__file__).parent / "data"
EXAMPLES = sorted((DATA / "examples").glob("*.yaml"))
SHIPPED = Path(syncguard.__file__).parent / "schemas" / "scenario.schema.json"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_validate_ok(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "validate", *map(str, EXAMPLES))
    assert code == 0
    assert err == ""
    for path in EXAMPLES:
        assert f"{path}: ok" in out


def test_validate_quiet(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "validate", "-q", str(EXAMPLES[0]))
    assert code == 0 and out == ""


def test_validate_mixed_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    bad = DATA / "malformed" / "horizon_bool.yaml"
    code, out, err = cli(capsys, "validate", str(EXAMPLES[0]), str(bad))
    assert code == 2
    assert f"{EXAMPLES[0]}: ok" in out
    assert f"{bad}:4:10: horizon:" in err


def test_subprocess_entry_point(tmp_path: Path) -> None:
    bad = DATA / "malformed" / "unknown_nested_key.yaml"
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", "validate", str(EXAMPLES[0]), str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert f"{bad}:11:37: agents.U.energy.capcity: unknown key 'capcity'" in done.stderr
    assert f"{EXAMPLES[0]}: ok" in done.stdout


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "--version")
    assert code == 0
    assert out.strip() == f"syncguard {syncguard.__version__}"


@pytest.mark.parametrize(
    "args", [["frobnicate"], [], ["validate"], ["--no-such-option"], ["schema", "extra"]]
)
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], args: list[str]) -> None:
    code, out, err = cli(capsys, *args)
    assert code == 2
    assert "Traceback" not in out + err


def test_internal_error_exits_4(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import syncguard.cli.validate_cmd as validate_cmd

    def boom(path: str) -> None:
        raise RuntimeError("kaboom")

    monkeypatch.setattr(validate_cmd, "load_scenario", boom)
    code, out, err = cli(capsys, "validate", str(EXAMPLES[0]))
    assert code == 4
    assert "internal error" in err and "kaboom" in err and "report" in err
    assert "Traceback" not in out + err


def test_interrupt_exits_130(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import syncguard.cli.validate_cmd as validate_cmd

    def interrupted(path: str) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(validate_cmd, "load_scenario", interrupted)
    code, _, _ = cli(capsys, "validate", str(EXAMPLES[0]))
    assert code == 130


def _schema_from_cli(capsys: pytest.CaptureFixture[str]) -> dict[str, Any]:
    code, out, _ = cli(capsys, "schema")
    assert code == 0
    schema = json.loads(out)
    assert isinstance(schema, dict)
    return schema


def test_schema_is_a_json_schema(capsys: pytest.CaptureFixture[str]) -> None:
    schema = _schema_from_cli(capsys)
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema == scenario_json_schema()
    assert set(schema["required"]) == {"format", "name", "horizon", "graph", "agents"}


def test_shipped_schema_is_up_to_date() -> None:
    shipped = json.loads(SHIPPED.read_text(encoding="utf-8"))
    assert shipped == scenario_json_schema(), (
        "regenerate with: python -m syncguard schema > src/syncguard/schemas/scenario.schema.json"
    )


def test_schema_documents_defaults() -> None:
    energy = scenario_json_schema()["$defs"]["EnergySpec"]["properties"]
    assert energy["move_cost"]["default"] == 1 and "default 1" in energy["move_cost"]["description"]
    assert energy["wait_cost"]["default"] == 0 and "default 0" in energy["wait_cost"]["description"]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_validate_against_schema(path: Path) -> None:
    validator = jsonschema.Draft202012Validator(scenario_json_schema())
    document = yaml.safe_load(path.read_text(encoding="utf-8"))
    errors = [e.message for e in validator.iter_errors(document)]
    assert errors == []


@pytest.mark.parametrize(
    "mutate",
    [
        lambda d: d["agents"]["U"]["energy"].update(capcity=3),
        lambda d: d.update(extra=1),
        lambda d: d.update(horizon="6"),
        lambda d: d.update(horizon=True),
        lambda d: d.update(format="syncguard/2"),
        lambda d: d["graph"].update(grid={"width": 2, "height": 2}),
        lambda d: d.pop("agents"),
    ],
    ids=[
        "unknown-nested-key",
        "unknown-top-key",
        "string-int",
        "bool-int",
        "v2",
        "grid+nodes",
        "no-agents",
    ],
)
def test_schema_rejects_malformed(mutate: Any) -> None:
    validator = jsonschema.Draft202012Validator(scenario_json_schema())
    document = yaml.safe_load((DATA / "examples" / "e3_no_energy.yaml").read_text("utf-8"))
    assert validator.is_valid(document)
    mutate(document)
    assert not validator.is_valid(document)
