"""``verify --timeout S`` bounds every check from its hand-over to the worker: a check stuck
before it starts (the test-only sleep hook, like a stuck load or solver call) or in planning
τ^0 (a genuinely slow scenario) ends within ``S + GRACE_SECONDS`` plus the worker's start-up,
with verdict ``unknown`` and exit 3 (docs/verify.md, "Budgets")."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support.terminal import SLOW
from syncguard.scenario import CheckEntry, load_scenario
from syncguard.verifier import PropertySpec, Verdict
from syncguard.verifier.isolate import GRACE_SECONDS, TEST_SLEEP_ENV, IsolatedChecker, Task

E1 = Path(__file__).parent / "data" / "examples" / "e1_line_depot.yaml"
BUDGET = 2.0
SLACK = 1.5
"""Noise allowed on top of the bound: two worker start-ups (and CLI runs) differ a little."""


def _verify(cwd: Path, *args: str, sleep: str | None = None) -> tuple[float, int, str]:
    env = dict(os.environ)
    env.pop(TEST_SLEEP_ENV, None)
    if sleep is not None:
        env[TEST_SLEEP_ENV] = sleep
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", "verify", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    return time.monotonic() - start, done.returncode, done.stdout + done.stderr


@pytest.fixture(scope="module")
def baseline(tmp_path_factory: pytest.TempPathFactory) -> float:
    """Wall time of a quick ``verify`` (CLI start, loading, one worker start-up, a check of a
    fraction of a second): what a budgeted run may take on top of ``S + grace``."""
    here = tmp_path_factory.mktemp("baseline")
    seconds, code, out = _verify(here, str(E1), "--property", "plan", "--timeout", "60")
    assert code == 0, out
    return seconds


def test_a_check_stuck_before_it_starts_ends_within_the_budget(
    tmp_path: Path, baseline: float
) -> None:
    seconds, code, out = _verify(
        tmp_path, str(E1), "--property", "plan", "--timeout", f"{BUDGET:g}", sleep="60"
    )
    assert code == 3, out
    assert "unknown" in out and f"budget of {BUDGET:g} s exhausted" in out
    assert seconds >= BUDGET
    assert seconds <= baseline + BUDGET + GRACE_SECONDS + SLACK, (seconds, baseline)


def test_a_check_stuck_in_planning_tau0_ends_within_the_budget(
    tmp_path: Path, baseline: float
) -> None:
    slow = tmp_path / "slow.yaml"
    slow.write_text(SLOW, "utf-8")
    seconds, code, out = _verify(tmp_path, str(slow), "--timeout", f"{BUDGET:g}")
    assert code == 3, out
    assert re.search(r"slow\.yaml\s+plan\s+unknown", out), out  # τ^0 was not found in time
    assert f"budget of {BUDGET:g} s exhausted" in out
    assert seconds <= baseline + BUDGET + GRACE_SECONDS + SLACK, (seconds, baseline)


def test_budget_is_counted_from_the_hand_over_not_from_the_start_of_the_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """In the worker, time spent before the check itself (here the sleep hook; in real runs,
    loading) is taken from the budget: a worker that wakes up after its budget answers
    ``unknown`` by itself, before the hard stop, and so is not killed (it is reused)."""
    monkeypatch.setenv(TEST_SLEEP_ENV, "1.05")
    scenario = load_scenario(str(E1))
    task = Task(scenario.path, scenario.sha256, CheckEntry(PropertySpec(name="plan")), 1.0)
    with IsolatedChecker() as checker:
        first = checker.run(scenario, task)
        assert isinstance(first, Verdict), first
        assert first.status == "unknown" and first.reason == "budget of 1 s exhausted"
        assert checker._proc is not None and checker._proc.is_alive()  # answered, not killed
        pid = checker._proc.pid
        again = checker.run(scenario, task)
        assert isinstance(again, Verdict) and again.status == "unknown"
        assert checker._proc is not None and checker._proc.pid == pid  # the same worker


def test_the_budget_does_not_include_the_worker_start_up(monkeypatch: pytest.MonkeyPatch) -> None:
    """A fresh worker's start-up (importing z3) is outside the budget: even a budget far
    shorter than a start-up gives the check its time after the hand-over."""
    monkeypatch.delenv(TEST_SLEEP_ENV, raising=False)
    scenario = load_scenario(str(E1))
    task = Task(scenario.path, scenario.sha256, CheckEntry(PropertySpec(name="plan")), 0.3)
    with IsolatedChecker() as checker:
        verdict = checker.run(scenario, task)
    assert isinstance(verdict, Verdict) and verdict.status == "holds", verdict
