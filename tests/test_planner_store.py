"""The persistent planner cache (:mod:`syncguard.planner.store`): an answer read back is the
answer computed, keys are content addresses that do not depend on the process, and an entry
that is corrupt, foreign or tampered with is ignored with a warning, never trusted."""

from __future__ import annotations

import dataclasses
import json
import multiprocessing
import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import syncguard.planner.cache as planner_cache
from syncguard.model import AgentState, JointPlan
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import Infeasible, Solution, solve, solve_once, store
from syncguard.planner.store import PlanStore, entry_key, problem_text
from syncguard.scenario import load_scenario
from test_planner_bruteforce import random_problem

ROOT = Path(__file__).resolve().parent.parent
FIG2 = ROOT / "case_studies/fig2_demo/scenario.yaml"


def _same(a: object, b: object) -> bool:
    """Equal answers, whatever each cost."""
    if isinstance(a, Solution) and isinstance(b, Solution):
        return (a.plan, a.objective, a.value, a.optimal) == (b.plan, b.objective, b.value, True)
    if isinstance(a, Infeasible) and isinstance(b, Infeasible):
        return a.conflict == b.conflict
    return False


def test_answers_read_back_are_the_answers_solved(tmp_path: Path) -> None:
    kinds = set()
    for seed in range(60):
        problem = random_problem(seed, "makespan" if seed % 2 else "energy")
        answer = solve(problem)
        if isinstance(answer, Solution) and not answer.optimal:
            continue
        assert isinstance(answer, Solution | Infeasible)
        PlanStore(tmp_path).put(problem, answer, seed=0, canonical=True)
        back = PlanStore(tmp_path).get(problem, seed=0, canonical=True)  # a fresh instance
        assert _same(answer, back), seed
        assert PlanStore(tmp_path).get(problem, seed=1, canonical=True) is None
        assert PlanStore(tmp_path).get(problem, seed=0, canonical=False) is None
        kinds.add(type(answer).__name__)
    assert kinds == {"Solution", "Infeasible"}


def _fig2_problems() -> list[PlanningProblem]:
    """τ^0 of Fig. 2 and a later call with Φ, Ψ and a hint (from a run of the executor)."""
    from syncguard.executor import Executor
    from syncguard.planner import CachingPlanner, planning_problem

    mission = load_scenario(FIG2).mission
    seen: list[PlanningProblem] = []

    class Recording(CachingPlanner):
        def plan(self, request):  # type: ignore[no-untyped-def]
            seen.append(planning_problem(request))
            return super().plan(request)

    executor = Executor(mission, Recording(mission))
    state = executor.init()
    for _ in range(3):
        state = executor.step(state, ())
    later = [p for p in seen if p.frozen and p.hint is not None]
    assert later
    return [seen[0], later[0]]


KEY_SCRIPT = """
import sys
sys.path.insert(0, sys.argv[1])
import test_planner_store as t
from syncguard.planner.store import entry_key
for p in t._fig2_problems():
    print(entry_key(p, seed=0, canonical=True))
"""


def test_keys_do_not_depend_on_the_process() -> None:
    # sets and maps are ordered by Python's string hashing, which changes per process
    outs = []
    for hash_seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        run = subprocess.run(
            [sys.executable, "-c", KEY_SCRIPT, str(Path(__file__).parent)],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        outs.append(run.stdout)
    assert outs[0] == outs[1]
    assert len(set(outs[0].split())) == 2


def test_the_key_reads_the_problem_and_not_what_planning_ignores() -> None:
    first, later = _fig2_problems()
    mission = first.mission
    key = entry_key(first, seed=0, canonical=True)
    # another mission object with the same content: the same key
    again = PlanningProblem.initial(load_scenario(FIG2).mission)
    assert entry_key(again, seed=0, canonical=True) == key
    # what no planning call reads: the name, the envelope, the schedule, the coordinates
    graph = dataclasses.replace(mission.graph, coords={})
    other = dataclasses.replace(mission, name="x", envelope=None, schedule=(), graph=graph)
    assert entry_key(PlanningProblem.initial(other), seed=0, canonical=True) == key
    # what it reads: a different key each
    changed = [
        dataclasses.replace(mission, horizon=mission.horizon + 1),
        dataclasses.replace(mission, agents=mission.agents[::-1]),
        dataclasses.replace(mission, sync={}),
        dataclasses.replace(mission, tasks=mission.tasks[:1]),
    ]
    keys = {entry_key(PlanningProblem.initial(m), seed=0, canonical=True) for m in changed}
    assert key not in keys and len(keys) == len(changed)
    assert entry_key(first, seed=1, canonical=True) != key
    assert entry_key(first, seed=0, canonical=False) != key
    assert entry_key(dataclasses.replace(later, hint=None), seed=0, canonical=True) != entry_key(
        later, seed=0, canonical=True
    )
    assert "D0" in problem_text(first)


def _entry(tmp_path: Path, problem: PlanningProblem) -> Path:
    key = entry_key(problem, seed=0, canonical=True)
    return tmp_path / "syncguard-planner-cache-1" / key[:2] / f"{key}.json"


def _rewrite(path: Path, change: object) -> None:
    entry = json.loads(path.read_text())
    change(entry)  # type: ignore[operator]
    path.write_text(json.dumps(entry))


def _checksummed(entry: dict[str, object]) -> None:
    from syncguard.planner.store import _checksum

    entry["checksum"] = _checksum(entry["result"])  # type: ignore[arg-type]


def _move_a_node(entry: dict[str, object]) -> None:
    states = entry["result"]["states"]  # type: ignore[index]
    states[0][-1][0] = "D3" if states[0][-1][0] != "D3" else "D2"
    _checksummed(entry)


def _worse_value(entry: dict[str, object]) -> None:
    entry["result"]["value"] += 1  # type: ignore[index]
    _checksummed(entry)


@pytest.mark.parametrize(
    ("damage", "why"),
    [
        (lambda p: p.write_text('{"format": "syncguard-planner-cache/1", "ke'), "ignored"),
        (lambda p: p.write_bytes(b"\xff\xfe"), "ignored"),
        (lambda p: _rewrite(p, lambda e: e.update(format="other/9")), "not an entry"),
        (lambda p: _rewrite(p, lambda e: e.update(key="0" * 64)), "another problem"),
        (lambda p: _rewrite(p, lambda e: e["result"].update(value=1)), "checksum"),
        (lambda p: _rewrite(p, _move_a_node), "ignored"),
        (lambda p: _rewrite(p, _worse_value), "objective value"),
        (
            lambda p: _rewrite(p, lambda e: e.update(result={"kind": "x"}) or _checksummed(e)),
            "kind",
        ),
    ],
)
def test_a_bad_entry_is_ignored_with_a_warning_and_replaced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], damage: object, why: str
) -> None:
    problem = PlanningProblem.initial(load_scenario(FIG2).mission)
    right = solve(problem)
    PlanStore(tmp_path).put(problem, right, seed=0, canonical=True)  # type: ignore[arg-type]
    path = _entry(tmp_path, problem)
    damage(path)  # type: ignore[operator]
    assert PlanStore(tmp_path).get(problem, seed=0, canonical=True) is None
    err = capsys.readouterr().err
    assert err.startswith("syncguard: warning: planner cache: ") and str(path) in err, err
    assert why in err, err
    # solve_once solves it again and replaces the entry
    planner_cache._ANSWERS.clear()
    with store.using(tmp_path):
        assert _same(right, solve_once(problem, seed=0, timeout_ms=None))
    assert _same(right, PlanStore(tmp_path).get(problem, seed=0, canonical=True))


def test_a_foreign_entry_of_a_valid_plan_is_not_taken(tmp_path: Path) -> None:
    # the entry of the later problem copied over τ^0's: it carries its own key
    first, later = _fig2_problems()
    disk = PlanStore(tmp_path)
    disk.put(later, solve(later), seed=0, canonical=True)  # type: ignore[arg-type]
    target = _entry(tmp_path, first)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(_entry(tmp_path, later).read_bytes())
    assert disk.get(first, seed=0, canonical=True) is None


def test_solve_once_reads_the_store_instead_of_solving(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = PlanningProblem.initial(load_scenario(FIG2).mission)
    planner_cache._ANSWERS.clear()
    with store.using(tmp_path):
        first = solve_once(problem, seed=0, timeout_ms=None)
    planner_cache._ANSWERS.clear()

    def no_solving(*args: object, **kwargs: object) -> None:
        raise AssertionError("solved although the answer is stored")

    monkeypatch.setattr(planner_cache, "solve", no_solving)
    with store.using(tmp_path):
        assert _same(first, solve_once(problem, seed=0, timeout_ms=None))
    planner_cache._ANSWERS.clear()
    with store.using(None), pytest.raises(AssertionError, match="solved although"):
        solve_once(problem, seed=0, timeout_ms=None)


def _write_many(directory: str, seeds: list[int]) -> None:
    disk = PlanStore(Path(directory))
    for seed in seeds:
        problem = random_problem(seed)
        answer = solve(problem)
        if isinstance(answer, Infeasible) or (isinstance(answer, Solution) and answer.optimal):
            for _ in range(3):
                disk.put(problem, answer, seed=0, canonical=True)


def test_concurrent_writers_leave_only_whole_entries(tmp_path: Path) -> None:
    seeds = list(range(40))
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_write_many, args=(str(tmp_path), seeds)) for _ in range(3)]
    for proc in procs:
        proc.start()
    for proc in procs:
        proc.join(120)
        assert proc.exitcode == 0
    disk = PlanStore(tmp_path)
    files = list(disk.root.glob("*/*"))
    assert files and all(not f.name.startswith(".tmp-") for f in files)
    for seed in seeds:
        problem = random_problem(seed)
        answer = solve(problem)
        if isinstance(answer, Infeasible) or (isinstance(answer, Solution) and answer.optimal):
            assert _same(answer, disk.get(problem, seed=0, canonical=True)), seed


def test_the_store_stays_within_its_bound_least_recently_used_first(tmp_path: Path) -> None:
    problems = [PlanningProblem.initial(load_scenario(FIG2).mission)]
    problems += [p for p in (random_problem(s) for s in range(30)) if _final(p)][:5]
    disk = PlanStore(tmp_path)
    for n, problem in enumerate(problems):
        disk.put(problem, solve(problem), seed=0, canonical=True)  # type: ignore[arg-type]
        os.utime(_entry(tmp_path, problem), (1000 + n, 1000 + n))
    sizes = [_entry(tmp_path, p).stat().st_size for p in problems]
    disk.get(problems[0], seed=0, canonical=True)  # used now: the newest
    small = PlanStore(tmp_path, max_bytes=sum(sizes) - sizes[1] - sizes[2] + 1)
    assert small.prune() == 2
    assert not _entry(tmp_path, problems[1]).exists()
    assert not _entry(tmp_path, problems[2]).exists()
    assert _entry(tmp_path, problems[0]).exists()
    assert small.info().entries == len(problems) - 2
    assert small.clear() == len(problems) - 2
    assert small.info().entries == 0
    assert not small.root.exists()


def _final(problem: PlanningProblem) -> bool:
    answer = solve(problem)
    return isinstance(answer, Infeasible) or (isinstance(answer, Solution) and answer.optimal)


def test_a_store_that_cannot_be_written_warns_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    disk = PlanStore(blocker)
    for seed in range(6):
        problem = random_problem(seed)
        answer = solve(problem)
        if isinstance(answer, Infeasible) or (isinstance(answer, Solution) and answer.optimal):
            disk.put(problem, answer, seed=0, canonical=True)
            assert disk.get(problem, seed=0, canonical=True) is None
    err = capsys.readouterr().err
    assert err.count("cannot be written") == 1, err
    assert blocker.read_text() == "not a directory"


def test_a_plan_must_be_a_plan_of_the_mission(tmp_path: Path) -> None:
    problem = PlanningProblem.initial(load_scenario(FIG2).mission)
    answer = solve(problem)
    assert isinstance(answer, Solution)
    names = answer.plan.agents
    wrong = JointPlan.from_states(
        0, names, [tuple(AgentState("D0", s.energy) for s in answer.plan.at(0))]
    )
    with pytest.raises(ValueError, match="final"):
        PlanStore(tmp_path).put(
            problem, dataclasses.replace(answer, optimal=False), seed=0, canonical=True
        )
    PlanStore(tmp_path).put(
        problem, dataclasses.replace(answer, plan=wrong), seed=0, canonical=True
    )
    assert PlanStore(tmp_path).get(problem, seed=0, canonical=True) is None
