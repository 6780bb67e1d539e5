"""Ctrl-C outside ``verify`` (issue 13): ``plan``, ``simulate`` and ``sweep`` (in this process
and with any number of workers) exit 130 with "interrupted" and no traceback, write no output
file and leave no process behind.

Each test runs the real command in its own session on a scenario whose τ^0 takes far longer
than the test (:data:`support.terminal.SLOW`) and sends SIGINT to the process group, as a
terminal's Ctrl-C does, once the solver is at work (measured by CPU time, not wall time, so a
loaded machine only makes the test slower). z3 takes a SIGINT that arrives during a check for
itself and answers "unknown": that answer must come back as an interrupt, never as an
``unknown`` plan (exit 3), an aborted run (exit 0) or a sweep row. python-sat's CaDiCaL
(``SYNCGUARD_SOLVER=cadical``) takes it too and raises its own error: that must be an interrupt
as well, never an internal error (exit 4).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

import syncguard.planner.alternatives as alternatives
from support.procs import cpu_seconds as _cpu_seconds
from support.procs import group as _group
from support.terminal import SLOW
from syncguard.encodings import Answer, Z3Session
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import OptimalPlans, optimal_plans
from syncguard.planner.oracle import INTERRUPTED_REASON
from syncguard.scenario import load_scenario

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/stat").exists(), reason="reads CPU times and processes from /proc"
)

ENVELOPE = """\
disturbances:
  envelope: {agents: [A], steps: [1, 10], radius: 1, energy_loss: 0, max_events: 1}
"""
"""Added to :data:`SLOW` for ``sweep`` (which needs an envelope)."""

SAT_SLOW = """\
# tau^0 takes minutes with CaDiCaL, nearly all of it in one solve: three UAVs with batteries
# recharged at the corners of a 16x16 grid, six sites
format: syncguard/1
name: slow-sat-plan
horizon: 40
graph:
  grid: {width: 16, height: 16}
  regions:
    depot: ["0,0", "15,15", "0,15", "15,0"]
agents:
  A: {kind: uav, start: "0,0",
      energy: {capacity: 14, move_cost: 1, wait_cost: 0, recharge: {rate: 3, at: depot}}}
  B: {kind: uav, start: "15,15",
      energy: {capacity: 14, move_cost: 1, wait_cost: 0, recharge: {rate: 3, at: depot}}}
  C: {kind: uav, start: "0,15",
      energy: {capacity: 14, move_cost: 1, wait_cost: 0, recharge: {rate: 3, at: depot}}}
tasks:
  - {id: s1, at: ["12,12"]}
  - {id: s2, at: ["3,13"]}
  - {id: s3, at: ["13,3"]}
  - {id: s4, at: ["8,8"]}
  - {id: s5, at: ["7,2"]}
  - {id: s6, at: ["2,7"]}
check:
  - {property: plan}
"""
"""For the CaDiCaL back end, which plans :data:`SLOW` in seconds (between its many short
checks a Ctrl-C is a plain ``KeyboardInterrupt``): the build takes about 1.5 s of CPU here, the
first solve minutes."""

LINE = """\
format: syncguard/1
name: line
horizon: 4
graph:
  grid: {width: 3, height: 1}
agents:
  A: {kind: uav, start: "0,0"}
tasks:
  - {id: s, at: ["1,0"]}
"""
"""One agent, one site next to it and steps to spare: several optimal plans to list."""


def _workers(pgid: int) -> list[int]:
    """The multiprocessing workers in group ``pgid`` (not its resource tracker)."""
    found = []
    for pid in _group(pgid):
        try:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"spawn_main" in cmdline:
            found.append(pid)
    return found


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("SYNCGUARD_")}
    env["PYTHONUNBUFFERED"] = "1"
    # no persistent cache (tests/conftest.py): a plan cached by an earlier run would end the
    # command before the signal, and the suite must not write into the user's cache
    env["SYNCGUARD_NO_CACHE"] = "1"
    env.update(extra)
    return env


def _interrupt(
    args: list[str],
    cwd: Path,
    busy: Callable[[int], bool],
    *,
    to_group: bool = True,
    env: dict[str, str] | None = None,
) -> tuple[int, str, str, float]:
    """Run ``syncguard ARGS`` in ``cwd`` (with ``env``, default :func:`_env`); once
    ``busy(pid)`` holds, send SIGINT (to the process group, or to the parent only) and wait.
    Returns the exit code, standard output, standard error and the seconds from the signal to
    the exit; fails if no process of the run is gone a few seconds after it."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "syncguard", *args],
        cwd=cwd,
        env=_env() if env is None else env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 240
        while not busy(proc.pid):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the command never got to work"
            time.sleep(0.1)
        sent = time.monotonic()
        if to_group:  # what a terminal's Ctrl-C does
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
        elapsed = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    deadline = time.monotonic() + 5
    while (left := _group(proc.pid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not left, f"processes of the run survived Ctrl-C: {left}"
    return proc.returncode, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), elapsed


def _solving(cpu: float) -> Callable[[int], bool]:
    """``busy`` for a run in one process: past the imports and the build, into the solver."""
    return lambda pid: _cpu_seconds(pid) >= cpu


def _all_workers_started(jobs: int, cpu: float) -> Callable[[int], bool]:
    """``busy`` for a run with ``jobs`` workers: each has run ``cpu`` seconds."""

    def busy(pid: int) -> bool:
        workers = _workers(pid)
        return len(workers) == jobs and all(_cpu_seconds(w) >= cpu for w in workers)

    return busy


def _assert_interrupted(code: int, out: str, err: str, elapsed: float) -> None:
    assert code == 130, err
    assert "Traceback" not in err, err
    assert err.strip().splitlines()[-1] == "interrupted", err
    assert out == ""  # nothing reported as a result
    assert elapsed < 10.0


@pytest.fixture
def slow(tmp_path: Path) -> Path:
    path = tmp_path / "slow.yaml"
    path.write_text(SLOW + ENVELOPE, "utf-8")
    return path


def test_ctrl_c_during_plan_exits_130(tmp_path: Path, slow: Path) -> None:
    """z3's "interrupted from keyboard" is not an unknown plan (it was exit 3)."""
    result = _interrupt(["plan", slow.name], tmp_path, _solving(6.0))
    _assert_interrupted(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


def test_ctrl_c_during_plan_with_cadical_exits_130(tmp_path: Path) -> None:
    """python-sat's ``pysolvers.error: Caught keyboard interrupt`` is not an internal error (it
    was exit 4, with the error printed as a bug)."""
    (tmp_path / "slow.yaml").write_text(SAT_SLOW, "utf-8")
    env = _env(SYNCGUARD_SOLVER="cadical")
    result = _interrupt(["plan", "slow.yaml"], tmp_path, _solving(4.0), env=env)
    _assert_interrupted(*result)
    assert "internal error" not in result[2] and "pysolvers" not in result[2], result[2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


PIGEONS = """\
import sys
from syncguard.encodings import SatSession

n = 11  # n + 1 pigeons in n holes: unsatisfiable, and far beyond CDCL in a test's time
text = [f"(declare-const p{i}_{j} Bool)" for i in range(n + 1) for j in range(n)]
text += ["(assert (or " + " ".join(f"p{i}_{j}" for j in range(n)) + "))" for i in range(n + 1)]
text += [
    f"(assert (or (not p{i}_{j}) (not p{k}_{j})))"
    for j in range(n) for i in range(n + 1) for k in range(i + 1, n + 1)
]
timeout = None if sys.argv[1] == "none" else int(sys.argv[1])
session = SatSession("\\n".join(text), timeout_ms=timeout)
print("solving", flush=True)
try:
    session.check()
except KeyboardInterrupt as exc:
    print("KeyboardInterrupt", type(exc.__context__).__name__, exc.__suppress_context__)
"""


@pytest.mark.parametrize("timeout_ms", ["none", "600000"])
def test_sat_session_raises_keyboard_interrupt(tmp_path: Path, timeout_ms: str) -> None:
    """The back end itself: a SIGINT during a check (``solve``, or ``solve_limited`` in the
    slices of a time limit) is a ``KeyboardInterrupt``, python-sat's error kept out of sight."""
    script = tmp_path / "pigeons.py"
    script.write_text(PIGEONS, "utf-8")
    proc = subprocess.Popen(
        [sys.executable, str(script), timeout_ms],
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None and proc.stdout.readline() == "solving\n"
        deadline = time.monotonic() + 60
        while _cpu_seconds(proc.pid) < 0.5:  # into the solve
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert out == "KeyboardInterrupt error True\n", (out, err)


class _Interrupted(Z3Session):
    """A z3 session whose every check is z3's answer to a Ctrl-C."""

    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        self.last_reason = INTERRUPTED_REASON
        return Answer("unknown", INTERRUPTED_REASON)


def test_ctrl_c_while_listing_optimal_plans_is_an_interrupt(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every query of ``optimal_plans`` goes through ``raise_if_interrupted``: a Ctrl-C during
    the enumeration after 𝒪's plan was an ``Unknown`` "interrupted from keyboard"."""
    monkeypatch.delenv("SYNCGUARD_SOLVER", raising=False)
    scenario = tmp_path / "line.yaml"
    scenario.write_text(LINE, "utf-8")
    problem = PlanningProblem.initial(load_scenario(scenario).mission)
    assert isinstance(optimal_plans(problem), OptimalPlans)
    monkeypatch.setattr(alternatives, "Z3Session", _Interrupted)  # solve's stay z3's
    with pytest.raises(KeyboardInterrupt):
        optimal_plans(problem)


def test_ctrl_c_during_simulate_exits_130_and_writes_no_run_record(
    tmp_path: Path, slow: Path
) -> None:
    """Not a run aborted "interrupted from keyboard" with exit 0 and its run record."""
    result = _interrupt(["simulate", slow.name, "--out", "run.json"], tmp_path, _solving(6.0))
    _assert_interrupted(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


def _sweep(jobs: int) -> list[str]:
    # 8 runs: every worker has one; --png too, so neither file may appear
    levels = ["--levels", "0,0.5", "--seeds", "4"]
    return ["sweep", "slow.yaml", *levels, "--jobs", str(jobs), "--csv", "s.csv", "--png", "s.png"]


def test_ctrl_c_during_sweep_in_one_process_exits_130(tmp_path: Path, slow: Path) -> None:
    """Not every run "aborted" with exit 0."""
    result = _interrupt(_sweep(1), tmp_path, _solving(6.0))
    _assert_interrupted(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


@pytest.mark.parametrize("jobs", [3, 8])
def test_ctrl_c_during_sweep_with_workers_kills_them_and_exits_130(
    tmp_path: Path, slow: Path, jobs: int
) -> None:
    """No worker prints a traceback (they ignore SIGINT; the parent kills them all) and none
    is left running (8 workers went on past 90 s)."""
    result = _interrupt(_sweep(jobs), tmp_path, _all_workers_started(jobs, 2.0))
    _assert_interrupted(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]


def test_sigint_to_the_sweep_parent_alone_kills_the_workers(tmp_path: Path, slow: Path) -> None:
    """``kill -INT PID`` of the parent only: the workers never see it and are killed."""
    result = _interrupt(_sweep(2), tmp_path, _all_workers_started(2, 2.0), to_group=False)
    _assert_interrupted(*result)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["slow.yaml"]
