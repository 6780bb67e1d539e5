"""``syncguard trace show`` and ``syncguard trace replay``."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import pytest

from syncguard.cli.main import run
from syncguard.cli.trace_cmd import parse_steps
from syncguard.model import TraceError
from syncguard.verifier import load_trace
from syncguard.views.trace_table import plan_state, state_text

EXAMPLES = Path(__file__).parent / "data" / "examples"
E1 = EXAMPLES / "e1_line_depot.yaml"
DESIGN = EXAMPLES / "design_fig2_demo.yaml"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture(scope="module")
def traces(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The traces of E1 and the design example, written by ``verify`` (scenario paths as
    given: absolute)."""
    out = tmp_path_factory.mktemp("traces")
    assert run(["verify", str(E1), "--out-dir", str(out)]) == 0
    assert run(["verify", str(DESIGN), "--out-dir", str(out)]) == 1
    return out


def _load(path: Path) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(path.read_text("utf-8"))
    return data


def _write(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(json.dumps(data, indent=1), "utf-8")
    return path


SYNC = "e1_line_depot.2.sync.trace.json"
RECOVER = "design_fig2_demo.3.recoverability.trace.json"


def _rows(out: str) -> list[int]:
    """The step numbers of the table's rows."""
    steps = []
    for line in out.splitlines():
        cells = [c.strip() for c in line.split("│")]
        if len(cells) > 2 and cells[1].split(" ")[0].isdigit():
            steps.append(int(cells[1].split(" ")[0]))
    return steps


def test_show_header_table_and_violation(capsys: pytest.CaptureFixture[str], traces: Path) -> None:
    data = _load(traces / SYNC)
    code, out, err = cli(capsys, "trace", "show", str(traces / SYNC))
    assert code == 0, err
    v = data["violation"]
    assert "property: sync agent=U; verdict: violated (planner alg3" in out
    assert f"violation at step 4, agent U: {v['what']}" in out
    assert v["what"].startswith("U is not in sync at k* = 4")
    event = data["disturbances"][0]
    k = event["step"]
    assert f"disturbances: step {k} U to {event['to']}" in out
    assert _rows(out) == [0, 1, 2, 3, 4, 5, 6]
    assert " 4 ✗ │" in out and "✗ VIOLATION" in out
    # the disturbed step: intended → actual, the recovery, the sync mark and the upload
    rec = data["steps"][k]
    trace = load_trace(traces / SYNC)
    typed, u = trace.records, trace.agents.index("U")
    d = typed[k].disturbances[0]
    assert f"disturbed {state_text(d.intended)} → {state_text(d.actual)}" in out
    r = typed[k].recoveries[0]
    assert f"recovers n*={r.n_star}: " + " ".join(state_text(x) for x in r.path) in out
    assert "U" in rec["synced"] and f"{state_text(typed[k].realized[u])} *" in out
    assert f"uploads ({', '.join(rec['uploads'][0]['sites'])})" in out
    # eigen / belief / plan as held for that step (the intended state), open/confirmed sites
    held = plan_state(typed[k - 1].eigen[u], k)
    assert held == d.intended
    x = state_text(held)
    assert f"e:{x} b:{x} p:{x}" in out
    first = rec["confirmed"][0]
    assert f"confirmed: {first}" in out and f"confirmed +{first}" in out
    assert f"open: {', '.join(rec['working_set'])}" in out
    assert f"visits {first}" in out
    assert out.rstrip().endswith("7 of 7 step(s) shown")


def test_show_changes_agent_and_steps(capsys: pytest.CaptureFixture[str], traces: Path) -> None:
    code, out, _ = cli(capsys, "trace", "show", str(traces / SYNC), "--changes")
    assert code == 0
    # 0 start; 2 visits a site; 3 disturbance, recovery, sync; 4 the violation; 5 the other site
    assert _rows(out) == [0, 2, 3, 4, 5]
    code, out, _ = cli(capsys, "trace", "show", str(traces / RECOVER), "--agent", "A1")
    assert code == 0
    header = next(line for line in out.splitlines() if "step" in line and "A1" in line)
    assert "A2" not in header and " G " not in header
    code, out, _ = cli(capsys, "trace", "show", str(traces / RECOVER), "--steps", "2:4")
    assert code == 0 and _rows(out) == [2, 3, 4]
    code, out, _ = cli(capsys, "trace", "show", str(traces / RECOVER), "--steps", "10:")
    assert code == 0 and _rows(out) == [10, 11, 12]
    data = _load(traces / RECOVER)
    k = data["violation"]["step"]
    code, out, _ = cli(capsys, "trace", "show", str(traces / RECOVER), "--steps", str(k))
    assert code == 0 and _rows(out) == [k]
    d = load_trace(traces / RECOVER).records[k].disturbances[0]
    assert f"disturbed {state_text(d.intended)} → {state_text(d.actual)}" in out
    assert f"recovers n*={data['steps'][k]['recoveries'][0]['n_star']}" in out


def test_parse_steps() -> None:
    assert parse_steps(None, 6) == (0, 6)
    assert parse_steps("2:4", 6) == (2, 4)
    assert parse_steps(":3", 6) == (0, 3)
    assert parse_steps("3:", 6) == (3, 6)
    assert parse_steps("5", 6) == (5, 5)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--steps", "a:b"], "--steps: expected A:B"),
        (["--steps", "4:2"], "is an empty range"),
        (["--agent", "Z"], "--agent: unknown agent 'Z' (agents: U)"),
    ],
)
def test_show_bad_options_exit_2(
    capsys: pytest.CaptureFixture[str], traces: Path, args: list[str], message: str
) -> None:
    code, _, err = cli(capsys, "trace", "show", str(traces / SYNC), *args)
    assert code == 2 and message in err


def test_bad_trace_files_are_located_exit_2(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path
) -> None:
    broken = tmp_path / "broken.json"
    broken.write_text('{\n  "format": "syncguard-trace/1",\n  "steps": [1, 2,]\n}\n', "utf-8")
    for command in ("show", "replay"):
        code, _, err = cli(capsys, "trace", command, str(broken))
        assert code == 2
        assert f"{broken}:3:18: invalid JSON:" in err
    code, _, err = cli(capsys, "trace", "show", str(tmp_path / "missing.json"))
    assert code == 2 and "missing.json: no such file" in err
    data = _load(traces / SYNC)
    data["steps"][3]["realized"]["U"]["node"] = 7
    del data["violation"]
    bad = _write(tmp_path / "schema.json", data)
    code, _, err = cli(capsys, "trace", "show", str(bad))
    assert code == 2
    assert f"{bad}: (top level): 'violation' is a required property" in err
    assert f"{bad}: steps[3].realized.U.node: 7 is not of type 'string'" in err
    other = _write(tmp_path / "other.json", {"format": "syncguard-trace/9"})
    code, _, err = cli(capsys, "trace", "replay", str(other))
    assert code == 2 and "is not syncguard-trace/1" in err


def test_replay_of_genuine_traces_is_confirmed(
    capsys: pytest.CaptureFixture[str], traces: Path
) -> None:
    for trace in sorted(traces.iterdir()):
        code, out, err = cli(capsys, "trace", "replay", str(trace))
        assert code == 0, out + err
        assert f"{trace}: confirmed" in out


def test_replay_finds_the_scenario_next_to_the_trace_directory(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``verify`` run in a project directory with a relative path; ``replay`` from elsewhere
    finds the scenario relative to the parent of ``syncguard-traces/`` (or ``--scenario``)."""
    project = tmp_path / "project"
    (project / "cases").mkdir(parents=True)
    shutil.copy(E1, project / "cases" / "e1.yaml")
    monkeypatch.chdir(project)
    assert run(["verify", "cases/e1.yaml", "--property", "sync", "--agent", "U"]) == 1
    trace = project / "syncguard-traces" / "e1.0.sync.trace.json"
    assert _load(trace)["scenario"]["path"] == "cases/e1.yaml"
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    code, out, _ = cli(capsys, "trace", "replay", str(trace))
    assert code == 0 and "confirmed" in out
    code, out, _ = cli(capsys, "trace", "replay", str(trace), "--scenario", str(E1))
    assert code == 0 and "confirmed" in out
    code, _, err = cli(capsys, "trace", "replay", str(trace), "--scenario", "nope.yaml")
    assert code == 2 and "nope.yaml: no such file" in err


def _tamper(data: dict[str, Any], how: str) -> None:
    if how == "realized node":
        data["steps"][2]["realized"]["U"]["node"] = "n1"
    elif how == "violation step":
        data["violation"]["step"] = 5
    elif how == "disturbance":
        data["disturbances"][0]["to"] = "n0"
    elif how == "plan":
        state = data["steps"][3]["plan"]["agents"]["U"][1]
        state["node"] = "n0" if state["node"] != "n0" else "n4"
    elif how == "sha256":
        data["scenario"]["sha256"] = "0" * 64
    elif how == "unknown node":
        data["steps"][1]["realized"]["U"]["node"] = "nowhere"


@pytest.mark.parametrize(
    "how", ["realized node", "violation step", "disturbance", "plan", "sha256", "unknown node"]
)
def test_replay_of_a_tampered_trace_exits_1(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path, how: str
) -> None:
    data = _load(traces / SYNC)
    _tamper(data, how)
    tampered = _write(tmp_path / "tampered.json", data)
    code, out, err = cli(capsys, "trace", "replay", str(tampered), "--scenario", str(E1))
    assert code == 1, out + err
    assert "not confirmed" in out
    problems = [line.strip() for line in out.splitlines()[1:]]
    assert problems
    if how == "realized node":
        assert "step 2: the replayed record differs from the trace (realized)" in problems
    if how == "violation step":
        assert any("not as claimed" in p for p in problems)
    if how == "sha256":
        assert any("SHA-256 differs" in p for p in problems)


HEADER_TAMPERS: dict[str, tuple[tuple[str, ...], object, str]] = {
    # what is changed: (JSON path, new value, a word of the problem replay reports)
    "seed": (("seed",), 12345, "seed"),
    "horizon": (("horizon",), 7, "horizon"),
    "algorithm": (("planner", "algorithm"), "alg1", "planner"),
    "objective": (("planner", "objective"), "energy", "planner"),
    "replan_every": (("planner", "replan_every"), 2, "planner"),
    "mission name": (("scenario", "name"), "another", "mission"),
    "status": (("verdict", "status"), "holds", "verdict"),
    "bound": (("verdict", "bound", "envelope", "radius"), 5, "bound"),
    "property agent": (("property", "agent"), "V", "agent"),
    "property from": (("property", "from"), 5, "violat"),
    "violation agent": (("violation", "agent"), None, "not as claimed"),
    "violation what": (("violation", "what"), "made up", "not as claimed"),
    "task time": (("outcome", "task_time"), 3, "outcome"),
}


@pytest.mark.parametrize("how", sorted(HEADER_TAMPERS))
def test_replay_rederives_every_header_field(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path, how: str
) -> None:
    """A confirmed trace means every header field was re-derived from the scenario and the
    property and matched; a changed one is reported, never confirmed."""
    path, value, word = HEADER_TAMPERS[how]
    data = _load(traces / SYNC)
    node = data
    for key in path[:-1]:
        node = node[key]
    assert node[path[-1]] != value
    node[path[-1]] = value
    tampered = _write(tmp_path / "tampered.json", data)
    code, out, err = cli(capsys, "trace", "replay", str(tampered), "--scenario", str(E1))
    assert code in (1, 2), out + err
    assert ": confirmed (" not in out
    assert word in out + err, out + err


def test_replay_refuses_agents_in_another_order(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path
) -> None:
    data = _load(traces / RECOVER)
    assert len(data["agents"]) > 1
    data["agents"].reverse()
    tampered = _write(tmp_path / "tampered.json", data)
    code, out, err = cli(capsys, "trace", "replay", str(tampered), "--scenario", str(DESIGN))
    assert code == 1, out + err
    assert "the trace's agents" in out and "are not the scenario's" in out


def test_replay_refuses_an_aborted_flag_that_contradicts_the_aborts(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path
) -> None:
    data = _load(traces / SYNC)
    assert data["outcome"]["aborts"] == [] and data["outcome"]["aborted"] is False
    data["outcome"]["aborted"] = True
    tampered = _write(tmp_path / "tampered.json", data)
    code, _, err = cli(capsys, "trace", "replay", str(tampered), "--scenario", str(E1))
    assert code == 2
    assert "outcome.aborted: is true, but the outcome lists 0 abort(s)" in err


def test_show_a_plan_violation_at_step_0(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    out_dir = tmp_path / "t"
    assert run(["verify", str(EXAMPLES / "e3_no_energy.yaml"), "--out-dir", str(out_dir)]) == 0
    capsys.readouterr()
    code, out, _ = cli(capsys, "trace", "show", str(out_dir / "e3_no_energy.0.plan.trace.json"))
    assert code == 0
    assert "violation at step 0: no plan from step 0 within horizon 6" in out
    assert "no plan: no plan from step 0" in out
    assert "outcome: task not done; aborts: step 0: no initial plan" in out


def test_a_bug_in_replay_is_an_internal_error_exit_4(
    capsys: pytest.CaptureFixture[str], traces: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bug while replaying is not "not confirmed" (exit 1) but an internal error (exit 4)."""
    from syncguard.executor import Executor

    def broken(*args: object, **kwargs: object) -> object:
        raise RuntimeError("a bug in the executor")

    monkeypatch.setattr(Executor, "step", broken)
    code, out, err = cli(capsys, "trace", "replay", str(traces / SYNC), "--scenario", str(E1))
    assert code == 4, out + err
    assert "not confirmed" not in out
    assert "a bug in the executor" in err


def test_replay_against_a_scenario_with_other_agents_is_not_confirmed(
    capsys: pytest.CaptureFixture[str], traces: Path
) -> None:
    code, out, err = cli(capsys, "trace", "replay", str(traces / SYNC), "--scenario", str(DESIGN))
    assert code == 1, out + err
    assert "are not the scenario's" in out


def test_trace_files_must_be_regular_files_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, _, err = cli(capsys, "trace", "show", str(tmp_path))
    assert code == 2 and f"{tmp_path}: is a directory, not a file" in err
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    code, _, err = cli(capsys, "trace", "replay", str(fifo))
    assert code == 2 and f"{fifo}: not a regular file" in err


def test_load_trace_types_the_header(traces: Path) -> None:
    trace = load_trace(traces / SYNC)
    data = _load(traces / SYNC)
    assert trace.to_data() == data  # decoding loses nothing
    assert trace.scenario.path == data["scenario"]["path"] == str(E1)
    assert trace.scenario.sha256 == data["scenario"]["sha256"]
    assert trace.spec.name == "sync" and trace.spec.agent == data["property"]["agent"]
    assert trace.status == "violated"
    assert trace.violation.to_data() == data["violation"]
    assert (trace.seed, trace.horizon) == (data["seed"], data["horizon"])
    assert trace.planner.algorithm == data["planner"]["algorithm"]
    assert trace.agents == tuple(data["agents"])
    assert [e.step for e in trace.events] == [e["step"] for e in data["disturbances"]]
    with pytest.raises(TraceError, match="no such file"):
        load_trace(traces / "missing.json")


@pytest.mark.parametrize("command", ["replay", "render"])
def test_a_trace_pointing_at_another_file_does_not_echo_it(
    capsys: pytest.CaptureFixture[str], traces: Path, tmp_path: Path, command: str
) -> None:
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:root:/root:/bin/bash\n", "utf-8")
    data = _load(traces / SYNC)
    data["scenario"]["path"] = str(secret)
    tampered = _write(tmp_path / "tampered.json", data)
    args = ["-o", str(tmp_path / "v.html")] if command == "render" else []
    code, out, err = cli(capsys, "trace", command, str(tampered), *args)
    assert code == 2
    assert "root:x" not in out + err
    assert f"scenario {secret} (named by the trace) is not a valid scenario file" in err
    assert not (tmp_path / "v.html").exists()
    # given by the user, its problems are shown as for any scenario
    code, _, err = cli(capsys, "trace", command, str(tampered), *args, "--scenario", str(secret))
    assert code == 2 and str(secret) in err
