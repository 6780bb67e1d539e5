"""Range links: the sync clauses ``{within: X, of: AGENT}`` and ``{within_hops: N, of: AGENT}``
(docs/scenario-format.md, docs/semantics.md "Range links").

- the format: every bad form is located, and the shipped JSON Schema accepts and refuses the
  same shapes as ``syncguard validate``;
- the executor's sync test against distances computed by hand (exact Euclidean distance
  with fractions, breadth-first search over the edge list: tests/support/sync_format.py);
- the planner (both back ends) against the exhaustive planner of ``tests/bruteforce_planner.py``
  on tiny missions with range links;
- ``validate`` and ``verify`` on a tiny scenario with verdicts justified by hand.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import test_planner_bruteforce
from bruteforce_planner import brute_force
from support.sync_format import (
    SCHEMA,
    ClauseFormat,
    assert_all_validate,
    assert_backends_agree,
    assert_in_sync_by_hand,
    assert_psi_by_hand,
    check_against_brute_force,
    hand_in_sync,
    initial_problem,
    verify_u_sync_and_replay,
)
from syncguard.cli.main import run as cli_run
from syncguard.executor import run as run_mission
from syncguard.model import (
    Agent,
    AgentState,
    AtRegion,
    Envelope,
    Graph,
    InRange,
    Mission,
    ModelError,
    PlannerConfig,
    TaskSite,
    WithAgent,
)
from syncguard.model.constraints import PlanningProblem, SyncRequirement
from syncguard.planner import Infeasible, Solution, SyncPlanner, solve
from syncguard.planner.cache import free_tail_agents
from syncguard.planner.explain import explanation
from syncguard.planner.store import problem_text
from syncguard.scenario import scenario_json_schema
from syncguard.views.scenario_map import scenario_dot
from syncguard.views.viewer import map_data
from test_planner_bruteforce import SEEDS, SETTINGS, random_problem

DATA = Path(__file__).parent / "data" / "range"


# -- random tiny missions with range links -----------------------------------------------------

METRES = (0.0, 0.5, 1.0, math.sqrt(2), 1.5, 2.0, 2.5, math.sqrt(5), 3.0)


def with_range_links(problem: PlanningProblem, seed: int) -> PlanningProblem:
    """``problem`` (of :func:`test_planner_bruteforce.random_problem`) with coordinates on
    every node, sync rules that mostly have range links, and a new Ψ."""
    rng = random.Random(seed ^ 0x5A5A5A5A)
    m = problem.mission
    g = m.graph
    coords = dict(g.coords)
    if not coords:  # integer or half coordinates, sometimes two nodes at one place
        coords = {v: (rng.randint(0, 6) / 2, rng.randint(0, 6) / 2) for v in g.nodes}
    graph = Graph(g.nodes, g.edges, coords, g.regions)
    names = m.agent_names
    sync: dict[str, tuple[AtRegion | WithAgent | InRange, ...]] = {}
    for name in names:
        others = [o for o in names if o != name]
        if not others or rng.random() < 0.25:
            if name in m.sync:
                sync[name] = m.sync[name]
            continue
        clauses: list[AtRegion | WithAgent | InRange] = []
        for _ in range(rng.choice([1, 1, 1, 2])):
            other = rng.choice(others)
            if rng.random() < 0.5:
                clauses.append(InRange(other, metres=rng.choice(METRES)))
            else:
                clauses.append(InRange(other, hops=rng.choice([0, 1, 1, 2, 3])))
        if rng.random() < 0.3:
            clauses.append(AtRegion("R", g.regions["R"]))
        if rng.random() < 0.15:
            clauses.append(WithAgent(rng.choice(others)))
        rng.shuffle(clauses)
        sync[name] = tuple(clauses)
    mission = Mission(
        "random-range",
        m.horizon,
        graph,
        m.agents,
        sync,
        m.tasks,
        planner=m.planner,
    )
    ruled = [n for n in names if n in sync]
    psi = []
    for _ in range(rng.choice([1, 1, 2, 3]) if ruled else 0):
        psi.append(SyncRequirement(rng.choice(ruled), rng.randint(problem.step, m.horizon)))
    return dataclasses.replace(problem, mission=mission, sync=tuple(psi))


def range_problem(seed: int, objective: str = "makespan") -> PlanningProblem:
    return with_range_links(random_problem(seed, objective), seed)


# -- the model and the executor's sync test ----------------------------------------------------


def test_in_range_needs_exactly_one_of_metres_and_hops() -> None:
    with pytest.raises(ModelError, match="exactly one"):
        InRange("B")
    with pytest.raises(ModelError, match="exactly one"):
        InRange("B", metres=1.0, hops=1)
    with pytest.raises(ModelError, match="finite"):
        InRange("B", metres=math.inf)
    with pytest.raises(ModelError, match=">= 0"):
        InRange("B", hops=-1)
    assert InRange("B", metres=2.0).describe() == "within 2 m of B"
    assert InRange("B", metres=2.5).describe() == "within 2.5 m of B"
    assert InRange("B", hops=1).describe() == "within 1 hop of B"
    assert InRange("B", hops=3).describe() == "within 3 hops of B"


def _pair(sync: dict[str, tuple[Any, ...]], coords: dict[str, tuple[float, float]] | None = None):
    nodes = ("a", "b", "c")
    g = Graph(nodes, (("a", "b"), ("b", "c")), coords or {}, {})
    agents = (Agent("A", "uav", "a", frozenset(nodes)), Agent("B", "ugv", "c", frozenset(nodes)))
    return Mission("pair", 2, g, agents, sync)


def test_mission_refuses_bad_range_links() -> None:
    with pytest.raises(ModelError, match="bad partner"):
        _pair({"A": (InRange("A", hops=1),)})
    with pytest.raises(ModelError, match="bad partner"):
        _pair({"A": (InRange("C", hops=1),)})
    with pytest.raises(ModelError, match="needs coordinates"):
        _pair({"A": (InRange("B", metres=1.0),)})
    # hops need no coordinates
    _pair({"A": (InRange("B", hops=1),)})


def test_hops_are_counted_on_the_whole_graph() -> None:
    # A may only be on a and c (b is not A's), yet a and c are 2 hops apart through b.
    nodes = ("a", "b", "c")
    g = Graph(nodes, (("a", "b"), ("b", "c")))
    agents = (
        Agent("A", "uav", "a", frozenset({"a", "c"})),
        Agent("B", "ugv", "c", frozenset(nodes)),
    )
    m = Mission("whole", 2, g, agents, {"A": (InRange("B", hops=2),)})
    assert m.in_sync("A", (AgentState("a"), AgentState("c")))
    m1 = Mission("whole", 2, g, agents, {"A": (InRange("B", hops=1),)})
    assert not m1.in_sync("A", (AgentState("a"), AgentState("c")))
    assert m1.in_sync("A", (AgentState("a"), AgentState("b")))
    # within_hops: 0 is with:
    m0 = Mission("whole", 2, g, agents, {"A": (InRange("B", hops=0),)})
    for u in ("a", "c"):
        for v in nodes:
            joint = (AgentState(u), AgentState(v))
            assert m0.in_sync("A", joint) == (u == v)


def test_metres_boundary_is_inclusive() -> None:
    coords = {"a": (0.0, 0.0), "b": (3.0, 0.0), "c": (3.0, 4.0)}
    m = _pair({"A": (InRange("B", metres=5.0),)}, coords)
    assert m.in_sync("A", (AgentState("a"), AgentState("c")))  # exactly 5
    m = _pair({"A": (InRange("B", metres=4.999),)}, coords)
    assert not m.in_sync("A", (AgentState("a"), AgentState("c")))
    assert m.in_sync("A", (AgentState("a"), AgentState("b")))
    # a range link is one-way: B has no rule, so B is always in sync; A's link is A's only
    assert m.always_in_sync("B")


def _random_mission(seed: int) -> Mission:
    return range_problem(seed).mission


@settings(SETTINGS, max_examples=400)
@given(SEEDS, st.randoms(use_true_random=False))
def test_in_sync_agrees_with_distances_by_hand(seed: int, rng: random.Random) -> None:
    assert_in_sync_by_hand(_random_mission(seed), rng, hand_in_sync)


COORDINATE = st.one_of(
    st.integers(-5, 5).map(float),
    st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False),
    st.floats(-1e-3, 1e-3, allow_nan=False, allow_infinity=False),
)


@settings(SETTINGS, max_examples=300)
@given(
    st.lists(st.tuples(COORDINATE, COORDINATE), min_size=1, max_size=25),
    st.one_of(
        st.sampled_from(METRES),
        st.floats(0, 2e9, allow_nan=False),
        st.floats(0, 1e-2, allow_nan=False),
    ),
)
def test_nodes_in_metres_agree_with_every_pair(
    points: list[tuple[float, float]], metres: float
) -> None:
    # the cells Mission.reach scans never leave a node out (nor add one), at every scale
    nodes = tuple(f"v{i}" for i in range(len(points)))
    coords = dict(zip(nodes, points, strict=True))
    g = Graph(nodes, (), coords, {})
    agents = (
        Agent("A", "uav", nodes[0], frozenset(nodes)),
        Agent("B", "uav", nodes[0], frozenset(nodes)),
    )
    clause = InRange("B", metres=metres)
    m = Mission("points", 1, g, agents, {"A": (clause,)})
    for u in nodes:
        expected = {v for v in nodes if math.dist(coords[u], coords[v]) <= metres}
        assert m.reach(clause, u) == expected
        assert all(m.in_range(clause, u, v) == (v in expected) for v in nodes)


@settings(SETTINGS, max_examples=80)
@given(SEEDS, st.sampled_from(["alg1", "alg3"]))
def test_runs_sync_on_the_realized_joint_state(seed: int, algorithm: str) -> None:
    # the executor's `synced` at every step is exactly the agents in X_sync on the realized
    # joint state (less the lost ones), and every replan keeps Φ and Ψ (the checks of
    # test_planner_bruteforce._check_run, with the hand-made sync test)
    rng = random.Random(seed)
    mission = _random_mission(seed)
    mission = dataclasses.replace(
        mission,
        planner=PlannerConfig(algorithm=algorithm),  # type: ignore[arg-type]
        envelope=Envelope(mission.agent_names, 1, mission.horizon, 1, 0, 1),
    )
    test_planner_bruteforce.check_run_and_one_disturbance(mission, rng)


# -- the planner against the exhaustive search -------------------------------------------------


def _against_brute_force(problem: PlanningProblem, backend: str) -> None:
    result = check_against_brute_force(problem, backend)
    if isinstance(result, Solution):
        assert_psi_by_hand(problem, result, hand_in_sync)  # Ψ by hand too


@settings(SETTINGS, max_examples=800)
@given(SEEDS)
def test_makespan_with_range_links_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(range_problem(seed, "makespan"), "z3")


@settings(SETTINGS, max_examples=300)
@given(SEEDS)
def test_energy_with_range_links_agrees_with_brute_force(seed: int) -> None:
    _against_brute_force(range_problem(seed, "energy"), "z3")


@settings(SETTINGS, max_examples=250)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_cadical_with_range_links_agrees_with_brute_force(seed: int, objective: str) -> None:
    problem = range_problem(seed, objective)
    _against_brute_force(problem, "cadical")
    assert_backends_agree(problem)


def test_some_random_problems_are_decided_by_range_links() -> None:
    # the random missions are not all trivial: Ψ with a range link rules plans out, some
    # problems are infeasible, and both metres and hops occur
    infeasible = 0
    kinds = set()
    for seed in range(200):
        problem = range_problem(seed)
        for rule in problem.mission.sync.values():
            kinds |= {
                "metres" if c.metres is not None else "hops" for c in rule if isinstance(c, InRange)
            }
        if problem.sync and not brute_force(problem).feasible:
            infeasible += 1
    assert kinds == {"metres", "hops"}
    assert infeasible >= 5


# -- a hand-made mission: the planner, the explanation, the cache key ----------------------------

LINE = ("n0", "n1", "n2", "n3", "n4")
LINE_EDGES = (("n0", "n1"), ("n1", "n2"), ("n2", "n3"), ("n3", "n4"))


def _station(clause: InRange, horizon: int = 6) -> Mission:
    """Line n0–n4 at x = 0..4; a station G fixed on n2; U (free) in sync within range of G;
    a uav site at each end."""
    coords = {v: (float(i), 0.0) for i, v in enumerate(LINE)}
    g = Graph(LINE, LINE_EDGES, coords, {"mid": frozenset({"n2"})})
    agents = (
        Agent("G", "station", "n2", frozenset({"n2"})),
        Agent("U", "uav", "n2", frozenset(LINE)),
    )
    sites = (
        TaskSite("west", frozenset({"n0"}), frozenset({"uav"})),
        TaskSite("east", frozenset({"n4"}), frozenset({"uav"})),
    )
    return Mission("station", horizon, g, agents, {"U": (clause,)}, sites)


def test_range_requirement_shapes_the_plan() -> None:
    # From n2, visiting both ends (2 and 4 hops away, 4 apart) by H = 6 takes every step:
    # n2 n1 n0 n1 n2 n3 n4 or n2 n3 n4 n3 n2 n1 n0, with U on an end at step 2.
    # Within 1 m (= 1 hop here: n1, n2, n3): Ψ at steps 1 and 4 is met by the first plan
    # (makespan 6); Ψ at step 2 is not met by either (infeasible, the sync requirement named).
    # Within 2 m (= 2 hops) every node of the line but n4 is in range: Ψ at 2 is met again.
    for near, far in (
        (InRange("G", metres=1.0), InRange("G", metres=2.0)),
        (InRange("G", hops=1), InRange("G", hops=2)),
    ):
        m = _station(near)
        psi = (SyncRequirement("U", 1), SyncRequirement("U", 4))
        problem = PlanningProblem(m, 0, m.initial_state(), m.tasks, (), psi)
        result = solve(problem)
        assert isinstance(result, Solution) and result.value == 6
        assert [result.plan.project("U").at(s).node for s in (1, 4)] == ["n1", "n2"]
        at2 = PlanningProblem(m, 0, m.initial_state(), m.tasks, (), (SyncRequirement("U", 2),))
        assert not brute_force(at2).feasible
        infeasible = solve(at2)
        assert isinstance(infeasible, Infeasible)
        assert "sync of U at step 2" in infeasible.conflict
        m2 = _station(far)
        wider = dataclasses.replace(at2, mission=m2)
        found = solve(wider)
        assert isinstance(found, Solution) and found.value == 6
        assert found.plan.project("U").at(2).node == "n0"


def test_unreachable_range_is_explained() -> None:
    # U at n0 at step 0 must be within 1 hop of G (on n2) at step 1: it reaches n1 at most,
    # which is 1 hop from n2, so that is feasible; at 0 hops (= with) it is not.
    m = _station(InRange("G", hops=0))
    problem = PlanningProblem(
        m, 0, (AgentState("n2"), AgentState("n0")), (), (), (SyncRequirement("U", 1),)
    )
    result = solve(problem)
    assert isinstance(result, Infeasible)
    text = explanation(problem, result.conflict)
    assert "U at n0 cannot come within 0 hops of G (at n2) by step 1" in text, text
    m1 = _station(InRange("G", hops=1))
    ok = dataclasses.replace(problem, mission=m1)
    assert isinstance(solve(ok), Solution)


def test_free_tails_see_range_partners() -> None:
    # G is always in sync and undisturbed: its later plan is a free tail only while no range
    # link reads where it is.
    m = _station(InRange("G", hops=1))
    assert "G" not in free_tail_agents(m)
    covered = dataclasses.replace(
        m, sync={"U": (InRange("G", hops=1), AtRegion("all", frozenset(LINE)))}
    )
    assert "G" in free_tail_agents(covered)


def test_planner_store_key_reads_coordinates_of_metre_links() -> None:
    a = _station(InRange("G", metres=1.0))
    moved = Graph(
        LINE, LINE_EDGES, {v: (2.0 * i, 0.0) for i, v in enumerate(LINE)}, a.graph.regions
    )
    b = dataclasses.replace(a, graph=moved)
    assert problem_text(initial_problem(a)) != problem_text(initial_problem(b))
    # hops do not read coordinates: the key of a hop link is what it was without them
    h = _station(InRange("G", hops=1))
    hb = dataclasses.replace(h, graph=moved)
    assert problem_text(initial_problem(h)) == problem_text(initial_problem(hb))


def test_viewer_describes_the_link() -> None:
    m = _station(InRange("G", hops=2))
    sync = map_data(m, [])["sync"]
    assert sync["U"] == {
        "nodes": [],
        "regions": [],
        "with": [],
        "range": [{"of": "G", "metres": None, "hops": 2, "text": "within 2 hops of G"}],
    }


def test_runs_of_random_range_missions_check_something() -> None:
    # the property test above is not vacuous: over a few seeds, replans with out-of-sync
    # agents happen, and range links put agents in sync at steps after 0
    checked = 0
    synced_later = 0
    for seed in range(40):
        mission = _random_mission(seed)
        ranged = {n for n, r in mission.sync.items() if any(isinstance(c, InRange) for c in r)}
        base = run_mission(mission, SyncPlanner(mission), [])
        checked += test_planner_bruteforce._check_run(mission, base)
        synced_later += sum(len(ranged & set(rec.synced)) for rec in base.records[1:])
    assert checked > 0
    assert synced_later > 0


def test_scenario_map_draws_the_link() -> None:
    m = _station(InRange("G", metres=1.5))
    m = dataclasses.replace(m, agents=(m.agents[0], dataclasses.replace(m.agents[1], start="n0")))
    dot, _ = scenario_dot(m)
    assert '"n0" -- "n2" [style="dashed"' in dot
    assert "range link (dashed): U within 1.5 m of G" in dot
    assert "in sync when together" not in dot


# -- the format ------------------------------------------------------------------------------

FORMAT = ClauseFormat("range")


GOOD = {
    "{within: 2, of: ground}": InRange("ground", metres=2.0),
    "{within: 0, of: ground}": InRange("ground", metres=0.0),
    "{within: 1.5, of: ground}": InRange("ground", metres=1.5),
    "{within: 2000000000, of: ground}": InRange("ground", metres=2e9),
    "{within_hops: 0, of: ground}": InRange("ground", hops=0),
    "{within_hops: 3, of: ground}": InRange("ground", hops=3),
    "{within_hops: 250000, of: ground}": InRange("ground", hops=250000),
    "{of: ground, within_hops: 1}": InRange("ground", hops=1),
}


@pytest.mark.parametrize("clause", list(GOOD))
def test_good_range_clauses_load(clause: str) -> None:
    mission = FORMAT.load(clause).mission
    assert mission.sync["uav1"] == (GOOD[clause],)


def test_range_links_mix_with_other_clauses() -> None:
    text = FORMAT.base.replace(
        "uav1: [CLAUSE]",
        "uav1: [{at: base}, {with: ground}, {within: 1, of: ground}, {within_hops: 2, of: ground}]",
    )
    rule = FORMAT.parse(text).mission.sync["uav1"]
    assert rule == (
        AtRegion("base", frozenset({"n0"})),
        WithAgent("ground"),
        InRange("ground", metres=1.0),
        InRange("ground", hops=2),
    )


# (clause, column of the problem, field, message fragment); the clause starts at column 10
BAD = [
    ("{within: 2}", 10, "sync.uav1[0]", "a range link needs of: AGENT"),
    ("{within_hops: 1}", 10, "sync.uav1[0]", "a range link needs of: AGENT"),
    ("{of: ground}", 10, "sync.uav1[0]", "of: names the partner of a range link"),
    (
        "{within: 2, within_hops: 1, of: ground}",
        10,
        "sync.uav1[0]",
        "one of within (metres) or within_hops, not both",
    ),
    (
        "{at: base, within: 1, of: ground}",
        10,
        "sync.uav1[0]",
        "exactly one of at, with or a range link",
    ),
    (
        "{with: ground, within_hops: 1, of: ground}",
        10,
        "sync.uav1[0]",
        "not with and within_hops (write two clauses)",
    ),
    ("{with: ground, of: ground}", 29, "sync.uav1[0].of", "at and with take no of"),
    ("{at: base, of: ground}", 25, "sync.uav1[0].of", "at and with take no of"),
    ("{within: -1, of: ground}", 19, "sync.uav1[0].within", "must be >= 0, not -1"),
    ("{within: .inf, of: ground}", 19, "sync.uav1[0].within", "must be a finite number, not .inf"),
    ("{within: .nan, of: ground}", 19, "sync.uav1[0].within", "must be a finite number, not .nan"),
    (
        "{within: 2000000001, of: ground}",
        19,
        "sync.uav1[0].within",
        "must be <= 2000000000, not 2000000001",
    ),
    ("{within: true, of: ground}", 19, "sync.uav1[0].within", "must be a number"),
    ("{within: '1', of: ground}", 19, "sync.uav1[0].within", "must be a number, not a string"),
    ("{within_hops: 1.5, of: ground}", 24, "sync.uav1[0].within_hops", "must be an integer"),
    ("{within_hops: -1, of: ground}", 24, "sync.uav1[0].within_hops", "must be >= 0, not -1"),
    (
        "{within_hops: 250001, of: ground}",
        24,
        "sync.uav1[0].within_hops",
        "must be <= 250000, not 250001",
    ),
    ("{within: 1, of: uav1}", 26, "sync.uav1[0].of", "an agent is always in range of itself"),
    (
        "{within: 1, of: grund}",
        26,
        "sync.uav1[0].of",
        "unknown agent 'grund' (did you mean 'ground'?)",
    ),
    ("{within: 1, of: 3}", 26, "sync.uav1[0].of", "must be a string"),
    ("{within: 1, of: ground, by: 2}", 34, "sync.uav1[0].by", "unknown key 'by'"),
    ("{}", 10, "sync.uav1[0]", "a clause needs at: REGION, with: AGENT or a range link"),
]


@pytest.mark.parametrize(("clause", "column", "field", "fragment"), BAD, ids=[b[0] for b in BAD])
def test_bad_range_clause_is_located(clause: str, column: int, field: str, fragment: str) -> None:
    FORMAT.assert_located(clause, column, field, fragment)


def test_bad_range_clause_through_the_cli(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    FORMAT.assert_validate_refuses(
        tmp_path,
        capsys,
        "{within: 1, of: grund}",
        "13:26: sync.uav1[0].of: unknown agent 'grund' (did you mean 'ground'?)",
    )


# The JSON Schema cannot know names or infinities: it is compared on shapes that parse as JSON
# and name the existing agent `ground`.
SHAPES: list[dict[str, Any]] = [
    {"within": 2, "of": "ground"},
    {"within": 0, "of": "ground"},
    {"within": 1.5, "of": "ground"},
    {"within": 2_000_000_000, "of": "ground"},
    {"within": 2_000_000_001, "of": "ground"},
    {"within": -0.5, "of": "ground"},
    {"within": True, "of": "ground"},
    {"within": "1", "of": "ground"},
    {"within": None, "of": "ground"},
    {"within_hops": 0, "of": "ground"},
    {"within_hops": 250_000, "of": "ground"},
    {"within_hops": 250_001, "of": "ground"},
    {"within_hops": -1, "of": "ground"},
    {"within_hops": 1.5, "of": "ground"},
    {"within_hops": False, "of": "ground"},
    {"within": 2},
    {"within_hops": 2},
    {"of": "ground"},
    {"within": 1, "within_hops": 1, "of": "ground"},
    {"at": "base", "within": 1, "of": "ground"},
    {"with": "ground", "within_hops": 1, "of": "ground"},
    {"with": "ground", "of": "ground"},
    {"at": "base", "of": "ground"},
    {"at": "base", "with": "ground"},
    {"at": "base"},
    {"with": "ground"},
    {"within": 1, "of": "ground", "by": 2},
    {"within": 1, "of": ""},
    {"within": 1, "of": 3},
    {"within": 1, "of": None},
    {"within_hops": None, "of": "ground"},
    {"at": None},
    {"at": "base", "with": None},
    {"with": "ground", "within": None},
    {"within": 1, "of": "ground", "at": None},
    {},
]


@pytest.mark.parametrize("clause", SHAPES, ids=[json.dumps(s) for s in SHAPES])
def test_json_schema_agrees_with_validate(clause: dict[str, Any]) -> None:
    FORMAT.assert_schema_agrees_with_validate(clause)


def test_shipped_schema_is_the_generated_one() -> None:
    assert scenario_json_schema() == SCHEMA


# -- end to end ------------------------------------------------------------------------------


def test_validate_range_scenarios(capsys: pytest.CaptureFixture[str]) -> None:
    assert_all_validate(DATA, capsys)


def test_verify_line_hops(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """tests/data/range/line_hops.yaml, by hand.

    Line n0..n4, H = 6; station G fixed on n2; U (no energy) starts on n2 and is in sync within
    1 hop of G, i.e. on n1, n2 or n3. Sites: west (n0) and east (n4), uav only. The ends are 2
    and 4 hops apart from n2 and 4 from each other, so the least makespan is 2 + 4 = 6, and the
    canonical plan (least node sequence first) goes west first: n2 n1 n0 n1 n2 n3 n4. Its sync
    steps are 0, 1, 3, 4, 5 (n0 at 2 and n4 at 6 are 2 hops from n2).

    - plan: τ^0 exists (above) — holds.
    - theorem1: the undisturbed Alg. 1 run follows τ^0 and visits both sites by H — holds.
    - sync of U from 0: k* = 1. The envelope (U, steps 1..3, radius 1) may only disturb U at
      κ = 1 = k* within [0, k*], and a disturbance at k* is never 0-step recoverable, so those
      runs fail the hypothesis; the others (undisturbed, or disturbed at 2 or 3) have U on n1
      at step 1, 1 hop from n2: in sync — holds.
    - the same with assume: none: U pushed at step 1 from n1 to n0 (radius 1) is 2 hops from
      G at k* = 1: not in sync — violated.
    """
    path = DATA / "line_hops.yaml"
    plan_code = cli_run(["plan", str(path)])
    out = capsys.readouterr().out
    assert plan_code == 0
    assert "makespan = 6" in out
    u_column = [line.split()[2] for line in out.splitlines()[2:9]]
    assert u_column == ["n2*", "n1*", "n0", "n1*", "n2*", "n3*", "n4"]
    replayed = verify_u_sync_and_replay(path, tmp_path, capsys)
    assert "U is not in sync at k* = 1 (it is at n0)" in replayed


def test_verify_metres_scenario(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """tests/data/range/line_range.yaml, by hand.

    Line n0..n4 at x = 0..4, H = 6; G fixed on n0; U starts on n1 and is in sync within 2 m
    of G: on n0, n1 or n2. The site is n4, 3 hops away: τ^0 is n1 n2 n3 n4 n4 n4 n4 (makespan 3),
    in sync at steps 0 and 1 (n2 is exactly 2 m from n0: the bound is inclusive).

    - plan and theorem1 hold (the plan exists; undisturbed, U reaches n4 at step 3).
    - sync of U from 0: k* = 1; a disturbance of U (steps 1..3) inside [0, k*] is at k* itself,
      never 0-step recoverable, so those runs fail the hypothesis; in the others U is on n2 at
      step 1, in range — holds.
    """
    path = DATA / "line_range.yaml"
    assert cli_run(["plan", str(path)]) == 0
    out = capsys.readouterr().out
    assert "makespan = 3" in out
    assert "U: 0, 1" in out  # the sync steps of τ^0
    code = cli_run(["verify", "--jobs", "1", "--out-dir", str(tmp_path), str(path)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "3 holds, 0 violated; 3 of 3 as expected" in out
