"""Results of ``syncguard verify`` as data, and their reports: JSON, JUnit XML and SARIF 2.1.0.

A :class:`FileResult` is one scenario file: the problems that made it unreadable, or one
:class:`CheckResult` per checked property. A check *fails* when its verdict differs from its
``expect``, or, without an ``expect``, when it is ``violated``; a check that raised (a bug) is
an error, never a verdict. The reports only read these results:

- :func:`json_report`: one ``Verdict.to_data()`` per check (deterministic), plus ``trace``;
- :func:`junit_report`: one ``<testsuite>`` per file, one ``<testcase>`` per check, in the
  shape of the Jenkins ``junit-10.xsd``;
- :func:`sarif_report`: SARIF 2.1.0, one result per failing check, located at its ``check:``
  entry.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import PurePath
from typing import Any
from urllib.parse import quote

from syncguard import __version__
from syncguard.model.exceptions import Problem
from syncguard.model.properties import PROPERTIES, PropertySpec, Status
from syncguard.scenario import CheckEntry
from syncguard.verifier.isolate import CheckFailure
from syncguard.verifier.verdict import Verdict

SARIF_SCHEMA = "https://json.schemastore.org/sarif-2.1.0.json"

RULES: dict[str, str] = {
    "plan": "The planner finds an initial plan τ^0 ⊨ Ξ^0 within the horizon.",
    "theorem1": "Theorem 1: without disturbances, the realized trajectory satisfies Ξ_from by H "
    "(Alg. 1 planner).",
    "sync": "Lemma 1: the agent is in sync at k*_i when every disturbance before is recoverable "
    "in time (Alg. 3 planner).",
    "satisfaction": "Lemma 2: the agent satisfies X̂' at k'_i when every disturbance before is "
    "recoverable in time (Alg. 3 planner).",
    "theorem2": "Theorem 2: under its conditions 1–3 the realized trajectory satisfies Ξ_from "
    "by H (Alg. 3 planner).",
    "recoverability": "Every disturbance of the envelope is n-step recoverable within the bound.",
    "scenario": "The scenario file is valid (format syncguard/1).",
}
"""SARIF rules: one per property, and one for invalid scenario files."""


@dataclass(frozen=True)
class CheckResult:
    """One property checked on one file."""

    file: str
    index: int
    entry: CheckEntry
    verdict: Verdict | None = None
    failure: CheckFailure | None = None
    trace_path: str | None = None

    @property
    def spec(self) -> PropertySpec:
        return self.entry.spec

    @property
    def expect(self) -> Status | None:
        return self.entry.expect

    @property
    def line(self) -> int:
        return self.entry.location.line

    @property
    def column(self) -> int:
        return self.entry.location.column

    @property
    def label(self) -> str:
        return self.spec.label()

    @property
    def status(self) -> str:
        """The verdict's status, or ``error`` for a check that raised."""
        return "error" if self.verdict is None else self.verdict.status

    @property
    def reason(self) -> str:
        if self.verdict is not None:
            return self.verdict.reason
        return "internal error: " + (self.failure.message if self.failure else "no verdict")

    @property
    def seconds(self) -> float:
        if self.verdict is not None:
            return self.verdict.seconds
        return self.failure.seconds if self.failure else 0.0

    @property
    def matches(self) -> bool | None:
        """Whether the verdict is the expected one (``None`` without ``expect``)."""
        return None if self.expect is None else self.expect == self.status

    @property
    def failed(self) -> bool:
        """A mismatch with ``expect``, or (without one) a violation, or an error."""
        if self.verdict is None:
            return True
        if self.expect is not None:
            return self.expect != self.verdict.status
        return self.verdict.status == "violated"

    def failure_message(self) -> str:
        """Why the check failed, in one line."""
        if self.expect is not None and self.expect != self.status:
            return f"expected {self.expect}, got {self.status}: {self.reason}"
        return f"{self.status}: {self.reason}"


@dataclass(frozen=True)
class FileResult:
    """One scenario file: its located problems (nothing was checked) or its checks."""

    path: str
    name: str | None = None
    sha256: str | None = None
    problems: tuple[Problem, ...] = ()
    checks: tuple[CheckResult, ...] = ()


# -- JSON ---------------------------------------------------------------------------------------


def json_report(files: list[FileResult]) -> list[dict[str, Any]]:
    """One ``Verdict.to_data()`` per check, with ``trace`` (the trace file of a violation, else
    ``null``). A check that raised gives ``status: "error"`` with the message as ``reason``.
    Deterministic: no times, no hash-ordered collections."""
    out: list[dict[str, Any]] = []
    for f in files:
        for c in f.checks:
            if c.verdict is not None:
                out.append({**c.verdict.to_data(), "trace": c.trace_path})
            else:
                out.append(
                    {
                        "scenario": f.path,
                        "mission": f.name,
                        "property": c.label,
                        "plans": c.spec.plans,
                        "status": "error",
                        "expect": c.expect,
                        "reason": c.reason,
                        "trace": None,
                    }
                )
    return out


# -- JUnit XML ----------------------------------------------------------------------------------


def _seconds(value: float) -> str:
    return f"{value:.3f}"


def _where(path: str, line: int, column: int) -> str:
    return f"{path}:{line}:{column}" if line else path


def junit_report(files: list[FileResult]) -> str:
    """JUnit XML (the Jenkins ``junit-10.xsd`` shape): ``<testsuites>``, a ``<testsuite>`` per
    file (``name`` = file path), a ``<testcase>`` per check (``classname`` = the scenario's
    name, ``name`` = the property label), ``<failure>`` for a failing check, ``<skipped>`` for an
    ``unknown`` that was not expected, ``<error>`` for a check that raised or a file that could
    not be read."""
    root = ET.Element("testsuites", name="syncguard verify")
    totals = {"tests": 0, "failures": 0, "errors": 0}
    total_time = 0.0
    for f in files:
        counts, suite_time = _junit_suite(root, f)
        for key in totals:
            totals[key] += counts[key]
        total_time += suite_time
    for key, value in totals.items():
        root.set(key, str(value))
    root.set("time", _seconds(total_time))
    _xml_safe(root)
    ET.indent(root)
    body = ET.tostring(root, encoding="unicode")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + body + "\n"


_NOT_XML = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")
"""Characters XML 1.0 cannot hold at all, not even as character references."""


def _xml_char(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def _xml_safe(root: ET.Element) -> None:
    """Write each character XML cannot hold (a control character in a file path or a message,
    a lone surrogate) as a visible escape such as ``\\x1b``, so the report always parses."""
    for element in root.iter():
        if element.text:
            element.text = _NOT_XML.sub(_xml_char, element.text)
        if element.tail:
            element.tail = _NOT_XML.sub(_xml_char, element.tail)
        for key, value in element.attrib.items():
            element.set(key, _NOT_XML.sub(_xml_char, value))


def _junit_suite(root: ET.Element, f: FileResult) -> tuple[dict[str, int], float]:
    """Add the ``<testsuite>`` of one file; return its counts and its time."""
    suite = ET.SubElement(root, "testsuite", name=f.path)
    counts = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    suite_time = 0.0
    _junit_properties(suite, f)
    classname = f.name or PurePath(f.path).stem
    if f.problems:
        counts["tests"] += 1
        counts["errors"] += 1
        _junit_invalid_file(suite, f, classname)
    for c, name in zip(f.checks, _case_names(f.checks), strict=True):
        counts["tests"] += 1
        suite_time += c.seconds
        outcome = _junit_case(suite, f, c, name, classname)
        if outcome is not None:
            counts[outcome] += 1
    # the counts are only known now; attributes keep the order they are set in
    for key, value in counts.items():
        suite.set(key, str(value))
    suite.set("time", _seconds(suite_time))
    suite.set("file", f.path)
    return counts, suite_time


def _junit_properties(suite: ET.Element, f: FileResult) -> None:
    """The suite's ``<properties>``: the file, its mission and hash (when known), the version."""
    props = ET.SubElement(suite, "properties")
    ET.SubElement(props, "property", name="scenario", value=f.path)
    if f.name is not None:
        ET.SubElement(props, "property", name="mission", value=f.name)
    if f.sha256 is not None:
        ET.SubElement(props, "property", name="sha256", value=f.sha256)
    ET.SubElement(props, "property", name="syncguard", value=__version__)


def _junit_invalid_file(suite: ET.Element, f: FileResult, classname: str) -> None:
    """One ``scenario`` test case in error, listing the problems that made the file unreadable."""
    case = ET.SubElement(suite, "testcase", name="scenario", classname=classname, time="0")
    err = ET.SubElement(
        case,
        "error",
        type="invalid scenario",
        message=f"{len(f.problems)} problem(s) in {f.path}",
    )
    err.text = "\n".join(str(p) for p in f.problems)


def _case_names(checks: tuple[CheckResult, ...]) -> list[str]:
    """Test case names: the property label, ``#2``, ``#3``, ... on repeats (names must differ)."""
    seen: dict[str, int] = {}
    names: list[str] = []
    for c in checks:
        name = c.label
        seen[name] = seen.get(name, 0) + 1
        names.append(name if seen[name] == 1 else f"{name} #{seen[name]}")
    return names


def _junit_case(
    suite: ET.Element, f: FileResult, c: CheckResult, name: str, classname: str
) -> str | None:
    """Add the ``<testcase>`` of one check; return the suite count it adds to beyond ``tests``
    (``errors``, ``failures``, ``skipped``), or ``None`` for a pass."""
    case = ET.SubElement(
        suite, "testcase", name=name, classname=classname, time=_seconds(c.seconds)
    )
    outcome: str | None = None
    if c.verdict is None:
        outcome = "errors"
        err = ET.SubElement(case, "error", type="internal error", message=c.reason)
        err.text = c.failure.details if c.failure else ""
    elif c.failed:
        outcome = "failures"
        fail = ET.SubElement(case, "failure", type=c.status, message=c.failure_message())
        fail.text = _details(f, c)
    elif c.status == "unknown":
        outcome = "skipped"
        ET.SubElement(case, "skipped", message=c.reason)
    out = ET.SubElement(case, "system-out")
    out.text = _details(f, c)
    return outcome


def _details(f: FileResult, c: CheckResult) -> str:
    expect = f" (expected {c.expect})" if c.expect is not None else ""
    lines = [
        f"{_where(f.path, c.line, c.column)}: {c.label}: {c.status}{expect}",
        c.reason,
        f"plans: {c.spec.plans}; engine: {_engine(c)}",
    ]
    if c.trace_path is not None:
        lines.append(f"trace: {c.trace_path}")
    return "\n".join(lines)


def _engine(c: CheckResult) -> str:
    """Which engine decided (``-`` for a check that raised before a verdict)."""
    return "-" if c.verdict is None else c.verdict.coverage.method


# -- SARIF 2.1.0 ----------------------------------------------------------------------------------


def artifact_uri(path: str) -> str:
    """A SARIF ``artifactLocation.uri``: relative paths as relative URI references (``/``
    separators, percent-encoded), absolute ones as ``file://`` URIs."""
    pure = PurePath(path)
    if pure.is_absolute():
        return "file://" + quote(pure.as_posix())
    return quote(pure.as_posix())


def _location(path: str, line: int, column: int) -> dict[str, Any]:
    physical: dict[str, Any] = {"artifactLocation": {"uri": artifact_uri(path)}}
    if line > 0:
        region: dict[str, Any] = {"startLine": line}
        if column > 0:
            region["startColumn"] = column
        physical["region"] = region
    return {"physicalLocation": physical}


def sarif_report(files: list[FileResult]) -> dict[str, Any]:
    """SARIF 2.1.0: one result per failing check (``ruleId`` = the property, ``message`` = the
    reason, located at the ``check:`` entry), one per problem of an invalid file (rule
    ``scenario``); checks that raised are tool execution notifications."""
    rule_ids = [*PROPERTIES, "scenario"]
    results: list[dict[str, Any]] = []
    notifications: list[dict[str, Any]] = []
    for f in files:
        for p in f.problems:
            results.append(_problem_result(p, rule_ids))
        for c in f.checks:
            if c.verdict is None:
                notifications.append(_error_notification(f, c))
            elif c.failed:
                results.append(_failed_check_result(f, c, rule_ids))
    run: dict[str, Any] = {
        "tool": {
            "driver": {
                "name": "syncguard",
                "version": __version__,
                "rules": _sarif_rules(rule_ids),
            }
        },
        "invocations": [
            {
                "executionSuccessful": not notifications,
                "toolExecutionNotifications": notifications,
            }
        ],
        "results": results,
    }
    return {"$schema": SARIF_SCHEMA, "version": "2.1.0", "runs": [run]}


def _sarif_rules(rule_ids: list[str]) -> list[dict[str, Any]]:
    """The ``rules`` of the tool driver, in ``rule_ids`` order (results refer to them by index)."""
    return [
        {
            "id": rid,
            "name": rid,
            "shortDescription": {"text": RULES[rid]},
            "defaultConfiguration": {"level": "error"},
        }
        for rid in rule_ids
    ]


def _problem_result(p: Problem, rule_ids: list[str]) -> dict[str, Any]:
    """The result of one problem of an invalid scenario file (rule ``scenario``)."""
    return {
        "ruleId": "scenario",
        "ruleIndex": rule_ids.index("scenario"),
        "level": "error",
        "message": {"text": f"{p.field}: {p.message}" if p.field else p.message},
        "locations": [_location(p.file, p.line, p.column)],
    }


def _error_notification(f: FileResult, c: CheckResult) -> dict[str, Any]:
    """The tool execution notification of a check that raised (an error, not a verdict)."""
    return {
        "level": "error",
        "message": {"text": f"{f.path}: {c.label}: {c.reason}"},
        "locations": [_location(f.path, c.line, c.column)],
    }


def _failed_check_result(f: FileResult, c: CheckResult, rule_ids: list[str]) -> dict[str, Any]:
    """The result of one failing check, located at its ``check:`` entry, with its trace."""
    result: dict[str, Any] = {
        "ruleId": c.spec.name,
        "ruleIndex": rule_ids.index(c.spec.name),
        "level": "error",
        "message": {"text": f"{c.label}: {c.failure_message()}"},
        "locations": [_location(f.path, c.line, c.column)],
        "properties": {
            "status": c.status,
            "expect": c.expect,
            "property": c.label,
            "plans": c.spec.plans,
            "engine": _engine(c),
        },
    }
    if c.trace_path is not None:
        result["relatedLocations"] = [
            {
                "id": 1,
                "physicalLocation": {"artifactLocation": {"uri": artifact_uri(c.trace_path)}},
                "message": {"text": "counterexample trace (syncguard trace show)"},
            }
        ]
        result["properties"]["trace"] = c.trace_path
    return result


__all__ = [
    "RULES",
    "CheckResult",
    "FileResult",
    "artifact_uri",
    "json_report",
    "junit_report",
    "sarif_report",
]
