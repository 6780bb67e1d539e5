"""Helpers shared by the tests of sync clauses and sites (tests/test_range_sync.py,
tests/test_relay_sync.py, tests/test_collaborative_sites.py):

- distances and the sync test by hand (exact Euclidean distance with fractions, breadth-first
  search over the edge list), with no model code;
- :class:`ClauseFormat`: a tiny scenario whose one sync clause is the one under test, and the
  checks of the format on it (located problems, the JSON Schema against ``validate``, the
  command line);
- the planner against the exhaustive planner of ``tests/bruteforce_planner.py``, and the two
  back ends against each other;
- ``validate`` and ``verify`` end to end.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import random
from collections import deque
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml

from bruteforce_planner import Joint, brute_force, to_joint
from syncguard.cli.main import run as cli_run
from syncguard.model import AgentState, AtRegion, Mission, ScenarioError, WithAgent
from syncguard.model.constraints import PlanningProblem, check_solution
from syncguard.planner import Infeasible, Solution, Unknown, solve
from syncguard.scenario import Scenario, parse_scenario

SCHEMA: dict[str, Any] = json.loads(
    (Path(__file__).parents[2] / "src/syncguard/schemas/scenario.schema.json").read_text("utf-8")
)


# -- distances by hand ---------------------------------------------------------------------------


def exact_within(a: tuple[float, float], b: tuple[float, float], metres: float) -> bool:
    """``|a − b| <= metres`` in exact rational arithmetic."""
    dx = Fraction(a[0]) - Fraction(b[0])
    dy = Fraction(a[1]) - Fraction(b[1])
    return dx * dx + dy * dy <= Fraction(metres) ** 2


def hops_between(nodes: tuple[str, ...], edges: tuple[tuple[str, str], ...], a: str, b: str) -> int:
    """Shortest path length between ``a`` and ``b`` over the edge list (``-1``: none)."""
    adjacent: dict[str, list[str]] = {v: [] for v in nodes}
    for x, y in edges:
        adjacent[x].append(y)
        adjacent[y].append(x)
    seen = {a: 0}
    queue = deque([a])
    while queue:
        v = queue.popleft()
        if v == b:
            return seen[v]
        for u in adjacent[v]:
            if u not in seen:
                seen[u] = seen[v] + 1
                queue.append(u)
    return -1


def hand_in_sync(mission: Mission, agent: str, joint: Joint) -> bool:
    """``X^agent_sync`` from the raw mission data (no model code): at, with and range links."""
    names = [a.name for a in mission.agents]
    rule = mission.sync.get(agent, ())
    if not rule:
        return True
    node = joint[names.index(agent)][0]
    g = mission.graph
    for clause in rule:
        if isinstance(clause, AtRegion):
            if node in clause.nodes:
                return True
            continue
        other = joint[names.index(clause.agent)][0]
        if isinstance(clause, WithAgent):
            if other == node:
                return True
        elif clause.metres is not None:
            if exact_within(g.coords[node], g.coords[other], clause.metres):
                return True
        else:
            assert clause.hops is not None
            d = hops_between(g.nodes, g.edges, node, other)
            if 0 <= d <= clause.hops:
                return True
    return False


HandSync = Callable[[Mission, str, Joint], bool]


def assert_in_sync_by_hand(mission: Mission, rng: random.Random, hand: HandSync) -> None:
    """``Mission.in_sync`` agrees with ``hand`` for every agent on 20 random joint states."""
    nodes = mission.graph.nodes
    for _ in range(20):
        joint = tuple(AgentState(rng.choice(nodes)) for _ in mission.agents)
        for name in mission.agent_names:
            assert mission.in_sync(name, joint) == hand(mission, name, to_joint(joint)), (
                name,
                joint,
            )


# -- the format ------------------------------------------------------------------------------

_BASE = """\
format: syncguard/1
name: NAME
horizon: 4
graph:
  nodes: {n0: [0, 0], n1: [1, 0], n2: [2, 0]}
  edges: [[n0, n1], [n1, n2]]
  regions:
    base: [n0]
agents:
  ground: {kind: ugv, start: n0, nodes: base}
  uav1: {kind: uav, start: n1}
sync:
  uav1: [CLAUSE]
"""
CLAUSE_LINE = 13  # the line of `uav1: [CLAUSE]`


@dataclasses.dataclass(frozen=True)
class ClauseFormat:
    """A tiny scenario ``name`` (nodes n0..n2, region ``base`` = {n0}, agents ``ground`` and
    ``uav1``) whose one sync clause, ``uav1``'s, is the text put in place of ``CLAUSE``."""

    name: str

    @property
    def base(self) -> str:
        return _BASE.replace("NAME", self.name)

    def text(self, clause: str) -> str:
        return self.base.replace("CLAUSE", clause)

    def parse(self, text: str) -> Scenario:
        return parse_scenario(text, f"{self.name}.yaml")

    def load(self, clause: str) -> Scenario:
        return self.parse(self.text(clause))

    def problems(self, clause: str) -> list[tuple[int, int, str, str]]:
        with pytest.raises(ScenarioError) as info:
            self.load(clause)
        return [(p.line, p.column, p.field, p.message) for p in info.value.problems]

    def assert_located(self, clause: str, column: int, field: str, fragment: str) -> None:
        """The clause is refused with a problem at (CLAUSE_LINE, column) on ``field`` whose
        message has ``fragment``, and every problem has a location."""
        problems = self.problems(clause)
        assert any(
            (line, col, f) == (CLAUSE_LINE, column, field) and fragment in message
            for line, col, f, message in problems
        ), problems
        assert all(line > 0 and col > 0 for line, col, _, _ in problems)

    def document(self, clause: dict[str, Any]) -> dict[str, Any]:
        doc = copy.deepcopy(yaml.safe_load(self.base.replace("CLAUSE", "{}")))
        doc["sync"]["uav1"] = [clause]
        return doc

    def assert_schema_agrees_with_validate(self, clause: dict[str, Any]) -> None:
        doc = self.document(clause)
        try:
            parse_scenario(json.dumps(doc), f"{self.name}.json")  # JSON is YAML
            validated = True
        except ScenarioError:
            validated = False
        try:
            jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
            schema_ok = True
        except jsonschema.ValidationError:
            schema_ok = False
        assert schema_ok == validated

    def assert_validate_refuses(
        self, tmp_path: Path, capsys: pytest.CaptureFixture[str], clause: str, located: str
    ) -> None:
        """``syncguard validate`` exits 2 on the scenario with ``clause``, and its error has
        ``PATH:located``."""
        path = tmp_path / "bad.yaml"
        path.write_text(self.text(clause), encoding="utf-8")
        assert cli_run(["validate", str(path)]) == 2
        err = capsys.readouterr().err
        assert f"{path}:{located}" in err


# -- the planner against the exhaustive search -------------------------------------------------


def check_against_brute_force(problem: PlanningProblem, backend: str) -> Solution | Infeasible:
    """The planner on ``backend`` agrees with the exhaustive planner: infeasible with a real
    conflict (the named groups alone are infeasible), or an optimal plan that meets Φ and Ψ
    (through ``Mission.in_sync``) with the least makespan or energy. Returns its answer."""
    expected = brute_force(problem)
    result = solve(problem, backend=backend)
    assert not isinstance(result, Unknown), result
    if not expected.feasible:
        assert isinstance(result, Infeasible), "the solver found a plan the brute force has not"
        named = set(result.conflict)  # a real conflict: the named groups alone are infeasible
        core = dataclasses.replace(
            problem,
            sites=tuple(x for x in problem.sites if f"site {x.id}" in named),
            frozen=tuple(x for x in problem.frozen if x.label() in named),
            sync=tuple(x for x in problem.sync if x.label() in named),
        )
        assert not brute_force(core).feasible, f"{result.conflict} is not a conflict"
        return result
    assert isinstance(result, Solution), f"brute force finds a plan (makespan {expected.makespan})"
    check_solution(problem, result.plan)  # Ψ through Mission.in_sync
    assert result.optimal
    if problem.objective == "makespan":
        assert result.value == expected.makespan
    else:
        assert result.value == expected.energy
    return result


def assert_psi_by_hand(problem: PlanningProblem, solution: Solution, hand: HandSync) -> None:
    """Every requirement of Ψ holds on ``solution`` by the hand-made sync test ``hand``."""
    for req in problem.sync:
        joint = to_joint(solution.plan.at(req.step))
        assert hand(problem.mission, req.agent, joint), req


def assert_backends_agree(problem: PlanningProblem) -> None:
    """z3 and CaDiCaL give the same kind of answer, and the same (canonical) plan."""
    a, b = solve(problem, backend="z3"), solve(problem, backend="cadical")
    assert type(a) is type(b)
    if isinstance(a, Solution):
        assert isinstance(b, Solution) and a.plan == b.plan  # the canonical plan on both


def initial_problem(mission: Mission) -> PlanningProblem:
    """The planning problem of ``mission`` from step 0: its initial state and every site."""
    return PlanningProblem(mission, 0, mission.initial_state(), mission.tasks)


# -- end to end ------------------------------------------------------------------------------


def assert_all_validate(directory: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``syncguard validate`` accepts every scenario of ``directory`` (there are some)."""
    paths = sorted(directory.glob("*.yaml"))
    assert paths
    assert cli_run(["validate", *map(str, paths)]) == 0
    out = capsys.readouterr().out
    for path in paths:
        assert f"{path}: ok" in out


def verify_u_sync_and_replay(path: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> str:
    """``verify`` on ``path`` (JSON report): plan, theorem1 and the sync of U hold, the sync of
    U with ``assume: none`` is violated, all as expected, with one trace, which replays.
    Returns the output of the replay."""
    code = cli_run(
        ["verify", "--jobs", "1", "--format", "json", "--out-dir", str(tmp_path), str(path)]
    )
    report = json.loads(capsys.readouterr().out)
    verdicts = [(c["property"], c["status"], c["expect"]) for c in report]
    assert verdicts == [
        ("plan", "holds", "holds"),
        ("theorem1", "holds", "holds"),
        ("sync agent=U", "holds", "holds"),
        ("sync agent=U assume=none", "violated", "violated"),
    ], verdicts
    assert code == 0  # every verdict as expected
    traces = list(tmp_path.glob("*.trace.json"))
    assert len(traces) == 1
    assert cli_run(["trace", "replay", str(traces[0])]) == 0
    return capsys.readouterr().out
