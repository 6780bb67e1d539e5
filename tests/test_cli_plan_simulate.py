"""The ``plan`` and ``simulate`` commands: output, JSON, run records, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from syncguard.cli.main import run

ROOT = Path(__file__).parents[1]
FIG2 = ROOT / "case_studies" / "fig2_demo" / "scenario.yaml"
EXAMPLES = Path(__file__).parent / "data" / "examples"
MALFORMED = Path(__file__).parent / "data" / "malformed"


def cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = run(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_plan_prints_the_table_sync_steps_and_sites(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "plan", str(FIG2))
    assert code == 0, err
    assert "makespan = 5 (optimal)" in out
    # the forced corridors (see the scenario): A2 syncs at D1 at step 2 and D2 at step 4
    assert "D1/e4*" in out and "D3/e2*" in out
    assert "north: A1 at step 5" in out and "south: A2 at step 5" in out
    assert "A1: 0, 4" in out


def test_plan_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "plan", str(FIG2), "--json")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "plan"
    assert data["objective"] == {"name": "makespan", "value": 5, "optimal": True}
    a2 = [s["node"] for s in data["plan"]["agents"]["A2"][:6]]
    assert a2 == ["D0", "e1", "D1", "e3", "D2", "e5"]
    assert data["sites"]["south"] == {"agent": "A2", "step": 5}
    assert data["sync_steps"]["A2"][:3] == [0, 2, 4]


def test_plan_infeasible_explains_and_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = cli(capsys, "plan", str(EXAMPLES / "e3_no_energy.yaml"))
    assert code == 1
    assert "site far cannot be visited: U (at a, 3 hops away) can make at most 2 moves" in out
    code, out, _ = cli(capsys, "plan", str(EXAMPLES / "e3_no_energy.yaml"), "--json")
    assert code == 1
    assert json.loads(out)["conflict"] == ["site far"]


def test_plan_bad_scenario_exits_2_with_a_located_message(
    capsys: pytest.CaptureFixture[str],
) -> None:
    bad = next(iter(sorted(MALFORMED.glob("*.yaml"))))
    code, out, err = cli(capsys, "plan", str(bad))
    assert code == 2
    assert f"{bad}:" in err and "Traceback" not in err + out


def test_simulate_tells_the_fig2_story(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    record = tmp_path / "run.json"
    code, out, err = cli(capsys, "simulate", str(FIG2), "--out", str(record))
    assert code == 0, err
    assert "task time 5" in out
    assert "step 2, agent A2, intended D1/e4, actual e3/e4" in out
    assert "step 2, agent A2, n* = 1" in out
    assert "  4: G A1 A2" in out and "  1: G\n" in out
    data = json.loads(record.read_text())
    assert data["outcome"] == {"task_time": 5, "aborted": False, "aborts": []}
    assert len(data["steps"]) == 9
    assert data["steps"][2]["disturbances"][0]["actual"] == {"node": "e3", "energy": 4}
    assert data["steps"][4]["synced"] == ["G", "A1", "A2"]


def test_simulate_random_disturbances_are_seeded(capsys: pytest.CaptureFixture[str]) -> None:
    args = ("simulate", str(FIG2), "--random-disturbances", "0.5", "--seed", "7", "--json")
    code, first, _ = cli(capsys, *args)
    assert code == 0
    code, second, _ = cli(capsys, *args)
    data, again = json.loads(first), json.loads(second)
    for d in (data, again):  # wall-clock times differ; everything else must not
        del d["replans"]["solve_seconds"], d["replans"]["build_seconds"]
    assert data == again  # same seed, same run
    assert len(data["disturbances"]) <= 1  # the envelope allows one event
    events = []
    for seed in range(6):
        _, out, _ = cli(
            capsys,
            "simulate",
            str(FIG2),
            "--random-disturbances",
            "1",
            "--seed",
            str(seed),
            "--json",
        )
        events.append(json.dumps(json.loads(out)["disturbances"]))
    assert len(set(events)) > 1  # different seeds draw different events


def test_simulate_rejects_a_bad_level_and_a_missing_envelope(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, _, err = cli(capsys, "simulate", str(FIG2), "--random-disturbances", "1.5")
    assert code == 2 and "between 0 and 1" in err
    code, _, err = cli(
        capsys, "simulate", str(EXAMPLES / "e3_no_energy.yaml"), "--random-disturbances", "0.1"
    )
    assert code == 2 and "needs an envelope" in err


def test_simulate_out_into_a_missing_directory_writes_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    target = tmp_path / "nope" / "run.json"
    code, _, err = cli(capsys, "simulate", str(FIG2), "--out", str(target))
    assert code == 2 and "does not exist" in err
    assert not target.exists()
