"""Issue 13, two findings of the attack run on ``trace replay``, kept fixed.

- **Replay reads what a trace points at.** A scenario file is read only if it is a regular file
  of at most 8 MiB (``stat`` before the open, ``fstat`` after it; opened without blocking): a
  device (``/dev/zero``), a named pipe, a socket or a directory is refused unread with a located
  message (exit 2) by ``validate``, ``verify`` and ``trace replay | render`` alike, and nothing of
  a file a trace names is ever echoed.
- **Replay confirms tampered headers.** Genuine traces (written by ``verify --out-dir``) are
  confirmed; the same traces with any one header field changed are not: the property must be
  one ``verify`` checks on the scenario, and the agents, horizon, seed, planner, bound,
  disturbances, outcome and the violation (step, agent, words) are derived again and compared.
  A change that makes the trace the genuine trace of another check (``--plans``, ``--property
  recoverability --agent``) is confirmed, because it is that trace.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
import os
import shutil
import socket
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from syncguard.cli.main import run
from syncguard.cli.trace_cmd import _file_sha256, verify_specs
from syncguard.executor import Executor, StepRecord
from syncguard.model import PlanRequest, PlanResponse, ScenarioError, TraceError
from syncguard.model.properties import PropertySpec
from syncguard.scenario import Scenario, load_scenario
from syncguard.scenario import loader as loader_module
from syncguard.scenario.loader import MAX_FILE_BYTES, read_scenario_bytes
from syncguard.verifier import replay
from syncguard.verifier.coverage import Bound, Coverage, Violation
from syncguard.verifier.trace import TraceScenario, build_trace, parse_trace, spec_from_data

DATA = Path(__file__).parent / "data"
E1 = DATA / "examples" / "e1_line_depot.yaml"
DESIGN = DATA / "examples" / "design_fig2_demo.yaml"
NO_ENERGY = DATA / "examples" / "e3_no_energy.yaml"
SPUR = DATA / "verifier" / "depot_spur.yaml"
EO_PLANS = DATA / "verifier" / "eo_early_depot_plans.yaml"
SCENARIOS = (E1, DESIGN, NO_ENERGY, SPUR, EO_PLANS)
SECRET = "root:x:0:0:root:/root:/bin/bash"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def within(seconds: float, call: Callable[[], object]) -> object:
    """``call()``'s result, failing the test (not hanging it) if it takes longer."""
    box: list[object] = []
    errors: list[BaseException] = []

    def target() -> None:
        try:
            box.append(call())
        except BaseException as exc:  # re-raised below, in the test's thread
            errors.append(exc)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still running after {seconds} s (blocked?)"
    if errors:
        raise errors[0]
    return box[0]


def problem_of(path: str | Path) -> str:
    """The one problem of reading ``path`` as a scenario file, as printed."""
    with pytest.raises(ScenarioError) as info:
        within(10, lambda: load_scenario(path))
    (only,) = info.value.problems
    return str(only)


# -- the scenario a trace points at -----------------------------------------------------------


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


@pytest.fixture
def secret(tmp_path: Path) -> Path:
    path = tmp_path / "secret.txt"
    path.write_text(SECRET + "\n", "utf-8")
    return path


def test_the_loader_refuses_what_is_not_a_regular_file(tmp_path: Path, fifo: Path) -> None:
    assert problem_of(fifo) == f"{fifo}: not a regular file (a named pipe)"
    assert problem_of("/dev/zero") == "/dev/zero: not a regular file (a character device)"
    assert problem_of(tmp_path) == f"{tmp_path}: is a directory, not a file"
    link = tmp_path / "zero.yaml"
    link.symlink_to("/dev/zero")
    assert problem_of(link) == f"{link}: not a regular file (a character device)"
    with socket.socket(socket.AF_UNIX) as server:
        sock = tmp_path / "s.yaml"
        server.bind(str(sock))
        assert problem_of(sock) == f"{sock}: not a regular file (a socket)"
    assert problem_of(tmp_path / "gone.yaml") == f"{tmp_path / 'gone.yaml'}: no such file"
    assert "NUL" in problem_of("a\0b.yaml")


def test_a_pipe_swapped_in_after_the_stat_is_refused_without_blocking(
    monkeypatch: pytest.MonkeyPatch, fifo: Path
) -> None:
    """Between the ``stat`` and the ``open`` a regular file may be replaced by a pipe: the open
    does not block (O_NONBLOCK) and the ``fstat`` of the open file refuses it."""
    regular = os.stat(E1)
    monkeypatch.setattr(loader_module.os, "stat", lambda path: regular)
    assert problem_of(fifo) == f"{fifo}: not a regular file (a named pipe)"


def test_oversized_files_are_refused_before_reading(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    with big.open("wb") as handle:  # sparse: nothing is written
        handle.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(ScenarioError, match="larger than the limit of 8 MiB"):
        read_scenario_bytes(big)
    assert read_scenario_bytes(E1) == E1.read_bytes()


@pytest.mark.parametrize("command", ["validate", "verify"])
@pytest.mark.parametrize("which", ["fifo", "/dev/zero"])
def test_validate_and_verify_of_a_pipe_or_device_exit_2(
    tmp_path: Path, fifo: Path, command: str, which: str
) -> None:
    """As a user runs them (a process of its own, so a blocked open fails the test by its
    timeout instead of hanging the suite)."""
    path = str(fifo) if which == "fifo" else which
    kind = "a named pipe" if which == "fifo" else "a character device"
    extra = ["--out-dir", str(tmp_path / "t"), "--jobs", "1"] if command == "verify" else []
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", command, path, *extra],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        stdin=subprocess.DEVNULL,
    )
    assert done.returncode == 2, done.stdout + done.stderr
    assert f"{path}: not a regular file ({kind})" in done.stderr
    assert not (tmp_path / "t").exists()


@pytest.fixture(scope="module")
def e1_sync(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """E1's sync trace, as ``verify --out-dir`` writes it."""
    out = tmp_path_factory.mktemp("e1")
    assert (
        run(["verify", str(E1), "--property", "sync", "--agent", "U", "--out-dir", str(out)]) == 1
    )
    (path,) = out.glob("*.trace.json")
    data: dict[str, Any] = json.loads(path.read_text("utf-8"))
    return data


def _pointing_at(e1_sync: dict[str, Any], tmp_path: Path, target: str) -> Path:
    """The genuine trace ``e1_sync`` with its scenario path changed to ``target``."""
    data = copy.deepcopy(e1_sync)
    data["scenario"]["path"] = target
    tampered = tmp_path / "tampered.json"
    tampered.write_text(json.dumps(data), "utf-8")
    return tampered


@pytest.mark.parametrize("command", ["replay", "render"])
@pytest.mark.parametrize("target", ["/dev/zero", "fifo", "link to /dev/zero", "directory"])
def test_a_trace_naming_a_device_pipe_or_directory_is_never_opened(
    e1_sync: dict[str, Any],
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    fifo: Path,
    command: str,
    target: str,
) -> None:
    if target == "fifo":
        path = str(fifo)
    elif target == "link to /dev/zero":
        link = tmp_path / "link.yaml"
        link.symlink_to("/dev/zero")
        path = str(link)
    elif target == "directory":
        path = str(tmp_path)
    else:
        path = target
    tampered = _pointing_at(e1_sync, tmp_path, path)
    capsys.readouterr()
    args = ["-o", str(tmp_path / "v.html")] if command == "render" else []
    code, out, err = cli(capsys, "trace", command, str(tampered), *args)
    message = f"scenario {path}: not a regular file; give --scenario FILE"
    if command == "replay":
        assert code == 2, out + err
        assert f"{tampered}: {message}" in err
    else:  # the page is drawn without the map, as for a scenario not found
        assert code == 0, out + err
        assert f"warning: {message} for the map" in err


def test_a_named_file_that_is_too_big_or_not_text_is_refused_unechoed(
    e1_sync: dict[str, Any], capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes((SECRET + "\n").encode() * (MAX_FILE_BYTES // len(SECRET) + 1))
    tampered = _pointing_at(e1_sync, tmp_path, str(big))
    code, out, err = cli(capsys, "trace", "replay", str(tampered))
    assert code == 2
    assert f"scenario {big} (named by the trace): file is {big.stat().st_size} bytes" in err
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(SECRET.encode() + b"\xff\xfe" + SECRET.encode())
    tampered = _pointing_at(e1_sync, tmp_path, str(binary))
    code, out2, err2 = cli(capsys, "trace", "replay", str(tampered))
    assert code == 2 and "is not a valid scenario file (1 problem(s)" in err2
    assert "root:x" not in out + err + out2 + err2


def test_a_named_regular_file_is_not_echoed(
    e1_sync: dict[str, Any], capsys: pytest.CaptureFixture[str], tmp_path: Path, secret: Path
) -> None:
    tampered = _pointing_at(e1_sync, tmp_path, str(secret))
    code, out, err = cli(capsys, "trace", "replay", str(tampered))
    assert code == 2 and "root:x" not in out + err
    assert f"scenario {secret} (named by the trace) is not a valid scenario file" in err


def test_candidate_hashes_read_only_bounded_regular_files(tmp_path: Path, fifo: Path) -> None:
    """Among several candidates the lookup hashes each: a pipe, a device or a huge file gives
    no hash, at once, instead of blocking or filling memory."""
    assert within(10, lambda: _file_sha256(fifo)) is None
    assert within(10, lambda: _file_sha256(Path("/dev/zero"))) is None
    big = tmp_path / "big.yaml"
    with big.open("wb") as handle:
        handle.truncate(MAX_FILE_BYTES + 1)
    assert _file_sha256(big) is None
    assert _file_sha256(E1) == load_scenario(E1).sha256


# -- header tampering -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def genuine(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    """Every trace ``verify --out-dir`` writes for :data:`SCENARIOS` (every property, both
    plan quantifiers, one agent and several), by file name."""
    out = tmp_path_factory.mktemp("genuine")
    for path in SCENARIOS:
        assert run(["verify", str(path), "--out-dir", str(out), "--jobs", "1"]) in (0, 1)
    traces = {p.name: json.loads(p.read_text("utf-8")) for p in sorted(out.glob("*.json"))}
    names = {t["property"]["name"] for t in traces.values()}
    assert names == {"plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability"}
    assert {t["property"]["plans"] for t in traces.values()} == {"own", "every-optimal"}
    return traces


@functools.cache
def _scenario(path: str) -> tuple[Scenario, tuple[PropertySpec, ...]]:
    sc = load_scenario(path)
    return sc, tuple(verify_specs(sc))


def replayed(
    data: dict[str, Any], records: tuple[StepRecord, ...] | None = None
) -> tuple[bool, tuple[str, ...]]:
    """Replay ``data`` as ``trace replay`` does: (confirmed, problems); a trace the decoder
    refuses is not confirmed either (``trace replay`` exits 2 on it). With ``records`` (the
    decoded steps of the genuine trace, the header alone being changed) only the first step is
    decoded again, the rest taken as they are: the schema check of every step is most of the
    time of a replay."""
    sc, specs = _scenario(data["scenario"]["path"])
    data = copy.deepcopy(data)
    if records is not None:
        data["steps"] = data["steps"][:1]
    try:
        trace = parse_trace(data)
    except TraceError as exc:
        return False, tuple(exc.messages)
    if records is not None:
        trace = dataclasses.replace(trace, records=records)
    result = replay(trace, sc.mission, sc.sha256, specs=specs)
    return result.confirmed, result.problems


Tamper = tuple[str, Callable[[dict[str, Any]], None]]


def _set(*path: str | int, value: object) -> Callable[[dict[str, Any]], None]:
    def change(data: dict[str, Any]) -> None:
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def tampers(data: dict[str, Any]) -> Iterator[Tamper]:
    """Every header field of ``data`` changed in turn, to each value that makes the claim
    false. Left out: the plan quantifier (``verify --plans`` gives either to any check: see
    :func:`test_a_change_that_gives_another_genuine_trace_is_that_trace`), the tool versions
    and coverage counts (they describe the search, not the run) and the scenario path (where
    to look, not what was found)."""
    agents, prop, v, out = data["agents"], data["property"], data["violation"], data["outcome"]
    bound = data["verdict"]["bound"]
    yield "scenario.name", _set("scenario", "name", value=data["scenario"]["name"] + "x")
    yield "scenario.sha256", _set("scenario", "sha256", value="0" * 64)
    for name in ("plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability"):
        if name != prop["name"]:
            yield f"property.name={name}", _set("property", "name", value=name)
    for agent in (None, *agents, "ZZ"):
        # recoverability of one agent: `verify --property recoverability --agent` checks it
        genuine = prop["name"] == "recoverability" and agent == v["agent"] and prop["until_sync"]
        if agent != prop["agent"] and not genuine:
            yield f"property.agent={agent}", _set("property", "agent", value=agent)
    yield "property.from+1", _set("property", "from", value=prop["from"] + 1)
    yield "property.assume", _set("property", "assume", value=None if prop["assume"] else "none")
    if prop["name"] == "recoverability":
        if prop["until_sync"]:
            for n in (1, 2, 3):
                yield (
                    f"property.max_steps={n}",
                    lambda d, n=n: d["property"].update(max_steps=n, until_sync=False),
                )
        else:
            yield (
                "property.until_sync",
                lambda d: d["property"].update(max_steps=None, until_sync=True),
            )
            for n in (prop["max_steps"] - 1, prop["max_steps"] + 1):
                yield f"property.max_steps={n}", _set("property", "max_steps", value=n)
    yield "verdict.status=holds", _set("verdict", "status", value="holds")
    yield "verdict.bound.horizon", _set("verdict", "bound", "horizon", value=bound["horizon"] + 1)
    if bound["envelope"] is not None:
        yield "verdict.bound.envelope=null", _set("verdict", "bound", "envelope", value=None)
        radius = bound["envelope"]["radius"] + 1
        yield (
            "verdict.bound.envelope.radius",
            _set("verdict", "bound", "envelope", "radius", value=radius),
        )
    yield "seed", _set("seed", value=data["seed"] + 1)
    other = "alg1" if data["planner"]["algorithm"] == "alg3" else "alg3"
    yield "planner.algorithm", _set("planner", "algorithm", value=other)
    objective = "energy" if data["planner"]["objective"] == "makespan" else "makespan"
    yield "planner.objective", _set("planner", "objective", value=objective)
    every = data["planner"]["replan_every"] + 1
    yield "planner.replan_every", _set("planner", "replan_every", value=every)
    if len(agents) > 1:
        yield "agents reversed", _set("agents", value=agents[::-1])
    yield "agents one more", _set("agents", value=[*agents, "ZZ"])
    yield "horizon+1", _set("horizon", value=data["horizon"] + 1)
    yield "horizon-1", _set("horizon", value=data["horizon"] - 1)
    event = {"step": 0, "agent": agents[0], "to": None, "energy_loss": 0}
    yield "disturbances: one at step 0", _set("disturbances", value=[event])
    late = {**event, "step": data["horizon"] + 1}
    yield (
        "disturbances: one past the horizon",
        _set("disturbances", value=[*data["disturbances"], late]),
    )
    if data["disturbances"]:
        yield "disturbances: none", _set("disturbances", value=[])
    if out["task_time"] is None:
        yield "outcome.task_time", _set("outcome", "task_time", value=data["horizon"])
    else:
        yield "outcome.task_time+1", _set("outcome", "task_time", value=out["task_time"] + 1)
        yield "outcome.task_time=null", _set("outcome", "task_time", value=None)
    if out["aborts"]:
        yield "outcome.aborts[0].reason", _set("outcome", "aborts", 0, "reason", value="x")
        yield (
            "outcome.aborts[0].step",
            _set("outcome", "aborts", 0, "step", value=out["aborts"][0]["step"] + 1),
        )
        yield (
            "outcome: one abort less",
            lambda d: d["outcome"].update(aborts=out["aborts"][1:], aborted=len(out["aborts"]) > 1),
        )
    else:
        abort = {"step": 1, "agent": None, "reason": "horizon reached before the task was done"}
        yield "outcome: an abort more", lambda d: d["outcome"].update(aborts=[abort], aborted=True)
    steps = (v["step"] - 1, v["step"] + 1, None) if v["step"] is not None else (0,)
    for step in steps:
        yield f"violation.step={step}", _set("violation", "step", value=step)
    for agent in (None, *agents, "ZZ"):
        if agent != v["agent"]:
            yield f"violation.agent={agent}", _set("violation", "agent", value=agent)
    yield "violation.what", _set("violation", "what", value=v["what"] + " (and more)")


def test_genuine_traces_are_confirmed(genuine: dict[str, dict[str, Any]]) -> None:
    assert len(genuine) >= 10
    for name, data in genuine.items():
        confirmed, problems = replayed(data)
        assert confirmed, (name, problems)


def test_every_tampered_header_field_is_not_confirmed(
    genuine: dict[str, dict[str, Any]],
) -> None:
    confirmed = []
    count = 0
    for name, data in genuine.items():
        entries = [_plain(e.spec) for e in load_scenario(data["scenario"]["path"]).checks]
        records = parse_trace(copy.deepcopy(data)).records
        assert replayed(data, records)[0], name
        for label, change in tampers(data):
            tampered = copy.deepcopy(data)
            change(tampered)
            assert tampered != data, (name, label)
            count += 1
            if label == "property.assume" and _plain(spec_from_data(tampered["property"])) in (
                entries
            ):
                # another check of the file (it checks the property with and without its
                # hypothesis): judged again on the run, it is confirmed only if the run violates
                # it too, in the same words — no false claim either way
                continue
            if replayed(tampered, records)[0]:
                confirmed.append(f"{name}: {label}")
    assert count > 450
    assert confirmed == []


def _plain(spec: PropertySpec) -> PropertySpec:
    return dataclasses.replace(spec, plans="own")


@pytest.mark.parametrize(
    ("trace", "change", "problem"),
    [
        (
            "e1_line_depot.2.sync.trace.json",
            _set("property", "from", value=1),
            "the trace's property (sync agent=U from=1) is not one verify checks on the scenario",
        ),
        (
            "e1_line_depot.8.recoverability.trace.json",
            _set("property", "max_steps", value=3),
            "the trace's property (recoverability max_steps=3) is not one verify checks",
        ),
        (
            "e1_line_depot.7.recoverability.trace.json",
            _set("violation", "what", value="U's disturbance at step 3 (to n0) is unrecoverable"),
            "the replayed violation reads \"U's disturbance at step 3 (to n0) is unrecoverable, "
            'bound 1", not as claimed',
        ),
        (
            "design_fig2_demo.3.recoverability.trace.json",
            _set("violation", "agent", value="A1"),
            "the run's disturbance is A2's at step 1, not A1's at step 1 as claimed",
        ),
        (
            "e3_no_energy.0.plan.trace.json",
            _set("violation", "agent", value="U"),
            "an infeasible initial plan is no agent's, not U's as claimed",
        ),
        (
            "e3_no_energy.0.plan.trace.json",
            _set("violation", "what", value="no plan from step 0 within horizon 6: made up"),
            "the claimed violation: the trace's reason for finding no plan is not 𝒪's",
        ),
        (
            "e3_no_energy.0.plan.trace.json",
            _set("steps", 0, "planner", "explanation", value="solver gave no answer: timeout"),
            "step 0: the trace's reason for finding no plan is not 𝒪's",
        ),
        (
            "e1_line_depot.2.sync.trace.json",
            lambda d: d["disturbances"].append(
                {"step": 7, "agent": "U", "to": "n3", "energy_loss": 0}
            ),
            "the trace's disturbances are not the ones the replay applied",
        ),
        (
            "eo_early_depot_plans.1.sync.trace.json",
            _set("property", "plans", value="own"),
            "step 1: the recorded plan is optimal but not 𝒪's own (canonical) plan",
        ),
    ],
)
def test_replay_names_the_field_that_differs_exit_1(
    capsys: pytest.CaptureFixture[str],
    genuine: dict[str, dict[str, Any]],
    tmp_path: Path,
    trace: str,
    change: Callable[[dict[str, Any]], None],
    problem: str,
) -> None:
    data = copy.deepcopy(genuine[trace])
    change(data)
    path = tmp_path / trace
    path.write_text(json.dumps(data), "utf-8")
    code, out, err = cli(capsys, "trace", "replay", str(path))
    assert code == 1, out + err
    assert f"{path}: not confirmed (" in out
    assert any(line.strip().startswith(problem) for line in out.splitlines()[1:]), out


def _without_coverage(data: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(data)
    del out["verdict"]["coverage"]
    return out


def test_a_change_that_gives_another_genuine_trace_is_that_trace(
    genuine: dict[str, dict[str, Any]], tmp_path: Path
) -> None:
    """What replay cannot tell apart is no false claim: an ``own`` trace relabelled
    ``every-optimal``, or a recoverability trace restricted to its violating agent, is byte for
    byte (coverage aside) the trace ``verify --plans every-optimal`` or ``verify --property
    recoverability --agent`` writes for the same file."""
    every = tmp_path / "every"
    assert run(["verify", str(E1), "--plans", "every-optimal", "--out-dir", str(every)]) == 0
    relabelled = copy.deepcopy(genuine["e1_line_depot.2.sync.trace.json"])
    relabelled["property"]["plans"] = "every-optimal"
    written = json.loads((every / "e1_line_depot.2.sync.trace.json").read_text("utf-8"))
    assert _without_coverage(relabelled) == _without_coverage(written)
    assert replayed(relabelled)[0]

    one = tmp_path / "one"
    args = ["verify", str(E1), "--property", "recoverability", "--agent", "U"]
    assert run([*args, "--out-dir", str(one)]) == 1
    restricted = copy.deepcopy(genuine["e1_line_depot.7.recoverability.trace.json"])
    restricted["property"]["agent"] = "U"
    (path,) = one.glob("*.trace.json")
    written = json.loads(path.read_text("utf-8"))
    assert _without_coverage(restricted) == _without_coverage(written)
    assert replayed(restricted)[0]


class _NeverPlans:
    """A planner that finds no plan, whatever it is asked."""

    def plan(self, request: PlanRequest) -> PlanResponse:
        return PlanResponse(None, "no plan from step 0 within horizon 6: made up")

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        return (self.plan(request),)


def test_a_made_up_infeasibility_is_not_confirmed() -> None:
    """A ``plan`` trace of a feasible scenario whose every planning call "found no plan": each
    step's records agree with the executor, but 𝒪, asked again, finds a plan."""
    sc = load_scenario(E1)
    mission = sc.mission
    executor = Executor(mission, _NeverPlans())
    state = executor.finish(executor.init())
    spec = verify_specs(sc)[0]
    assert spec.name == "plan"
    trace = build_trace(
        mission,
        TraceScenario(str(E1), sc.sha256, mission.name),
        spec,
        Bound.of(mission, spec),
        Coverage("symbolic", complete=True, solver_calls=1),
        Violation(0, None, "no plan from step 0 within horizon 6: made up"),
        records=state.records,
        events=state.events,
        outcome=executor.outcome(state),
    )
    result = replay(trace, mission, sc.sha256)
    assert not result.confirmed
    found = "step 0: the trace says 𝒪 found no plan, but 𝒪 finds one (makespan "
    assert any(p.startswith(found) for p in result.problems), result.problems
    assert any(
        p.startswith("the claimed violation: the trace says 𝒪 found") for p in result.problems
    )


def test_the_copied_scenario_lookup_still_confirms(
    capsys: pytest.CaptureFixture[str], genuine: dict[str, dict[str, Any]], tmp_path: Path
) -> None:
    """A trace whose scenario is found by the lookup (not --scenario) is checked against that
    file's check: entries too, and confirmed."""
    shutil.copy(E1, tmp_path / "e1.yaml")
    data = copy.deepcopy(genuine["e1_line_depot.8.recoverability.trace.json"])
    data["scenario"]["path"] = "e1.yaml"
    (tmp_path / "t.json").write_text(json.dumps(data), "utf-8")
    code, out, err = cli(capsys, "trace", "replay", str(tmp_path / "t.json"))
    assert code == 0, out + err
    assert ": confirmed (7 steps replayed against" in out
