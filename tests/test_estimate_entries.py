"""``property: estimate`` check entries: the format (located errors), what they load into,
and how ``estimate``, ``verify`` and ``validate`` treat them.

The mission is ``tests/data/estimate/gust_once.yaml`` (P(task) = 0.7 exactly, by
construction), with the entries under test appended to its ``check:`` list.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml

from syncguard.model.exceptions import ScenarioError
from syncguard.scenario import EstimateEntry, parse_scenario, scenario_json_schema

GUST = Path(__file__).parent / "data" / "estimate" / "gust_once.yaml"
BASE = GUST.read_text("utf-8")  # ends with "check:\n  - {property: plan, expect: holds}\n"
ENTRY_LINE = BASE.count("\n") + 1  # the line of the first appended entry


def _with(entries: str, base: str = BASE) -> str:
    return base + entries


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "syncguard", *args],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=cwd,
    )


def test_estimate_entries_load_as_questions_beside_the_checks() -> None:
    text = _with(
        "  - {property: estimate, expect: {at_least: 0.6}}\n"
        "  - {property: estimate, of: sync, agent: U, runs: 40, seed: 7, interval: wilson,"
        " confidence: 0.9}\n"
        "  - {property: estimate, of: recoverable, max_steps: 2, expect: {at_most: 0.4},"
        " indifference: 0.1, alpha: 0.01, beta: 0.2}\n"
    )
    sc = parse_scenario(text, "FILE")
    assert [c.spec.name for c in sc.checks] == ["plan"]  # verify's entries only
    first, second, third = sc.estimates
    assert isinstance(first, EstimateEntry)
    assert (first.index, first.location.line, first.location.column) == (1, ENTRY_LINE, 5)
    q = first.question
    assert (q.event, q.threshold, q.direction, q.runs, q.seed) == ("task", 0.6, "at_least", None, 0)
    q = second.question
    assert (q.event, q.agent, q.runs, q.seed, q.method, q.confidence, q.threshold) == (
        "sync",
        "U",
        40,
        7,
        "wilson",
        0.9,
        None,
    )
    q = third.question
    assert (q.event, q.max_steps, q.threshold, q.direction) == ("recoverable", 2, 0.4, "at_most")
    assert (q.indifference, q.alpha, q.beta) == (0.1, 0.01, 0.2)
    assert third.index == 3 and third.location.line == ENTRY_LINE + 2


def test_a_scenario_without_estimate_entries_has_none() -> None:
    assert parse_scenario(BASE, "FILE").estimates == ()


BAD = [
    # (entries, [(line offset, column, field, message part)])
    (
        "  - {property: estimate, of: sync}\n",
        [(0, 5, "check[1]", "estimate of sync needs agent: NAME")],
    ),
    (
        "  - {property: estimate, agent: U}\n",
        [(0, 26, "check[1].agent", "estimate of task takes no agent")],
    ),
    (
        "  - {property: estimate, of: sync, agent: X}\n",
        [(0, 43, "check[1].agent", "unknown agent 'X'")],
    ),
    (
        "  - {property: estimate, max_steps: 2}\n",
        [(0, 26, "check[1].max_steps", "max_steps only applies to an estimate of recoverable")],
    ),
    (
        "  - {property: estimate, from: 1, assume: none, plans: every-optimal}\n",
        [
            (0, 26, "check[1].from", "from does not apply to property: estimate"),
            (0, 35, "check[1].assume", "assume does not apply to property: estimate"),
            (0, 49, "check[1].plans", "plans does not apply to property: estimate"),
        ],
    ),
    (
        "  - {property: estimate, expect: holds}\n",
        [(0, 34, "check[1].expect", "an estimate expects {at_least: p} or {at_most: p}")],
    ),
    (
        "  - {property: estimate, expect: {at_least: 0.5, at_most: 0.9}}\n",
        [(0, 34, "check[1].expect", "give at_least: p or at_most: p (one of them)")],
    ),
    (
        "  - {property: estimate, expect: {}}\n",
        [(0, 34, "check[1].expect", "give at_least: p or at_most: p (one of them)")],
    ),
    (
        "  - {property: estimate, expect: {at_least: 0.5}, width: 0.1}\n",
        [(0, 51, "check[1].width", "width and expect at_least exclude each other")],
    ),
    (
        "  - {property: estimate, expect: {at_most: 0.98}}\n",
        [(0, 34, "check[1].expect", "the indifference region 0.98 ± 0.05 must lie strictly")],
    ),
    (
        "  - {property: estimate, expect: {at_least: 0.5}, alpha: 0.7}\n",
        [(0, 34, "check[1].expect", "alpha must be in (0, 0.5], not 0.7")],
    ),
    (
        "  - {property: estimate, expect: {at_least: 1.5}}\n",
        [(0, 45, "check[1].expect.at_least", "")],
    ),
    (
        "  - {property: estimate, of: everything}\n",
        [(0, 30, "check[1].of", "")],
    ),
    (
        "  - {property: estimate, runs: 0, width: 1, confidence: 1, seed: -1}\n",
        [
            (0, 32, "check[1].runs", ""),
            (0, 42, "check[1].width", ""),
            (0, 57, "check[1].confidence", ""),
            (0, 66, "check[1].seed", ""),
        ],
    ),
    (
        "  - {property: sync, agent: U, of: task, runs: 5}\n",
        [
            (0, 32, "check[1].of", "of only applies to property: estimate"),
            (0, 42, "check[1].runs", "runs only applies to property: estimate"),
        ],
    ),
    (
        "  - {property: plan, expect: {at_least: 0.5}}\n",
        [(0, 30, "check[1].expect", "only applies to property: estimate")],
    ),
]


@pytest.mark.parametrize(("entries", "expected"), BAD)
def test_bad_estimate_entries_are_located(
    entries: str, expected: list[tuple[int, int, str, str]]
) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_with(entries), "FILE")
    got = [(p.line - ENTRY_LINE, p.column, p.field, p.message) for p in info.value.problems]
    assert len(got) == len(expected), got
    for (line, column, field, message), want in zip(got, expected, strict=True):
        assert (line, column, field) == want[:3], got
        assert want[3] in message, got


def test_an_estimate_entry_needs_a_random_model() -> None:
    without = BASE.replace(
        "  random:\n    uav: {probability: 0.3, steps: [1, 1], radius: 0, energy_loss: 20}\n",
        "  envelope: {agents: [U], steps: [1, 1]}\n",
    )
    assert "random:" not in without
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_with("  - {property: estimate}\n", without), "FILE")
    (problem,) = info.value.problems
    assert problem.field == "check[1].property"
    assert "needs a random disturbance model (disturbances.random:)" in problem.message


def test_the_json_schema_knows_the_entry_form() -> None:
    schema = scenario_json_schema()
    good = yaml.safe_load(
        _with("  - {property: estimate, of: sync, agent: U, expect: {at_most: 0.5}}\n")
    )
    jsonschema.validate(good, schema)
    for bad in (
        "  - {property: estimate, expect: {at_least: 2}}\n",
        "  - {property: estimate, expect: {above: 0.5}}\n",
        "  - {property: estimate, of: everything}\n",
        "  - {property: estimate, interval: exact}\n",
    ):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(yaml.safe_load(_with(bad)), schema)


def test_estimate_runs_the_entries_and_gates_on_their_expect(tmp_path: Path) -> None:
    path = tmp_path / "gated.yaml"
    path.write_text(
        _with(
            "  - {property: estimate, expect: {at_least: 0.5}}\n"
            "  - {property: estimate, runs: 30, seed: 4}\n"
        ),
        "utf-8",
    )
    done = _cli("estimate", str(path), "--jobs", "1", "--format", "json", "--no-cache")
    assert done.returncode == 0, done.stderr
    first, second = json.loads(done.stdout)["estimates"]
    assert first["check"] == {"index": 1, "line": ENTRY_LINE}
    assert first["status"] == "holds" and first["question"]["at_least"] == 0.5
    assert second["check"]["index"] == 2 and second["runs"] == 30
    assert second["question"]["seed"] == 4
    # --seed replaces every entry's seed; the same seed gives the same runs
    again = _cli("estimate", str(path), "--jobs", "1", "--format", "json", "--seed", "4")
    assert again.returncode == 0, again.stderr
    reseeded = json.loads(again.stdout)["estimates"]
    assert [e["question"]["seed"] for e in reseeded] == [4, 4]
    assert reseeded[1] == second
    text = _cli("estimate", str(path), "--jobs", "1", "--no-cache")
    assert f"(check[1], line {ENTRY_LINE})" in text.stdout
    assert f"(check[2], line {ENTRY_LINE + 1})" in text.stdout


def test_a_refuted_entry_fails_and_a_command_line_question_replaces_the_entries(
    tmp_path: Path,
) -> None:
    path = tmp_path / "refuted.yaml"
    path.write_text(_with("  - {property: estimate, expect: {at_least: 0.9}}\n"), "utf-8")
    refuted = _cli("estimate", str(path), "--jobs", "1", "--no-cache")
    assert refuted.returncode == 1, refuted.stdout + refuted.stderr
    assert "violated: SPRT decided P < 0.9" in refuted.stdout
    asked = _cli("estimate", str(path), "--jobs", "1", "--runs", "20", "--format", "json")
    assert asked.returncode == 0, asked.stderr
    (only,) = json.loads(asked.stdout)["estimates"]
    assert only["check"] is None and only["runs"] == 20


def test_verify_leaves_estimate_entries_to_estimate(tmp_path: Path) -> None:
    mixed = tmp_path / "mixed.yaml"
    mixed.write_text(_with("  - {property: estimate, expect: {at_least: 0.9}}\n"), "utf-8")
    done = _cli("verify", str(mixed), "--jobs", "1", "--no-cache")
    assert done.returncode == 0, done.stderr  # the plan check holds; the estimate is not run
    assert "1 property: estimate entry is left to `syncguard estimate`" in done.stderr
    only = tmp_path / "only.yaml"
    only.write_text(
        BASE.replace("  - {property: plan, expect: holds}\n", "  - {property: estimate}\n"),
        "utf-8",
    )
    refused = _cli("verify", str(only), "--jobs", "1", "--no-cache")
    assert refused.returncode == 2
    assert "only property: estimate ones (1), which `syncguard estimate` runs" in refused.stderr
    valid = _cli("validate", str(mixed))
    assert valid.returncode == 0, valid.stderr
    assert "1 check(s), 1 estimate(s))" in valid.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--of", "sync"], "--of sync needs --agent AGENT"),
        (["--agent", "U"], "--agent applies to --of sync, satisfaction or recoverable, not task"),
        (["--max-steps", "2"], "--max-steps applies to --of recoverable only"),
        (["--of", "sync", "--agent", "Z"], "--agent Z: no such agent in"),
        (["--at-least", "0.5", "--at-most", "0.6"], "--at-least and --at-most exclude each other"),
        (["--width", "0.1", "--at-least", "0.5"], "--width and a threshold"),
        (["--at-least", "1.2"], "--at-least: must be a number strictly between 0 and 1"),
        (["--at-least", "0.99"], "the indifference region 0.99 ± 0.05 must lie strictly"),
    ],
)
def test_command_line_misuse_is_bad_input(args: list[str], message: str) -> None:
    done = _cli("estimate", str(GUST), "--jobs", "1", *args)
    assert done.returncode == 2, done.stdout + done.stderr
    assert message in done.stderr and "Traceback" not in done.stderr
    assert done.stdout == ""


def test_a_scenario_without_a_random_model_is_bad_input() -> None:
    fig2 = Path(__file__).parents[1] / "case_studies" / "fig2_demo" / "scenario.yaml"
    done = _cli("estimate", str(fig2))
    assert done.returncode == 2
    assert "disturbances.random: estimate needs a random disturbance model" in done.stderr
