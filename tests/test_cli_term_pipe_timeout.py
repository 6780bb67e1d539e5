"""SIGTERM, a closed standard output and bad budgets, for every command.

* **SIGTERM** (what a CI timeout sends) stops ``verify``, ``sweep``, ``plan`` and ``simulate``
  as Ctrl-C does: every worker killed, no process of the run left (not the ``multiprocessing``
  resource tracker either), no output file, no traceback; exit 143 with ``terminated``. It was
  exit -15 with the workers and the resource tracker running on, and tracebacks of workers that
  could no longer send their answers. A parent killed with SIGKILL leaves no worker behind
  either (they die with it).
* **A closed standard output** (``syncguard ... | head -1``) stops quietly with exit 141, nothing
  on standard error (it was exit 1, or "Exception ignored ... BrokenPipeError").
* **Budgets**: ``--timeout`` takes a positive number of seconds up to 1000000 for every command
  (``nan``, ``inf`` and ``1e309`` were an internal error, 0 and -1 were taken by ``plan``), as
  every numeric option takes its range, with one line and exit 2; and ``plan --timeout T``
  bounds the whole planning, building the terms included (it bounded only each z3 query).

The signal tests run the real command in its own session and look at its process group in
``/proc`` (as ``tests/test_cli_signals.py`` does); standard output is a pipe of one page, so the
output of the pipe tests is always more than it holds.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from support.procs import alive as _alive
from support.procs import cpu_seconds as _cpu
from support.procs import group as _group
from support.terminal import SLOW
from syncguard.cli.common import seconds_option, whole_option
from syncguard.cli.main import run

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/stat").exists(), reason="reads CPU times and processes from /proc"
)

ROOT = Path(__file__).parents[1]
ROAD = ROOT / "case_studies" / "uav_ugv_road" / "scenario.yaml"
ROAD_TRACE = ROOT / "case_studies" / "uav_ugv_road" / "traces" / "scenario_deep.0.sync.trace.json"
E1 = Path(__file__).parent / "data" / "examples" / "e1_line_depot.yaml"
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
ENVELOPE = """\
disturbances:
  envelope: {agents: [A], steps: [1, 10], radius: 1, energy_loss: 0, max_events: 1}
"""
F_SETPIPE_SZ = 1031  # Linux


def _children(pgid: int) -> list[int]:
    """The processes of the group but its leader: workers, the resource tracker, a child."""
    return [pid for pid in _group(pgid) if pid != pgid]


def _env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SYNCGUARD_")}
    env.pop("PYTHONUNBUFFERED", None)  # the usual buffered standard output
    env["SYNCGUARD_NO_CACHE"] = "1"
    return env


def _gone(pgid: int, seconds: float = 5.0) -> list[int]:
    deadline = time.monotonic() + seconds
    while (left := _group(pgid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    return left


def _signalled(
    args: list[str],
    cwd: Path,
    busy: Callable[[int], bool],
    sig: signal.Signals = signal.SIGTERM,
    *,
    to_group: bool = False,
) -> tuple[int, str, str, float]:
    """Run ``syncguard ARGS``; once ``busy(pid)``, send ``sig`` (to the parent, or to the
    whole group) and wait. The exit code, standard output and error, and the seconds from the
    signal to the exit; fails if a process of the run is still there 5 s later."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", *args],
        cwd=cwd,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not busy(proc.pid):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the command never got to work"
            time.sleep(0.05)
        sent = time.monotonic()
        if to_group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        out, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    left = _gone(proc.pid)
    if left:
        for pid in left:
            os.kill(pid, signal.SIGKILL)
    assert not left, f"processes of the run survived: {left}"
    return proc.returncode, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), elapsed


def _workers_busy(count: int, cpu: float) -> Callable[[int], bool]:
    """``busy``: ``count`` worker processes (spawned: ``spawn_main``) ran ``cpu`` seconds."""

    def busy(pid: int) -> bool:
        workers = []
        for child in _children(pid):
            try:
                if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                    workers.append(child)
            except OSError:
                pass
        return len(workers) >= count and all(_cpu(w) >= cpu for w in workers)

    return busy


def _child_busy(cpu: float) -> Callable[[int], bool]:
    """``busy``: a child process of the run (``plan --timeout``'s) ran ``cpu`` seconds."""
    return lambda pid: any(_cpu(c) >= cpu for c in _children(pid))


def _solving(cpu: float) -> Callable[[int], bool]:
    return lambda pid: _cpu(pid) >= cpu


def _assert_terminated(code: int, out: str, err: str, elapsed: float) -> None:
    assert code == 143, err
    assert "Traceback" not in err and "Error" not in err, err
    assert err.strip().splitlines()[-1] == "terminated", err
    assert out == ""
    assert elapsed < 10.0


@pytest.fixture
def slow(tmp_path: Path) -> Path:
    path = tmp_path / "slow.yaml"
    path.write_text(SLOW + ENVELOPE, "utf-8")
    return path


# -- SIGTERM ------------------------------------------------------------------------------------


@pytest.mark.parametrize("to_group", [False, True], ids=["parent", "group"])
def test_sigterm_during_verify_kills_every_worker_and_exits_143(
    tmp_path: Path, to_group: bool
) -> None:
    """The finding: exit -15, the two workers and the resource tracker left running, and the
    workers' tracebacks ("BrokenPipeError") when they finished their checks."""
    args = ["verify", str(ROAD), "--no-cache", "--jobs", "2", "--out-dir", "D"]
    result = _signalled(args, tmp_path, _workers_busy(2, 0.3), to_group=to_group)
    _assert_terminated(*result)
    assert result[3] < 3.0  # the parent waits in select: it stops at once
    traces = tmp_path / "D"
    for path in traces.iterdir() if traces.exists() else []:  # finished checks' traces only
        assert path.name.endswith(".trace.json") and json.loads(path.read_text("utf-8"))


def test_sigterm_during_a_sweep_with_workers(tmp_path: Path, slow: Path) -> None:
    args = ["sweep", slow.name, "--levels", "0,0.5", "--seeds", "2", "--jobs", "2"]
    result = _signalled([*args, "--csv", "s.csv"], tmp_path, _workers_busy(2, 0.5))
    _assert_terminated(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


def test_sigterm_during_simulate_in_the_solver(tmp_path: Path, slow: Path) -> None:
    """One process, the solver at work: the SIGTERM is seen at once, and no run record is
    written."""
    args = ["simulate", slow.name, "--out", "run.json"]
    result = _signalled(args, tmp_path, _solving(2.5), to_group=True)
    _assert_terminated(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


def test_sigterm_during_plan_with_a_budget_kills_its_child(tmp_path: Path, slow: Path) -> None:
    result = _signalled(["plan", slow.name, "--timeout", "300"], tmp_path, _child_busy(0.5))
    _assert_terminated(*result)
    assert result[3] < 3.0


NUDGE = """\
import sys
from syncguard.encodings import Z3Session
from syncguard.verifier.processes import sigterm_as_interrupt, terminated

n = 11  # n + 1 pigeons in n holes: unsatisfiable, and far beyond z3 in a test's time
text = [f"(declare-const p{i}_{j} Bool)" for i in range(n + 1) for j in range(n)]
text += ["(assert (or " + " ".join(f"p{i}_{j}" for j in range(n)) + "))" for i in range(n + 1)]
text += [
    f"(assert (or (not p{i}_{j}) (not p{k}_{j})))"
    for j in range(n) for i in range(n + 1) for k in range(i + 1, n + 1)
]
session = Z3Session("\\n".join(text))
try:
    with sigterm_as_interrupt():
        print("solving", flush=True)
        session.check()
except KeyboardInterrupt as exc:
    print(type(exc).__name__, terminated(), flush=True)
"""


def test_sigterm_stops_a_z3_check_at_once(tmp_path: Path) -> None:
    """The main thread in one long z3 call never runs Python's SIGTERM handler: the watcher
    thread nudges z3 with SIGINT, and ``Terminated`` is raised as the call returns."""
    script = tmp_path / "nudge.py"
    script.write_text(NUDGE, "utf-8")
    proc = subprocess.Popen(
        [sys.executable, str(script)], env=_env(), stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline() == "solving\n"
        deadline = time.monotonic() + 60
        while _cpu(proc.pid) < 0.5:
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        sent = time.monotonic()
        out, _ = proc.communicate(timeout=30)
        elapsed = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert out == "Terminated True\n"
    assert proc.returncode == 0 and elapsed < 3.0


# -- SIGKILL of the parent ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "busy"),
    [
        (
            ["verify", str(ROAD), "--no-cache", "--jobs", "2", "--out-dir", "D"],
            _workers_busy(2, 0.3),
        ),
        (["plan", "slow.yaml", "--timeout", "300"], _child_busy(0.5)),
    ],
    ids=["verify-workers", "plan-child"],
)
def test_workers_die_with_a_parent_killed_by_sigkill(
    tmp_path: Path, slow: Path, args: list[str], busy: Callable[[int], bool]
) -> None:
    """The parent cannot kill anything when it is killed with SIGKILL: its workers (and then the
    resource tracker) must end by themselves (``_signalled`` waits 5 s for the whole group)."""
    code, _, err, _ = _signalled(args, tmp_path, busy, signal.SIGKILL)
    assert code == -signal.SIGKILL and err == ""


ORPHAN = """\
import os, subprocess, sys, time
code = (
    "import sys, time\\n"
    "from syncguard.verifier.processes import worker_started\\n"
    "worker_started(int(sys.argv[1]), pdeathsig=False)\\n"
    "print('ready', flush=True)\\n"
    "time.sleep(60)\\n"
)
child = subprocess.Popen([sys.executable, "-c", code, str(os.getpid())], stdout=subprocess.PIPE)
assert child.stdout.readline() == b"ready\\n"
print(child.pid, flush=True)
time.sleep(60)
"""


def test_a_worker_without_the_death_signal_exits_when_orphaned(tmp_path: Path) -> None:
    """Where ``PR_SET_PDEATHSIG`` is not used (not Linux, or a pool started from another
    thread), the worker's own thread sees its parent process go and exits."""
    script = tmp_path / "orphan.py"
    script.write_text(ORPHAN, "utf-8")
    parent = subprocess.Popen(
        [sys.executable, str(script)], env=_env(), stdout=subprocess.PIPE, text=True
    )
    try:
        assert parent.stdout is not None
        worker = int(parent.stdout.readline())
        assert _alive(worker)
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + 3
        while _alive(worker) and time.monotonic() < deadline:
            time.sleep(0.05)
        alive = _alive(worker)
        if alive:
            os.kill(worker, signal.SIGKILL)
        assert not alive, "the orphaned worker went on"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


# -- a closed standard output -------------------------------------------------------------------


def _one_line_then_closed(args: list[str], cwd: Path) -> tuple[int, bytes, str]:
    """Run ``syncguard ARGS`` with standard output a pipe of one page; read its first line,
    close the pipe, and return the exit code, the line and standard error."""
    read, write = os.pipe()
    try:
        import fcntl

        fcntl.fcntl(write, F_SETPIPE_SZ, 4096)
    except (ImportError, OSError):
        pass
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", *args],
        cwd=cwd,
        env=_env(),
        stdout=write,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    os.close(write)
    line = b""
    try:
        while not line.endswith(b"\n"):
            byte = os.read(read, 1)
            assert byte, f"no line before the end: {line!r}"
            line += byte
    finally:
        os.close(read)
    try:
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert not _gone(proc.pid)
    return proc.returncode, line, err.decode("utf-8", "replace")


def test_closed_stdout_verify_text(tmp_path: Path) -> None:
    """The report of two files with long names is more than the pipe holds."""
    names = []
    for i in range(2):
        name = f"{i}-{'a-long-name-' * 12}.yaml"
        (tmp_path / name).write_text(E1.read_text("utf-8"), "utf-8")
        names.append(name)
    code, line, err = _one_line_then_closed(
        ["verify", *names, "--jobs", "2", "--out-dir", "D"], tmp_path
    )
    assert (code, err) == (141, "")
    assert line.split()[:2] == [b"file", b"property"]


@pytest.mark.parametrize(
    ("args", "first"),
    [
        (["trace", "show", str(ROAD_TRACE)], b"trace "),
        (["schema"], b"{\n"),
        (["validate", *[str(E1)] * 100], f"{E1}: ok".encode()),
    ],
    ids=["trace-show", "schema", "validate"],
)
def test_closed_stdout_exits_141_quietly(tmp_path: Path, args: list[str], first: bytes) -> None:
    code, line, err = _one_line_then_closed(args, tmp_path)
    assert (code, err) == (141, "")
    assert line.startswith(first)


# -- budgets and numbers ------------------------------------------------------------------------

HUGE = "9" * 5000

BAD_VALUES = [
    (["plan", str(E1), "--timeout"], "0", "--timeout: must be a positive number of seconds, not 0"),
    (["plan", str(E1), "--timeout"], "-1", "--timeout: must be a positive number of seconds"),
    (["plan", str(E1), "--timeout"], "nan", "--timeout: must be a positive number of seconds"),
    (["plan", str(E1), "--timeout"], "inf", "--timeout: must be at most 1000000 seconds, not inf"),
    (["plan", str(E1), "--timeout"], "1e309", "--timeout: must be at most 1000000 seconds"),
    (["plan", str(E1), "--timeout"], HUGE, "--timeout: must be at most 1000000 seconds"),
    (["plan", str(E1), "--timeout"], "soon", "--timeout: must be a positive number of seconds"),
    (["verify", str(E1), "--timeout"], "inf", "--timeout: must be at most 1000000 seconds"),
    (["verify", str(E1), "--timeout"], "1e309", "--timeout: must be at most 1000000 seconds"),
    (["verify", str(E1), "--timeout"], "nan", "--timeout: must be a positive number of seconds"),
    (["verify", str(E1), "--timeout"], "-1", "--timeout: must be a positive number of seconds"),
    (["verify", str(E1), "--jobs"], "0", "--jobs (SYNCGUARD_JOBS): must be at least 1, not 0"),
    (["verify", str(E1), "--jobs"], "inf", "--jobs (SYNCGUARD_JOBS): must be a whole number"),
    (["verify", str(E1), "--jobs"], "1e309", "--jobs (SYNCGUARD_JOBS): must be a whole number"),
    (["verify", str(E1), "--jobs"], "257", "--jobs (SYNCGUARD_JOBS): must be at most 256"),
    (["verify", str(E1), "--jobs"], HUGE, "--jobs (SYNCGUARD_JOBS): must be at most 256"),
    (["sweep", str(FIG2), "--jobs"], "0", "--jobs: must be at least 1, not 0"),
    (["sweep", str(FIG2), "--jobs"], "nan", "--jobs: must be a whole number"),
    (["sweep", str(FIG2), "--jobs"], str(10**30), "--jobs: must be at most 256"),
    (["sweep", str(FIG2), "--seeds"], "-1", "--seeds: must be at least 1, not -1"),
    (["sweep", str(FIG2), "--seeds"], str(10**30), "--seeds: must be at most 1000000"),
    (["sweep", str(FIG2), "--first-seed"], "inf", "--first-seed: must be a whole number"),
    (["sweep", str(FIG2), "--first-seed"], HUGE, "--first-seed: must be a whole number of at"),
    (["sweep", str(FIG2), "--levels"], "nan", "--levels: every level must be between 0 and 1"),
    (["simulate", str(FIG2), "--seed"], "1e309", "--seed: must be a whole number"),
    (["simulate", str(FIG2), "--random-disturbances"], "nan", "--random-disturbances: the level"),
    (["simulate", str(FIG2), "--random-disturbances"], "inf", "--random-disturbances: the level"),
]


@pytest.mark.parametrize(("args", "value", "message"), BAD_VALUES)
def test_bad_numbers_are_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    value: str,
    message: str,
) -> None:
    monkeypatch.chdir(tmp_path)
    code = run([*args, value])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == "" and err.startswith(message) and err.count("\n") == 1, err
    assert len(err) < 200  # a huge number is cut short
    assert list(tmp_path.iterdir()) == []


def test_the_env_var_goes_through_the_same_parser(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("SYNCGUARD_JOBS", "inf")
    assert run(["verify", str(E1)]) == 2
    assert capsys.readouterr().err == "--jobs (SYNCGUARD_JOBS): must be a whole number, not 'inf'\n"


def test_the_bounds_themselves_are_taken() -> None:
    assert seconds_option("--timeout")("1000000") == 1e6
    assert seconds_option("--timeout")(" 1e-3 ") == 0.001
    assert whole_option("--jobs", low=1, high=256)("256") == 256
    assert whole_option("--seed")("-123456789012345678") == -123456789012345678


def _big(tmp_path: Path) -> Path:
    path = tmp_path / "big.yaml"
    text = E1.read_text("utf-8").replace("horizon: 6\n", "horizon: 10000\n")
    assert "horizon: 10000" in text
    path.write_text(text, "utf-8")
    return path


def test_plan_budget_covers_building(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """Horizon 10000: building the terms alone takes about 2 s, and the queries 5 s more, each
    within z3's own budget; the budget of 1 s is the whole command's (exit 3 about 1.5 s on)."""
    started = time.monotonic()
    code = run(["plan", str(_big(tmp_path)), "--timeout", "1"])
    elapsed = time.monotonic() - started
    out, err = capsys.readouterr()
    assert code == 3, err
    assert out == "example-line-depot: the solver gave no answer: budget of 1 s exhausted\n"
    assert elapsed < 2.0 + 0.5  # T + the grace + what a loaded machine adds
    code = run(["plan", str(_big(tmp_path)), "--timeout", "1", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 3 and data["status"] == "unknown"


def _without_timing(text: str, as_json: bool) -> object:
    if as_json:
        data = json.loads(text)
        data.pop("solver", None)
        return data
    return [line for line in text.splitlines() if not line.startswith("solver: ")]


@pytest.mark.parametrize("scenario", [E1, FIG2, E1.parent / "e2_rendezvous_alg1.yaml"])
@pytest.mark.parametrize("as_json", [False, True])
def test_plan_with_a_budget_not_hit_is_the_same(
    capsys: pytest.CaptureFixture[str], scenario: Path, as_json: bool
) -> None:
    """In the child process, the same plan (and the same bytes, the solver's times aside)."""
    if not scenario.exists():
        pytest.skip(f"{scenario.name} is not among the examples")
    flags = ["--json"] if as_json else []
    base = run(["plan", str(scenario), *flags])
    plain = capsys.readouterr().out
    code = run(["plan", str(scenario), *flags, "--timeout", "120"])
    budgeted = capsys.readouterr().out
    assert code == base
    assert _without_timing(budgeted, as_json) == _without_timing(plain, as_json)


def test_plan_in_a_child_reports_an_internal_error_as_before(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """An exception of 𝒪 in the child is raised again here: exit 4 with its name and message."""
    script = tmp_path / "bug.py"
    script.write_text(
        textwrap.dedent(
            f"""\
            import sys
            import syncguard.planner.oracle as oracle
            from syncguard.cli.main import run

            def broken(*args, **kwargs):
                raise oracle.InternalError("the encodings returned an invalid plan: test")

            import syncguard.cli.plan_cmd as plan_cmd
            plan_cmd.solve = broken
            sys.exit(run(["plan", {str(E1)!r}, "--timeout", "30"]))
            """
        ),
        "utf-8",
    )
    proc = subprocess.run(
        [sys.executable, str(script)], env=_env(), capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 4, proc.stderr
    assert "internal error: InternalError: the encodings returned an invalid plan" in proc.stderr
    assert "Traceback" not in proc.stderr
