"""``verify --scheduler ADDRESS``: the checks' units on a Dask cluster — a scheduler and two
workers started as separate processes on the loopback address — give the report and the traces
that local workers give, for one worker or several (docs/verify.md, "On a Dask cluster"); a
scheduler that cannot be reached is bad input, said in one line.

Also here: a search split into many subtrees (two events per run) gives the same bytes with 1,
2 and 4 local workers.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).parents[1]
EXAMPLES = ROOT / "tests" / "data" / "examples"
FILES = [
    str(ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"),
    str(ROOT / "benchmarks" / "search_two_events.yaml"),
    str(EXAMPLES / "e1_line_depot.yaml"),
    str(EXAMPLES / "e3_no_energy.yaml"),
]
"""Quick files with holds, violated and vacuous verdicts, traces, and two-event envelopes."""


def _env() -> dict[str, str]:
    env = dict(os.environ, SYNCGUARD_NO_CACHE="1")
    env.pop("SYNCGUARD_SCHEDULER", None)
    env.pop("SYNCGUARD_JOBS", None)
    return env


def _dask(*args: str, log: Path) -> subprocess.Popen[bytes]:
    with log.open("wb") as out:
        return subprocess.Popen(
            [sys.executable, "-m", "distributed.cli." + args[0], *args[1:]],
            stdout=out,
            stderr=subprocess.STDOUT,
            env=_env(),
            start_new_session=True,
        )


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A scheduler and two one-thread workers, each its own process, on 127.0.0.1."""
    work = tmp_path_factory.mktemp("cluster")
    info = work / "scheduler.json"
    procs = [
        _dask(
            "dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(info),
            log=work / "scheduler.log",
        )
    ]
    try:
        until = time.monotonic() + 60
        while not info.exists() and time.monotonic() < until:
            time.sleep(0.2)
        assert info.exists(), (work / "scheduler.log").read_text()
        address = json.loads(info.read_text())["address"]
        for i in range(2):
            procs.append(
                _dask(
                    "dask_worker",
                    address,
                    "--nthreads",
                    "1",
                    "--nworkers",
                    "1",
                    "--no-dashboard",
                    log=work / f"worker{i}.log",
                )
            )
        with distributed.Client(address, timeout=60, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(10)


def _verify(here: Path, *args: str) -> tuple[int, str, str, dict[str, bytes]]:
    """``verify FILES --format json ARGS`` in ``here`` (the same relative --out-dir every
    time, since the report names the traces): exit code, report, stderr, traces."""
    here.mkdir()
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", "verify", *FILES, "--format", "json", *args],
        cwd=here,
        capture_output=True,
        text=True,
        env=_env(),
        check=False,
        timeout=600,
    )
    traces = here / "syncguard-traces"
    written = {p.name: p.read_bytes() for p in sorted(traces.iterdir())} if traces.is_dir() else {}
    return done.returncode, done.stdout, done.stderr, written


def _run_in(here: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    """``verify ARGS`` in a new directory ``here``, with ``env`` added to the environment."""
    here.mkdir()
    return subprocess.run(
        [sys.executable, "-m", "syncguard", "verify", *args],
        cwd=here,
        capture_output=True,
        text=True,
        env=dict(_env(), **env),
        check=False,
        timeout=300,
    )


def test_a_cluster_gives_the_bytes_of_local_workers(scheduler: str, tmp_path: Path) -> None:
    local = _verify(tmp_path / "local", "--jobs", "1")
    cluster = _verify(tmp_path / "cluster", "--scheduler", scheduler)
    assert local[0] == 1, local[2]  # fig2's violations
    assert len(local[3]) >= 8
    assert cluster[0] == local[0], cluster[2]
    assert cluster[1] == local[1]
    assert cluster[3] == local[3]


def test_the_env_var_names_the_scheduler(scheduler: str, tmp_path: Path) -> None:
    done = _run_in(tmp_path / "env", FILES[3], "--format", "json", SYNCGUARD_SCHEDULER=scheduler)
    assert done.returncode == 0, done.stderr
    local = _run_in(tmp_path / "local", FILES[3], "--format", "json", "--jobs", "1")
    assert done.stdout == local.stdout and json.loads(done.stdout)
    # and it is the variable that chose the cluster: a dead address there is refused
    dead = _run_in(tmp_path / "dead", FILES[3], SYNCGUARD_SCHEDULER="tcp://127.0.0.1:9")
    assert dead.returncode == 2 and "tcp://127.0.0.1:9" in dead.stderr


def _estimate(*args: str, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "syncguard", "estimate", *args],
        capture_output=True,
        text=True,
        env=dict(_env(), **env),
        check=False,
        timeout=600,
    )


def test_estimate_on_a_cluster_gives_the_bytes_of_local_workers(
    scheduler: str, tmp_path: Path
) -> None:
    """``estimate --scheduler``: the runs go to the cluster's two workers (each task carries
    the scenario's text), and reading the runs in index order makes the estimate, the SPRT's
    decision and the CSV the same as with one local process."""
    gust = str(ROOT / "tests" / "data" / "estimate" / "gust_once.yaml")
    args = [gust, "--at-least", "0.6", "--format", "json"]
    local = _estimate(*args, "--jobs", "1", "--csv", str(tmp_path / "local.csv"))
    remote = _estimate(*args, "--scheduler", scheduler, "--csv", str(tmp_path / "remote.csv"))
    assert local.returncode == remote.returncode == 0, local.stderr + remote.stderr
    assert remote.stdout == local.stdout
    assert (tmp_path / "remote.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()
    (e,) = json.loads(remote.stdout)["estimates"]
    assert e["status"] == "holds" and e["stopped_by"] == "sprt"
    fixed = [gust, "--runs", "30", "--format", "json"]
    by_env = _estimate(*fixed, SYNCGUARD_SCHEDULER=scheduler)
    assert by_env.returncode == 0, by_env.stderr
    assert by_env.stdout == _estimate(*fixed, "--jobs", "1").stdout
    dead = _estimate(*fixed, "--scheduler", "tcp://127.0.0.1:9")
    assert dead.returncode == 2 and "cannot reach the Dask scheduler" in dead.stderr
    assert "Traceback" not in dead.stderr


def test_an_unreachable_scheduler_is_bad_input(tmp_path: Path) -> None:
    here = tmp_path / "none"
    done = _run_in(here, FILES[3], "--scheduler", "tcp://127.0.0.1:9")
    assert done.returncode == 2, done.stderr
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (here / "syncguard-traces").exists()


@pytest.mark.parametrize("address", ["x", "tcp://", "tcp://host:port", "::1"])
def test_a_malformed_address_is_refused_at_once(tmp_path: Path, address: str) -> None:
    start = time.monotonic()
    done = _run_in(tmp_path / "bad", FILES[3], "--scheduler", address)
    assert done.returncode == 2, done.stderr
    assert f"not a scheduler address: {address!r}" in done.stderr
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    assert time.monotonic() - start < 30  # a half-built client used to wait 60 s to close


def test_many_subtrees_give_the_same_bytes_with_1_2_and_4_workers(tmp_path: Path) -> None:
    outputs = [_verify(tmp_path / jobs, "--jobs", jobs) for jobs in ("1", "2", "4")]
    assert outputs[0][0] == 1, outputs[0][2]
    assert outputs[0][1:] == outputs[1][1:] == outputs[2][1:]
