"""``syncguard verify``: exit codes, traces written, report formats, determinism, the hard
budget and Ctrl-C (the last ones with a real ``python -m syncguard`` subprocess)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest
from lxml import etree

from support.terminal import run_with_tty_stderr
from syncguard.cli.main import run
from syncguard.verifier import trace_schema
from syncguard.verifier.isolate import TEST_SLEEP_ENV

ROOT = Path(__file__).parents[1]
DATA = Path(__file__).parent / "data"
EXAMPLES = DATA / "examples"
E1 = EXAMPLES / "e1_line_depot.yaml"
E2 = EXAMPLES / "e2_rendezvous_alg1.yaml"
E3 = EXAMPLES / "e3_no_energy.yaml"
DESIGN = EXAMPLES / "design_fig2_demo.yaml"
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
BAD = DATA / "malformed"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)


def test_all_expectations_met_exit_0_and_traces_per_violation(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, out, err = cli(capsys, "verify", str(E1), str(E2), str(E3), "--out-dir", "traces")
    assert code == 0, out + err
    names = sorted(p.name for p in (tmp_path / "traces").iterdir())
    assert names == [
        "e1_line_depot.2.sync.trace.json",
        "e1_line_depot.4.satisfaction.trace.json",
        "e1_line_depot.6.theorem2.trace.json",
        "e1_line_depot.7.recoverability.trace.json",
        "e1_line_depot.8.recoverability.trace.json",
        "e2_rendezvous_alg1.3.sync.trace.json",
        "e3_no_energy.0.plan.trace.json",
    ]
    validator = jsonschema.Draft202012Validator(trace_schema())
    for p in (tmp_path / "traces").iterdir():
        validator.validate(json.loads(p.read_text("utf-8")))
    assert not list((tmp_path / "traces").glob(".*"))  # no temporary files left behind
    # the table: one row per file × check, with the match mark and a time
    rows = [
        line
        for line in out.splitlines()
        if line.startswith(str(EXAMPLES)) and line.split()[0].endswith(".yaml")
    ]
    assert len(rows) == 9 + 4 + 1
    assert all("✓" in row and row.rstrip().endswith(" s") for row in rows)
    assert out.splitlines()[0].split() == ["file", "property", "verdict", "expect", "match", "time"]
    assert "sync agent=U" in out and "recoverability max_steps=2" in out
    assert f"{E1}:24:5: sync agent=U: violated: U is not in sync at k* = 4" in out
    assert "  trace: traces/e1_line_depot.2.sync.trace.json" in out
    assert "14 check(s) in 3 file(s): 7 holds, 7 violated; 14 of 14 as expected; 7 trace(s)" in out
    assert err == ""  # no progress display when stderr is not a terminal


def test_a_verdict_that_differs_from_its_expect_exits_1(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = cli(capsys, "verify", str(DESIGN))
    assert code == 1
    assert "theorem2: vacuous (expected holds)" in out
    assert "✗" in out
    assert (Path("syncguard-traces") / "design_fig2_demo.3.recoverability.trace.json").exists()


@pytest.mark.parametrize(
    ("args", "code", "status"),
    [
        (["--property", "plan"], 0, "holds"),
        (["--property", "theorem1"], 0, "holds"),
        (["--property", "sync", "--agent", "U"], 1, "violated"),
        (["--property", "satisfaction", "--agent", "U"], 0, "holds"),
        (["--property", "recoverability"], 1, "violated"),
    ],
)
def test_property_option_without_expect(
    capsys: pytest.CaptureFixture[str], args: list[str], code: int, status: str
) -> None:
    got, out, err = cli(capsys, "verify", str(E1), *args, "--format", "json")
    assert got == code, err
    data = json.loads(out)
    assert len(data) == 1 and data[0]["status"] == status and data[0]["expect"] is None
    if args[1] == "recoverability":
        assert data[0]["property"] == "recoverability until_sync"
    if status == "violated":
        assert data[0]["trace"] == f"syncguard-traces/e1_line_depot.0.{args[1]}.trace.json"
        assert Path(data[0]["trace"]).exists()
    else:
        assert data[0]["trace"] is None


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--property", "sync"], "--property sync needs --agent AGENT"),
        (["--property", "liveness"], "--property: unknown property 'liveness'"),
        (["--agent", "U"], "--agent only applies with --property"),
        (["--property", "plan", "--agent", "U"], "--property plan takes no --agent"),
        (["--timeout", "0"], "--timeout: must be a positive number"),
        (["--property", "sync", "--agent", "X"], "--agent: unknown agent 'X' (agents: U)"),
        (["--format", "xml"], "xml"),
    ],
)
def test_usage_errors_exit_2(
    capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    code, _, err = cli(capsys, "verify", str(E1), *args)
    assert code == 2
    assert message in err
    assert not Path("syncguard-traces").exists()


def test_a_bad_scenario_is_located_and_the_others_still_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(E3.read_text("utf-8").replace("horizon: 6", "horizon: -6"), "utf-8")
    code, out, err = cli(capsys, "verify", str(bad), str(E3))
    assert code == 2
    assert f"{bad}:4:10: horizon:" in err
    assert [str(bad), "(scenario)", "invalid", "✗"] in [line.split() for line in out.splitlines()]
    assert "plan violated violated" in " ".join(out.split())  # E3 was still checked
    code, out, err = cli(capsys, "verify", str(bad), "--format", "junit")
    assert code == 2
    assert "<error" in out and "horizon" in out


def test_a_file_without_checks_is_bad_input(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    bare = tmp_path / "bare.yaml"
    text = E3.read_text("utf-8")
    bare.write_text(text[: text.index("check:")], "utf-8")
    code, _, err = cli(capsys, "verify", str(bare))
    assert code == 2
    assert f"{bare}: check: no check: entries to verify" in err
    code, _, _ = cli(capsys, "verify", str(bare), "--property", "plan")
    assert code == 1  # τ^0 does not exist: violated


def test_missing_file(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, "verify", "nope.yaml")
    assert code == 2 and "nope.yaml: no such file" in err


def test_junit_output_validates(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "verify", str(E1), str(DESIGN), "--format", "junit")
    assert code == 1
    schema = etree.XMLSchema(etree.parse(str(DATA / "junit-10.xsd")))
    doc = etree.fromstring(out.encode("utf-8"))
    assert schema.validate(doc), schema.error_log
    suites = doc.findall("testsuite")
    assert [s.get("name") for s in suites] == [str(E1), str(DESIGN)]
    assert suites[0].get("tests") == "9" and suites[0].get("failures") == "0"
    assert suites[1].get("failures") == "2"
    assert {c.get("classname") for c in suites[0].findall("testcase")} == {"example-line-depot"}


def test_sarif_output_validates_and_points_at_the_check_entry(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = cli(capsys, "verify", str(E1), str(DESIGN), "--format", "sarif")
    assert code == 1
    sarif = json.loads(out)
    schema = json.loads((DATA / "sarif-2.1.0-subset.schema.json").read_text("utf-8"))
    jsonschema.Draft202012Validator(schema).validate(sarif)
    results = sarif["runs"][0]["results"]
    # E1's violations are all expected: only DESIGN's two mismatches are results
    assert [r["ruleId"] for r in results] == ["theorem2", "recoverability"]
    region = results[1]["locations"][0]["physicalLocation"]["region"]
    assert region == {"startLine": 31, "startColumn": 5}
    assert results[1]["message"]["text"].startswith(
        "recoverability until_sync: expected holds, got violated"
    )


def test_case_study_fig2(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "verify", str(FIG2))
    assert code == 0
    # the case study's findings (case_studies/README.md): 11 checks, all as expected
    assert "11 check(s) in 1 file(s): 5 holds, 4 violated, 2 vacuous; 11 of 11 as expected" in out


# -- subprocesses: determinism, the hard budget, Ctrl-C, internal errors ------------------------


def _env(**extra: str) -> dict[str, str]:
    env = dict(os.environ)
    env.pop(TEST_SLEEP_ENV, None)
    env.update(extra)
    return env


def _syncguard(*args: str, cwd: Path, **env: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(
        [sys.executable, "-m", "syncguard", *args],
        cwd=cwd,
        env=_env(**env),
        capture_output=True,
        timeout=120,
        check=False,
    )


def test_json_is_byte_identical_across_runs_and_hash_seeds(tmp_path: Path) -> None:
    outputs = []
    for seed in ("1", "2"):
        here = tmp_path / f"run{seed}"
        here.mkdir()
        done = _syncguard(
            "verify",
            str(E1),
            str(E2),
            str(DESIGN),
            "--format",
            "json",
            cwd=here,
            PYTHONHASHSEED=seed,
        )
        assert done.returncode == 1, done.stderr
        traces = {p.name: p.read_bytes() for p in sorted((here / "syncguard-traces").iterdir())}
        outputs.append((done.stdout, traces))
    assert outputs[0][0] == outputs[1][0]
    assert outputs[0][1] == outputs[1][1]
    assert len(json.loads(outputs[0][0])) == 9 + 4 + 4


def test_timeout_is_a_hard_stop_and_gives_unknown_exit_3(tmp_path: Path) -> None:
    start = time.monotonic()
    done = _syncguard(
        "verify",
        str(E1),
        "--property",
        "plan",
        "--timeout",
        "1",
        cwd=tmp_path,
        **{TEST_SLEEP_ENV: "60"},
    )
    elapsed = time.monotonic() - start
    assert done.returncode == 3, done.stderr
    out = done.stdout.decode("utf-8")
    assert "unknown" in out and "budget of 1 s exhausted" in out
    assert elapsed < 20  # the 60 s sleep was cut short


def test_timeout_in_ci_mode_is_a_mismatch(tmp_path: Path) -> None:
    done = _syncguard(
        "verify",
        str(E3),
        "--timeout",
        "0.5",
        "--format",
        "json",
        cwd=tmp_path,
        **{TEST_SLEEP_ENV: "30"},
    )
    assert done.returncode == 1  # expected violated, got unknown
    data = json.loads(done.stdout)
    assert data[0]["status"] == "unknown" and data[0]["reason"] == "budget of 0.5 s exhausted"


def _wait_started(proc: subprocess.Popen[bytes], seconds: float) -> None:
    time.sleep(seconds)
    assert proc.poll() is None, proc.communicate()


@pytest.mark.parametrize("to_group", [False, True], ids=["parent", "process-group"])
def test_ctrl_c_exits_130_within_2_s(tmp_path: Path, to_group: bool) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", "verify", str(E1)],
        cwd=tmp_path,
        env=_env(**{TEST_SLEEP_ENV: "60"}),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        _wait_started(proc, 3.0)  # imports done, the worker sleeping in the first check
        sent = time.monotonic()
        if to_group:  # what a terminal does: every process of the foreground group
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
    assert b"interrupted" in err
    assert b"holds" not in out and b"unknown" not in out  # never reported as a verdict
    # the worker is gone too: nothing of the process group is left running (a dead child
    # that PID 1 has not reaped yet is a zombie, not a survivor)
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline:
        if not _running_in_group(proc.pid):
            break
        time.sleep(0.05)
    else:
        pytest.fail("a process of the verify run survived Ctrl-C")


def _running_in_group(pgid: int) -> list[int]:
    """Processes of group ``pgid`` that are not zombies (Linux /proc; others: killpg)."""
    proc_dir = Path("/proc")
    if not proc_dir.is_dir():
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return []
        return [pgid]
    alive = []
    for entry in proc_dir.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()  # after "pid (comm) "
        state, group = fields[0], int(fields[2])
        if group == pgid and state != "Z":
            alive.append(int(entry.name))
    return alive


def test_an_exception_in_the_check_is_an_internal_error_exit_4(tmp_path: Path) -> None:
    # the test-only hook with a bad value makes the worker raise: a bug, not a verdict
    done = _syncguard("verify", str(E3), cwd=tmp_path, **{TEST_SLEEP_ENV: "not-a-number"})
    assert done.returncode == 4
    err = done.stderr.decode("utf-8")
    assert "internal error" in err and "please report it" in err
    assert "error" in done.stdout.decode("utf-8")


def test_progress_is_shown_on_a_terminal(tmp_path: Path) -> None:
    env = _env(**{TEST_SLEEP_ENV: "1.5", "TERM": "xterm", "COLUMNS": "120"})
    code, shown, out = run_with_tty_stderr(["verify", str(E3), "--format", "json"], tmp_path, env)
    assert code == 0
    assert f"{E3}: plan" in shown and "0/1" in shown
    assert json.loads(out)[0]["status"] == "violated"  # stdout stays clean JSON
