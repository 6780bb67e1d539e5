"""``verify --jobs N``: checks run in N worker processes at once, the output does not depend on
N, each check keeps its own hard budget, a dead worker costs only its check, and Ctrl-C kills
every worker (docs/verify.md, "Several checks at once")."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from support.terminal import SLOW, run_with_tty_stderr
from syncguard.cli.main import run
from syncguard.scenario import CheckEntry, load_scenario
from syncguard.verifier import PropertySpec, Verdict
from syncguard.verifier.isolate import (
    GRACE_SECONDS,
    TEST_SLEEP_ENV,
    CheckFailure,
    CheckPool,
    Task,
    available_cpus,
)
from test_cli_verify import _running_in_group

ROOT = Path(__file__).parents[1]
EXAMPLES = Path(__file__).parent / "data" / "examples"
E1 = EXAMPLES / "e1_line_depot.yaml"
E3 = EXAMPLES / "e3_no_energy.yaml"
FILES = [
    str(E1),
    str(EXAMPLES / "e2_rendezvous_alg1.yaml"),
    str(EXAMPLES / "design_fig2_demo.yaml"),
    str(E3),
    str(ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"),
]
"""Quick files (29 checks, a few seconds in all) with every verdict and several traces."""

DURATION = re.compile(r"\b\d+\.\d+ s\b")
JUNIT_TIME = re.compile(r'time="[0-9.]+"')


@pytest.fixture(autouse=True)
def _no_hook(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(TEST_SLEEP_ENV, raising=False)
    monkeypatch.delenv("SYNCGUARD_JOBS", raising=False)


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _traces(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


# -- the output does not depend on --jobs --------------------------------------------------------


def _verify_in(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    here: Path,
    *args: str,
) -> tuple[str, dict[str, bytes]]:
    """``verify ARGS`` run in ``here`` (the same relative --out-dir each time, since reports
    name the traces): its report, durations as ``N s``, and its traces."""
    here.mkdir()
    monkeypatch.chdir(here)
    code, out, err = cli(capsys, "verify", *args)
    assert code in (0, 1), err
    traces = here / "syncguard-traces"
    written = _traces(traces) if traces.is_dir() else {}
    return JUNIT_TIME.sub('time="T"', DURATION.sub("N s", out)), written


@pytest.mark.parametrize("fmt", ["json", "text"])
def test_reports_and_traces_are_byte_identical_whatever_the_jobs(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    fmt: str,
) -> None:
    """The JSON report has no times and is compared as it is; text with durations as ``N s``."""
    outputs = [
        _verify_in(capsys, monkeypatch, tmp_path / jobs, *FILES, "--format", fmt, "--jobs", jobs)
        for jobs in ("1", "2", "4")
    ]
    assert len(outputs[0][1]) >= 10  # traces
    assert outputs[0] == outputs[1] == outputs[2]
    if fmt == "text":
        assert "29 check(s) in 5 file(s)" in outputs[0][0]
    else:
        assert DURATION.search(outputs[0][0]) is None  # nothing was normalised


@pytest.mark.parametrize("fmt", ["junit", "sarif"])
def test_junit_and_sarif_are_identical_whatever_the_jobs(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    fmt: str,
) -> None:
    """JUnit up to its ``time`` attributes; SARIF has no times."""
    files = [str(E1), str(E3)]
    one, two = (
        _verify_in(capsys, monkeypatch, tmp_path / jobs, *files, "--format", fmt, "--jobs", jobs)
        for jobs in ("1", "2")
    )
    assert one == two


def test_the_env_var_sets_the_jobs(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SYNCGUARD_JOBS", "2")
    code, _, err = cli(capsys, "verify", str(E3), "--format", "json")
    assert code == 0, err
    monkeypatch.setenv("SYNCGUARD_JOBS", "0")
    code, _, err = cli(capsys, "verify", str(E3))
    assert code == 2 and "--jobs (SYNCGUARD_JOBS): must be at least 1, not 0" in err


@pytest.mark.parametrize("value", ["0", "-3"])
def test_jobs_below_1_is_a_usage_error(capsys: pytest.CaptureFixture[str], value: str) -> None:
    code, out, err = cli(capsys, "verify", str(E3), "--jobs", value)
    assert code == 2
    assert out == "" and f"must be at least 1, not {value}" in err


def test_jobs_not_a_number_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "verify", str(E3), "--jobs", "two")
    assert code == 2 and out == "" and "--jobs" in err


def test_the_default_is_the_cpus_available() -> None:
    assert 1 <= available_cpus() <= (os.cpu_count() or 1)


# -- budgets and dead workers: only the check concerned -----------------------------------------


def _task(prop: str, budget: float | None = None) -> tuple[object, Task]:
    scenario = load_scenario(str(E1))
    entry = CheckEntry(PropertySpec(name=prop))  # type: ignore[arg-type]
    return scenario, Task(scenario.path, scenario.sha256, entry, budget)


def test_a_budget_overrun_kills_only_its_check(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every check sleeps 1 s (the hook); the first has a budget of 0.3 s, so its worker is
    killed at 0.8 s, and a new worker takes the next check; the others have no budget."""
    monkeypatch.setenv(TEST_SLEEP_ENV, "1")
    work = [_task("plan", 0.3), _task("plan"), _task("theorem1"), _task("plan")]
    started = time.monotonic()
    with CheckPool(2) as pool:
        done = pool.run_all(work)  # type: ignore[arg-type]
    elapsed = time.monotonic() - started
    assert [d.index for d in done] == [0, 1, 2, 3]
    first = done[0].outcome
    assert isinstance(first, Verdict) and first.status == "unknown"
    assert first.reason == "budget of 0.3 s exhausted"
    assert done[0].seconds < 0.3 + GRACE_SECONDS + 5  # killed, not slept out (plus a start-up)
    assert [d.outcome.status for d in done[1:]] == ["holds", "holds", "holds"]  # type: ignore[union-attr]
    assert elapsed < 30


def test_a_worker_that_dies_fails_only_its_check(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(TEST_SLEEP_ENV, "2")
    work = [_task("plan"), _task("plan"), _task("plan")]
    with CheckPool(2) as pool:

        def kill_first() -> None:
            # once check 0 has been handed to its worker (which then sleeps 2 s in it)
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                held = [w for w in list(pool._workers) if w.job == 0 and w.ready]
                if held and held[0].proc.pid is not None:
                    time.sleep(0.3)
                    os.kill(held[0].proc.pid, signal.SIGKILL)
                    return
                time.sleep(0.05)

        def on_start(index: int) -> None:
            if index == 0:  # while the check sleeps in its worker
                threading.Thread(target=kill_first, daemon=True).start()

        done = pool.run_all(work, on_start=on_start)  # type: ignore[arg-type]
    first = done[0].outcome
    assert isinstance(first, CheckFailure), first
    assert first.message == "the checking process died (exit code -9)"
    assert all(isinstance(d.outcome, Verdict) and d.outcome.status == "holds" for d in done[1:])


def test_a_slow_check_is_stopped_by_its_budget_while_the_others_finish(tmp_path: Path) -> None:
    """A genuinely slow τ^0 (minutes) and quick checks, two workers: the slow one is unknown
    at its budget, the others have their verdicts, the same as with one worker."""
    slow = tmp_path / "slow.yaml"
    slow.write_text(SLOW, "utf-8")
    outputs = []
    for jobs in ("1", "2"):
        budget = ["--timeout", "2", "--format", "json", "--jobs", jobs]
        here = tmp_path / f"run{jobs}"
        here.mkdir()
        started = time.monotonic()
        done = subprocess.run(
            [sys.executable, "-m", "syncguard", "verify", str(slow), str(E1), str(E3), *budget],
            cwd=here,
            env={k: v for k, v in os.environ.items() if k != TEST_SLEEP_ENV},
            capture_output=True,
            timeout=120,
            check=False,
        )
        elapsed = time.monotonic() - started
        assert done.returncode == 3, done.stderr  # every expect met; the slow one unknown
        outputs.append(done.stdout)
        assert elapsed < 60
    assert outputs[0] == outputs[1]
    text = outputs[0].decode("utf-8")
    assert text.count('"status": "unknown"') == 1 and "budget of 2 s exhausted" in text


# -- Ctrl-C ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("to_group", [False, True], ids=["parent", "process-group"])
def test_ctrl_c_with_several_workers_exits_130_and_leaves_nothing(
    tmp_path: Path, to_group: bool
) -> None:
    env = {k: v for k, v in os.environ.items() if k != TEST_SLEEP_ENV}
    env[TEST_SLEEP_ENV] = "60"
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", "verify", *FILES, "--jobs", "3"],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        # the parent and its three workers, each asleep in a check
        deadline = time.monotonic() + 30
        while len(_running_in_group(proc.pid)) < 4 and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(2.0)  # past the workers' imports (they ignore SIGINT once started)
        assert proc.poll() is None, proc.communicate()
        sent = time.monotonic()
        if to_group:  # what a terminal does
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
        elapsed = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert elapsed < 2.0
    assert err.strip().endswith(b"interrupted") and b"Traceback" not in err
    assert out == b""  # nothing reported as a verdict
    deadline = time.monotonic() + 2
    while _running_in_group(proc.pid):
        if time.monotonic() > deadline:
            pytest.fail("a worker of the verify run survived Ctrl-C")
        time.sleep(0.05)


# -- progress ------------------------------------------------------------------------------------


def test_progress_names_the_checks_in_flight(tmp_path: Path) -> None:
    """On a terminal, with two workers: the finished count and both checks in flight (the
    file named once), on stderr only."""
    env = {k: v for k, v in os.environ.items() if k != TEST_SLEEP_ENV}
    env.update({TEST_SLEEP_ENV: "1", "TERM": "xterm", "COLUMNS": "200"})
    args = ["verify", str(E1), "--format", "json", "--jobs", "2"]
    code, shown, out = run_with_tty_stderr(args, tmp_path, env)
    assert code == 0
    assert f"{E1}: plan; theorem1" in shown and "0/9" in shown
    assert len(json.loads(out)) == 9  # stdout stays clean JSON
