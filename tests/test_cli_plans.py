"""The plan quantifier at the command line and in the format: ``plans:`` in a check entry,
``verify --plans``, and every report naming the quantifier and the engine (docs/verify.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from lxml import etree

from syncguard.cli.main import run
from syncguard.scenario import load_scenario

DATA = Path(__file__).parent / "data"
E1 = DATA / "examples" / "e1_line_depot.yaml"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture(autouse=True)
def _traces_elsewhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


def test_a_check_entry_takes_plans(tmp_path: Path) -> None:
    text = E1.read_text("utf-8").replace(
        "  - {property: plan, expect: holds}",
        "  - {property: plan, expect: holds}\n  - {property: sync, agent: U, plans: every-optimal}",
    )
    path = tmp_path / "s.yaml"
    path.write_text(text, "utf-8")
    checks = load_scenario(path).checks
    assert [c.spec.plans for c in checks[:3]] == ["own", "every-optimal", "own"]
    assert checks[1].spec.label() == "sync agent=U plans=every-optimal"


def test_verify_plans_puts_every_entry_under_the_quantifier(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = cli(capsys, "verify", str(E1), "--plans", "every-optimal", "--format", "json")
    assert code == 0  # e1's expects hold under every optimal plan too (they are the reference's)
    data = json.loads(out)
    assert {r["plans"] for r in data} == {"every-optimal"}
    assert [r["engine"] for r in data] == ["symbolic"] + ["explicit"] * 8
    searched = [r for r in data if "runs" in r["coverage"]]
    assert all("choice_points" in r["coverage"] and "merged" in r["coverage"] for r in searched)
    assert all(r["property"].endswith("plans=every-optimal") for r in data)


def test_text_junit_and_sarif_name_the_quantifier(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "verify", str(E1), "--property", "sync", "--agent", "U")
    assert code == 1
    assert "; plans: own (1); engine: explicit (1);" in out.splitlines()[-1]
    code, out, _ = cli(
        capsys, "verify", str(E1), "--property", "sync", "--agent", "U", "--format", "junit"
    )
    doc = etree.fromstring(out.encode("utf-8"))
    assert "plans: own; engine: explicit" in doc.findtext(".//testcase/system-out")
    code, out, _ = cli(
        capsys,
        "verify",
        str(E1),
        "--property",
        "sync",
        "--agent",
        "U",
        "--plans",
        "every-optimal",
        "--format",
        "sarif",
    )
    result = json.loads(out)["runs"][0]["results"][0]
    assert result["properties"]["plans"] == "every-optimal"
    assert result["properties"]["engine"] == "explicit"


def test_a_bad_quantifier_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, "verify", str(E1), "--plans", "sometimes")
    assert code == 2
    assert "--plans" in err
