"""The report formats of ``verify`` and the trace schema, validated against schemas.

- traces the verifier writes validate against the shipped ``trace.schema.json``; broken ones
  do not;
- JUnit XML validates against ``tests/data/junit-10.xsd`` (the Jenkins junit-10 shape);
- SARIF validates against ``tests/data/sarif-2.1.0-subset.schema.json``: the official SARIF
  2.1.0 schema cannot be downloaded here, so that file is a reduced but faithful subset (the
  official required properties, types and enums of the objects we emit; unknown properties
  forbidden as in the official schema).
"""

from __future__ import annotations

import copy
import json
from importlib import resources
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from lxml import etree

from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, OK, UNKNOWN, VIOLATED
from syncguard.cli.verify_cmd import exit_code, file_labels
from syncguard.model.exceptions import Problem
from syncguard.scenario import CheckEntry, load_scenario
from syncguard.verifier import PropertyName, PropertySpec, Status, Verdict, check, trace_schema
from syncguard.verifier.isolate import CheckFailure, Task, budget_verdict
from syncguard.verifier.report import (
    CheckResult,
    FileResult,
    artifact_uri,
    json_report,
    junit_report,
    sarif_report,
)
from syncguard.verifier.verdict import Bound, CheckContext, Coverage, Location, Provenance

DATA = Path(__file__).parent / "data"
EXAMPLES = DATA / "examples"
E1 = EXAMPLES / "e1_line_depot.yaml"
E3 = EXAMPLES / "e3_no_energy.yaml"
FIG2_DESIGN = EXAMPLES / "design_fig2_demo.yaml"

VIOLATIONS = [
    (E1, PropertySpec("sync", "U")),
    (E1, PropertySpec("satisfaction", "U", assume="none")),
    (E1, PropertySpec("theorem2", assume="none")),
    (E1, PropertySpec("recoverability", max_steps=2)),
    (E3, PropertySpec("plan")),
    (FIG2_DESIGN, PropertySpec("recoverability", until_sync=True)),
    (EXAMPLES / "e2_rendezvous_alg1.yaml", PropertySpec("sync", "A", assume="none")),
]


@pytest.fixture(scope="module")
def traces() -> list[dict[str, Any]]:
    out = []
    for path, spec in VIOLATIONS:
        verdict = check(load_scenario(path), spec)
        assert verdict.status == "violated", (path, spec)
        assert verdict.trace is not None
        out.append(json.loads(json.dumps(verdict.trace.to_data())))
    return out


def validator() -> jsonschema.Draft202012Validator:
    schema = trace_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_the_trace_schema_is_shipped_in_the_package() -> None:
    text = resources.files("syncguard").joinpath("schemas/trace.schema.json").read_text("utf-8")
    schema = json.loads(text)
    assert schema["properties"]["format"] == {"const": "syncguard-trace/1"}
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"


def test_traces_of_the_verifier_validate(traces: list[dict[str, Any]]) -> None:
    v = validator()
    for trace in traces:
        errors = list(v.iter_errors(trace))
        assert not errors, [e.message for e in errors]


def _broken(trace: dict[str, Any], edit: str) -> dict[str, Any]:
    t = copy.deepcopy(trace)
    step = t["steps"][-1]
    agent = t["agents"][0]
    if edit == "format":
        t["format"] = "syncguard-trace/2"
    elif edit == "missing violation":
        del t["violation"]
    elif edit == "unknown key":
        t["extra"] = 1
    elif edit == "node not a string":
        step["realized"][agent]["node"] = 3
    elif edit == "negative energy":
        step["realized"][agent]["energy"] = -1
    elif edit == "bad sha256":
        t["scenario"]["sha256"] = "xyz"
    elif edit == "unknown property":
        t["property"]["name"] = "liveness"
    elif edit == "planner without called":
        del step["planner"]["called"]
    elif edit == "n_star zero":
        step["recoveries"] = [{"agent": agent, "n_star": 0, "path": []}]
    elif edit == "no steps":
        t["steps"] = []
    return t


@pytest.mark.parametrize(
    "edit",
    [
        "format",
        "missing violation",
        "unknown key",
        "node not a string",
        "negative energy",
        "bad sha256",
        "unknown property",
        "planner without called",
        "n_star zero",
        "no steps",
    ],
)
def test_broken_traces_do_not_validate(traces: list[dict[str, Any]], edit: str) -> None:
    assert not validator().is_valid(_broken(traces[0], edit))


# -- results to report ---------------------------------------------------------------------------


def _verdict(status: Status, spec: PropertySpec, expect: Status | None, line: int = 3) -> Verdict:
    context = CheckContext(
        scenario="cases/a.yaml",
        spec=spec,
        mission="mission-a",
        bound=Bound(horizon=4, envelope=None),
        provenance=Provenance("syncguard 0.1.0", "4.15.4", "0" * 64, 0, "alg3"),
        expect=expect,
        location=Location(line, 5),
    )
    coverage = Coverage("explicit", complete=True)
    return Verdict(context, status, f"because {status}", coverage, seconds=0.25)


def _result(
    status: Status, expect: Status | None, name: PropertyName = "plan", trace: str | None = None
) -> CheckResult:
    spec = PropertySpec(name)
    return CheckResult(
        file="cases/a.yaml",
        index=0,
        entry=CheckEntry(spec, expect, Location(3, 5)),
        verdict=_verdict(status, spec, expect),
        trace_path=trace,
    )


def _error() -> CheckResult:
    return CheckResult(
        file="cases/a.yaml",
        index=1,
        entry=CheckEntry(PropertySpec("theorem1"), None, Location(4, 5)),
        failure=CheckFailure("RuntimeError: boom", "Traceback ..."),
    )


def _files(*checks: CheckResult, problems: tuple[Problem, ...] = ()) -> list[FileResult]:
    return [FileResult("cases/a.yaml", "mission-a", "0" * 64, problems, tuple(checks))]


def test_failed_and_matches() -> None:
    assert not _result("holds", "holds").failed
    assert _result("holds", "violated").failed
    assert _result("violated", None).failed
    assert not _result("violated", "violated").failed
    assert not _result("unknown", None).failed
    assert _result("unknown", "holds").failed
    assert not _result("vacuous", None).failed
    assert _error().failed and _error().status == "error"
    assert _result("holds", None).matches is None


def test_exit_codes_of_design_section_8() -> None:
    assert exit_code(_files(_result("holds", None))) == OK
    assert exit_code(_files(_result("holds", None), _result("violated", None))) == VIOLATED
    assert exit_code(_files(_result("holds", None), _result("unknown", None))) == UNKNOWN
    assert exit_code(_files(_result("violated", None), _result("unknown", None))) == VIOLATED
    # CI mode: every verdict matches its expect, violated or not
    assert exit_code(_files(_result("violated", "violated"), _result("holds", "holds"))) == OK
    assert exit_code(_files(_result("unknown", "unknown"))) == OK
    assert exit_code(_files(_result("holds", "violated"))) == VIOLATED
    assert exit_code(_files(_result("unknown", "holds"))) == VIOLATED
    bad = (Problem("cases/a.yaml", 2, 1, "horizon", "must be >= 0"),)
    assert exit_code(_files(_result("holds", "holds"), problems=bad)) == BAD_INPUT
    assert exit_code(_files(_result("holds", "holds"), _error(), problems=bad)) == INTERNAL


def test_file_labels_are_distinct() -> None:
    assert file_labels(["a/scenario.yaml", "b/x.yaml"]) == ["scenario", "x"]
    assert file_labels(["a/fig2/scenario.yaml", "a/road/scenario.yaml"]) == [
        "fig2-scenario",
        "road-scenario",
    ]
    assert file_labels(["s.yaml", "s.yaml"]) == ["s", "s-2"]


def test_json_report_is_verdict_data_plus_the_trace() -> None:
    files = _files(_result("violated", None, trace="out/a.0.plan.trace.json"), _error())
    data = json_report(files)
    assert data[0] == {
        **_verdict("violated", PropertySpec("plan"), None).to_data(),
        "trace": "out/a.0.plan.trace.json",
    }
    assert data[1]["status"] == "error" and "boom" in data[1]["reason"]
    assert "seconds" not in json.dumps(data)


# -- JUnit ----------------------------------------------------------------------------------------


def junit_schema() -> etree.XMLSchema:
    return etree.XMLSchema(etree.parse(str(DATA / "junit-10.xsd")))


def test_junit_validates_and_counts() -> None:
    files = _files(
        _result("holds", "holds"),
        _result("violated", None, "sync", trace="out/t.json"),
        _result("holds", "violated", "theorem2"),
        _result("unknown", None, "recoverability"),
        _error(),
    )
    files.append(
        FileResult("bad.yaml", problems=(Problem("bad.yaml", 7, 52, "horizon", "must be >= 0"),))
    )
    xml = junit_report(files)
    doc = etree.fromstring(xml.encode("utf-8"))
    schema = junit_schema()
    assert schema.validate(doc), schema.error_log
    suites = doc.findall("testsuite")
    assert [s.get("name") for s in suites] == ["cases/a.yaml", "bad.yaml"]
    a = suites[0]
    assert (a.get("tests"), a.get("failures"), a.get("errors"), a.get("skipped")) == (
        "5",
        "2",
        "1",
        "1",
    )
    cases = a.findall("testcase")
    assert [c.get("name") for c in cases] == [
        "plan",
        "sync",
        "theorem2",
        "recoverability",
        "theorem1",
    ]
    assert {c.get("classname") for c in cases} == {"mission-a"}
    assert cases[0].find("failure") is None
    assert cases[1].find("failure").get("message") == "violated: because violated"
    assert "trace: out/t.json" in cases[1].find("failure").text
    assert cases[2].find("failure").get("message").startswith("expected violated, got holds")
    assert cases[3].find("skipped") is not None
    assert cases[4].find("error") is not None
    bad = suites[1].find("testcase/error")
    assert "bad.yaml:7:52: horizon: must be >= 0" in bad.text
    assert doc.get("tests") == "6" and doc.get("failures") == "2" and doc.get("errors") == "2"


def test_junit_with_characters_xml_cannot_hold_still_parses() -> None:
    """A control character in a file path or a message, or a lone surrogate, is written as a
    visible escape: the report parses and says what was there."""
    path = "cases/a\x01\x1b[31m.yaml"
    files = [
        FileResult(path, problems=(Problem(path, 3, 1, "name", "bad \x0b value \ud800"),)),
    ]
    xml = junit_report(files)
    doc = etree.fromstring(xml.encode("utf-8"))
    assert junit_schema().validate(doc)
    suite = doc.find("testsuite")
    assert suite.get("name") == "cases/a\\x01\\x1b[31m.yaml"
    assert "bad \\x0b value \\ud800" in suite.find("testcase/error").text
    # tab, newline and ordinary non-ASCII text are kept as they are
    files = [FileResult("t\u00e9st.yaml", problems=(Problem("t.yaml", 1, 1, "x", "a\tb\nc"),))]
    doc = etree.fromstring(junit_report(files).encode("utf-8"))
    assert doc.find("testsuite").get("name") == "t\u00e9st.yaml"
    assert "a\tb\nc" in doc.find("testsuite/testcase/error").text


def test_the_junit_schema_rejects_what_ci_would_not_read() -> None:
    schema = junit_schema()
    no_name = etree.fromstring(
        b'<testsuites><testsuite tests="1" failures="0" errors="0"/></testsuites>'
    )
    assert not schema.validate(no_name)
    stray = etree.fromstring(
        b'<testsuites><testsuite name="a" tests="1" failures="0" errors="0">'
        b'<testcase name="x" line="3"/></testsuite></testsuites>'
    )
    assert not schema.validate(stray)


# -- SARIF ----------------------------------------------------------------------------------------


def sarif_validator() -> jsonschema.Draft202012Validator:
    schema = json.loads((DATA / "sarif-2.1.0-subset.schema.json").read_text("utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_sarif_validates_with_one_result_per_failing_check() -> None:
    files = _files(
        _result("holds", "holds"),
        _result("violated", None, "sync", trace="out/t.json"),
        _result("holds", "violated", "theorem2"),
        _result("unknown", None, "recoverability"),
        _error(),
    )
    files.append(
        FileResult("bad dir/bad.yaml", problems=(Problem("bad dir/bad.yaml", 7, 52, "", "nope"),))
    )
    sarif = sarif_report(files)
    errors = list(sarif_validator().iter_errors(sarif))
    assert not errors, [e.message for e in errors]
    run = sarif["runs"][0]
    driver = run["tool"]["driver"]
    assert driver["name"] == "syncguard" and driver["version"]
    rule_ids = [r["id"] for r in driver["rules"]]
    results = run["results"]
    assert [r["ruleId"] for r in results] == ["sync", "theorem2", "scenario"]
    for r in results:
        assert rule_ids[r["ruleIndex"]] == r["ruleId"]
    sync = results[0]
    assert sync["message"]["text"] == "sync: violated: because violated"
    loc = sync["locations"][0]["physicalLocation"]
    assert loc == {
        "artifactLocation": {"uri": "cases/a.yaml"},
        "region": {"startLine": 3, "startColumn": 5},
    }
    assert (
        sync["relatedLocations"][0]["physicalLocation"]["artifactLocation"]["uri"] == "out/t.json"
    )
    assert results[2]["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == (
        "bad%20dir/bad.yaml"
    )
    invocation = run["invocations"][0]
    assert invocation["executionSuccessful"] is False
    assert "boom" in invocation["toolExecutionNotifications"][0]["message"]["text"]


def test_the_sarif_subset_schema_rejects_broken_logs() -> None:
    v = sarif_validator()
    good = sarif_report(_files(_result("violated", None)))
    assert v.is_valid(good)
    for edit in ("version", "driver name", "message", "startLine", "unknown key"):
        bad = copy.deepcopy(good)
        result = bad["runs"][0]["results"][0]
        if edit == "version":
            bad["version"] = "2.0.0"
        elif edit == "driver name":
            del bad["runs"][0]["tool"]["driver"]["name"]
        elif edit == "message":
            del result["message"]
        elif edit == "startLine":
            result["locations"][0]["physicalLocation"]["region"]["startLine"] = 0
        else:
            result["lineNumber"] = 3
        assert not v.is_valid(bad), edit


def test_artifact_uri() -> None:
    assert artifact_uri("case_studies/fig2_demo/scenario.yaml") == (
        "case_studies/fig2_demo/scenario.yaml"
    )
    assert artifact_uri("/abs/a b.yaml") == "file:///abs/a%20b.yaml"


def test_budget_verdict_is_unknown_with_the_budget_in_the_reason() -> None:
    sc = load_scenario(E1)
    task = Task(sc.path, sc.sha256, CheckEntry(PropertySpec("sync", "U")), 1.5)
    v = budget_verdict(sc, task, 2.0)
    assert v.status == "unknown" and v.reason == "budget of 1.5 s exhausted"
    assert v.coverage == Coverage("explicit", complete=False)
