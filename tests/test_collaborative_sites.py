"""Collaborative task sites (``count: k``, issue 15 part 3): located errors and the JSON
schema, the planner (both back ends) against the exhaustive planner of
``tests/bruteforce_planner.py`` (which counts agents on a site), the executor and the
verifier on tests/data/collab/meet.yaml (whose header works every verdict out by hand), the
explanation of an infeasible collaborative site, and the command line."""

from __future__ import annotations

import dataclasses
import random
import re
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from explicit_checker import Spec, check_explicit
from support.sync_format import (
    SCHEMA,
    assert_backends_agree,
    check_against_brute_force,
    initial_problem,
)
from syncguard.cli.main import run as cli_run
from syncguard.executor import run as run_mission
from syncguard.model import DisturbanceEvent, ModelError, ScenarioError, TaskSite
from syncguard.model.constraints import PlanningProblem, first_visits, makespan
from syncguard.planner import Infeasible, Solution, SyncPlanner, solve
from syncguard.planner.explain import explanation
from syncguard.planner.store import problem_text
from syncguard.scenario import load_scenario, parse_scenario, scenario_json_schema
from syncguard.verifier import check, replay
from syncguard.views.scenario_map import scenario_dot
from syncguard.views.viewer import map_data
from test_planner_bruteforce import SETTINGS, random_problem

DATA = Path(__file__).parent / "data" / "collab"
MEET = DATA / "meet.yaml"


def _meet_text(site: str) -> str:
    """meet.yaml with its one task line replaced by ``site``."""
    text = MEET.read_text(encoding="utf-8")
    old = "  - {id: meet, at: [n2], kinds: [uav], count: 2}\n"
    assert old in text
    return text.replace(old, site)


# -- the format -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("site", "fragment"),
    [
        ("  - {id: meet, at: [n2], count: 0}\n", "must be >= 1, not 0"),
        ("  - {id: meet, at: [n2], count: -1}\n", "must be >= 1, not -1"),
        ("  - {id: meet, at: [n2], count: 1.5}\n", "must be an integer, not a number (1.5)"),
        ("  - {id: meet, at: [n2], count: '2'}\n", "must be an integer, not a string"),
        ("  - {id: meet, at: [n2], count: true}\n", "must be an integer, not a boolean"),
        (
            "  - {id: meet, at: [n2], count: 3}\n",
            "count 3 needs 3 distinct agents on the site at one step, but the team has 2 agents",
        ),
        (
            "  - {id: meet, at: [n2], kinds: [uav], count: 3}\n",
            "but the team has 2 agents of kind 'uav'",
        ),
        (
            "  - {id: meet, at: [n2], kinds: [ugv], count: 2}\n",
            "but the team has 0 agents of kind 'ugv'",
        ),
    ],
)
def test_bad_count_is_located(site: str, fragment: str) -> None:
    text = _meet_text(site)
    line = text.splitlines().index(site.rstrip("\n")) + 1
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "meet.yaml")
    problems = info.value.problems
    assert len(problems) == 1, problems
    (p,) = problems
    assert p.line == line
    assert str(p.field).endswith("count"), p
    assert fragment in p.message, p.message
    # the column is the count's value (the error is at it, not at the site)
    assert text.splitlines()[line - 1][p.column - 1 :].startswith(site.split("count: ")[1][:1])


def test_bad_count_in_a_task_update_is_located() -> None:
    text = _meet_text(
        "  - {id: meet, at: [n2], kinds: [uav], count: 2}\n"
        "task_updates:\n"
        "  - step: 1\n"
        "    add:\n"
        "      - {id: late, at: [n1], count: 5}\n"
    )
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "meet.yaml")
    (p,) = info.value.problems
    assert p.line == text.splitlines().index("      - {id: late, at: [n1], count: 5}") + 1
    assert "count 5 needs 5 distinct agents" in p.message and "the team has 2 agents" in p.message


def test_count_is_read_and_defaults_to_one() -> None:
    scenario = load_scenario(MEET)
    (site,) = scenario.mission.tasks
    assert site == TaskSite("meet", frozenset({"n2"}), frozenset({"uav"}), 2)
    plain = parse_scenario(_meet_text("  - {id: meet, at: [n2]}\n"))
    assert plain.mission.tasks[0].count == 1
    with pytest.raises(ModelError):
        TaskSite("x", frozenset({"n0"}), None, 0)


def test_json_schema_has_count() -> None:
    schema = scenario_json_schema()
    count = schema["$defs"]["TaskSpec"]["properties"]["count"]
    assert count["type"] == "integer" and count["minimum"] == 1 and count["default"] == 1
    assert schema == SCHEMA  # the committed one
    data: Any = yaml.safe_load(MEET.read_text(encoding="utf-8"))
    jsonschema.validate(data, schema)
    data["tasks"][0]["count"] = 0
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, schema)


def test_cache_key_reads_count() -> None:
    one = parse_scenario(_meet_text("  - {id: meet, at: [n2], kinds: [uav]}\n")).mission
    two = load_scenario(MEET).mission
    texts = {problem_text(initial_problem(m)) for m in (one, two)}
    assert len(texts) == 2


# -- the planner against the exhaustive planner ------------------------------------------------


def collab_problem(seed: int, objective: str) -> PlanningProblem:
    """A random tiny problem of :func:`test_planner_bruteforce.random_problem` with two or
    more agents whose sites are mostly collaborative (count 2, or 3 when three agents may),
    with one collaborative site added if it has none."""
    rng = random.Random(seed)
    while True:
        problem = random_problem(rng.randrange(2**63), objective)
        if len(problem.mission.agents) >= 2:
            break
    m = problem.mission
    agents = m.agents

    def able(kinds: frozenset[str] | None) -> int:
        return sum(1 for a in agents if kinds is None or a.kind in kinds)

    sites = []
    for s in problem.sites:
        most = able(s.kinds)
        count = rng.randint(2, min(3, most)) if most >= 2 and rng.random() < 0.8 else 1
        sites.append(dataclasses.replace(s, count=count))
    if not any(s.count > 1 for s in sites):
        nodes = frozenset(rng.sample(m.graph.nodes, rng.choice([1, 1, 2])))
        sites.append(TaskSite(f"s{len(sites)}", nodes, None, rng.randint(2, min(3, len(agents)))))
    mission = dataclasses.replace(m, tasks=tuple(sites))
    return dataclasses.replace(problem, mission=mission, sites=tuple(sites))


def _against_brute_force(problem: PlanningProblem, backend: str) -> bool:
    """The planner on ``backend`` agrees with the exhaustive planner; whether feasible."""
    result = check_against_brute_force(problem, backend)
    if isinstance(result, Infeasible):
        return False
    if problem.objective == "makespan":
        assert result.value == makespan(problem, result.plan)
    # the plan meets every collaborative site with enough agents at its first visit
    visits = first_visits(problem.mission, result.plan, problem.sites)
    for site in problem.sites:
        joint = result.plan.at(visits[site.id])
        on = [
            a
            for a, x in zip(problem.mission.agents, joint, strict=True)
            if site.satisfied_by(a.kind, x.node)
        ]
        assert len(on) >= site.count
    return True


@settings(SETTINGS, max_examples=400)
@given(st.integers(0, 2**63 - 1))
def test_makespan_with_collaborative_sites_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(collab_problem(seed, "makespan"), "z3")


@settings(SETTINGS, max_examples=150)
@given(st.integers(0, 2**63 - 1))
def test_energy_with_collaborative_sites_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(collab_problem(seed, "energy"), "z3")


@settings(SETTINGS, max_examples=150)
@given(st.integers(0, 2**63 - 1), st.sampled_from(["makespan", "energy"]))
def test_cadical_with_collaborative_sites_agrees_with_brute_force(
    seed: int, objective: str
) -> None:
    problem = collab_problem(seed, objective)
    _against_brute_force(problem, "cadical")
    assert_backends_agree(problem)


def test_some_random_collaborative_problems_are_feasible_and_some_not() -> None:
    # the random problems are not all trivial: collaborative sites that two agents meet at,
    # and collaborative sites no two agents can meet at in time
    feasible = [_against_brute_force(collab_problem(s, "makespan"), "z3") for s in range(100)]
    assert 10 <= sum(feasible) <= 90, sum(feasible)


def test_count_two_needs_both_agents_at_one_step() -> None:
    # a count-2 site on n1: U (from n0) is there at step 1, V (from n4) only at step 3
    m = parse_scenario(
        _meet_text("  - {id: meet, at: [n1], count: 2}\n").replace("horizon: 2", "horizon: 3")
    ).mission
    problem = initial_problem(m)
    for backend in ("z3", "cadical"):
        result = solve(problem, backend=backend)
        assert isinstance(result, Solution) and result.value == 3
        assert result.plan.at(3)[0].node == result.plan.at(3)[1].node == "n1"
    single = dataclasses.replace(m.tasks[0], count=1)
    one = dataclasses.replace(
        problem, sites=(single,), mission=dataclasses.replace(m, tasks=(single,))
    )
    result = solve(one)
    assert isinstance(result, Solution) and result.value == 1


def test_infeasible_collaborative_site_is_explained() -> None:
    # with H = 2, V cannot reach n1 (3 hops): only U can be there in time
    m = parse_scenario(_meet_text("  - {id: meet, at: [n1], count: 2}\n")).mission
    problem = initial_problem(m)
    result = solve(problem)
    assert isinstance(result, Infeasible)
    text = explanation(problem, result.conflict)
    assert text == (
        "no plan from step 0 within horizon 2: site meet cannot be visited: it needs 2 agents "
        "on its nodes (n1) at one step, and only 1 agent can reach them within 2 hops; "
        "the horizon is 2"
    ), text


# -- the executor and the verifier on meet.yaml -------------------------------------------------


def test_meet_plan_and_undisturbed_run() -> None:
    scenario = load_scenario(MEET)
    m = scenario.mission
    problem = initial_problem(m)
    result = solve(problem)
    assert isinstance(result, Solution) and result.value == 2  # the header's makespan
    assert [x.node for x in result.plan.at(1)] == ["n1", "n3"]
    assert [x.node for x in result.plan.at(2)] == ["n2", "n2"]
    r = run_mission(m, SyncPlanner(m), [])
    assert r.outcome.task_time == 2 and not r.outcome.aborts
    assert r.records[1].satisfied == () and r.records[1].confirmed == ()
    assert r.records[2].satisfied == (("meet", "U"),)
    assert r.records[2].confirmed == ("meet",)


def test_meet_one_uav_late_never_meets() -> None:
    # V pushed back onto n4 at step 1 is lost (unrecoverable out of sync): U alone on n2
    m = load_scenario(MEET).mission
    r = run_mission(m, SyncPlanner(m), [DisturbanceEvent(1, "V", "n4", 0)])
    assert r.records[2].realized[0].node == "n2"
    assert r.records[2].satisfied == () and r.records[2].confirmed == ()
    assert r.outcome.task_time is None
    assert [a.agent for a in r.outcome.aborts] == ["V", None]


@pytest.mark.parametrize("index", range(len(load_scenario(MEET).checks)))
def test_meet_verdicts(index: int) -> None:
    scenario = load_scenario(MEET)
    c = scenario.checks[index]
    verdict = check(scenario, c.spec, expect=c.expect)
    assert verdict.status == c.expect, verdict.reason
    if verdict.status == "violated":
        assert verdict.trace is not None
        assert replay(verdict.trace, scenario.mission, scenario.sha256).confirmed
        # the counterexample is the run in which V is pushed back to n4 at step 1
        assert verdict.trace.records[1].realized[1].node == "n4"
    # and the independent explicit checker (tests/explicit_checker.py) agrees
    p = c.spec
    spec = Spec(p.name, p.agent, p.from_step, p.assume, p.max_steps, p.until_sync, p.plans)
    assert check_explicit(scenario.mission, spec).status == c.expect


def test_meet_from_the_command_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert cli_run(["validate", str(MEET)]) == 0
    assert "ok (collab-meet: 2 agent(s), horizon 2, 5 check(s))" in capsys.readouterr().out
    assert cli_run(["plan", str(MEET)]) == 0
    out = capsys.readouterr().out
    assert "makespan = 2 (optimal)" in out and "meet: U, V at step 2" in out, out
    code = cli_run(["verify", str(MEET), "--out-dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "5 of 5 as expected" in out
    assert re.search(r"theorem2: violated: .*leaves meet of Ξ_0 unvisited", out), out
    bad = tmp_path / "bad.yaml"
    bad.write_text(_meet_text("  - {id: meet, at: [n2], kinds: [uav], count: 3}\n"), "utf-8")
    assert cli_run(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert re.search(rf"^{re.escape(str(bad))}:\d+:\d+: tasks\[0\]\.count: count 3", err, re.M), err


def test_map_and_viewer_show_the_count() -> None:
    m = load_scenario(MEET).mission
    assert "meet [uav; 2 together]" in scenario_dot(m)[0]
    (site,) = map_data(m, [])["sites"]
    assert site["count"] == 2
    plain = parse_scenario(_meet_text("  - {id: meet, at: [n2], kinds: [uav]}\n")).mission
    assert "count" not in map_data(plain, [])["sites"][0]  # a count-1 site's data as before
    assert "meet [uav]" in scenario_dot(plain)[0]
