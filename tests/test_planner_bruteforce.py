"""The planner 𝒪 against an exhaustive search written from docs/design.md §2/§4 alone
(``tests/bruteforce_planner.py``), plus example-based checks of Algorithms 1 and 3
(Φ, Ψ construction) and of the explanation of infeasible problems."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bruteforce_planner import (
    Model,
    as_states,
    brute_force,
    plan_cost,
    random_trajectory,
    to_joint,
)
from syncguard.executor import Run, run
from syncguard.model import (
    Agent,
    AgentPlan,
    AgentState,
    AtRegion,
    DisturbanceEvent,
    Energy,
    Envelope,
    Graph,
    JointPlan,
    Mission,
    PlannerConfig,
    PlanRequest,
    Recharge,
    TaskSite,
    WithAgent,
    envelope_events,
)
from syncguard.model.constraints import (
    FrozenPrefix,
    PlanningProblem,
    SyncRequirement,
    check_solution,
    energy_spent,
    makespan,
)
from syncguard.planner import Infeasible, Solution, SyncPlanner, Unknown, planning_problem, solve
from syncguard.scenario import load_scenario

# -- random tiny scenarios ---------------------------------------------------------------------


def random_graph(rng: random.Random) -> Graph:
    """A small grid, or a random connected graph (random tree plus extra edges), with a
    region ``R``; node names are sometimes shuffled relative to the node order."""
    if rng.random() < 0.4:
        w, h = rng.choice([(1, 2), (2, 2), (1, 3), (2, 3), (3, 2), (3, 3), (1, 4), (2, 4)])
        g = Graph.grid(w, h)
        nodes, edges = g.nodes, g.edges
    else:
        n = rng.randint(2, 9)
        nodes = tuple(f"v{i}" for i in range(n))
        if rng.random() < 0.3:
            nodes = tuple(rng.sample(nodes, n))
        edge_set = {(nodes[rng.randrange(i)], nodes[i]) for i in range(1, n)}
        for _ in range(rng.randint(0, 3)):
            a, b = rng.sample(nodes, 2)
            if (b, a) not in edge_set:
                edge_set.add((a, b))
        edges = tuple(sorted(edge_set))
    region = rng.sample(nodes, rng.randint(1, min(3, len(nodes))))
    return Graph(tuple(nodes), tuple(edges), {}, {"R": frozenset(region)})


KINDS = ("uav", "ugv")


def random_problem(seed: int, objective: str = "makespan") -> PlanningProblem:
    """A random tiny planning problem (docs/design.md §2 missions built in code, Φ and Ψ included).

    Drawn with :mod:`random` from one seed rather than with Hypothesis' own draws: those are
    biased towards the smallest values (horizon 1, one agent, no sites), and the seed
    reproduces a failure just as well.
    """
    rng = random.Random(seed)
    g = random_graph(rng)
    n_agents = rng.choice([1, 2, 2, 3, 3])
    # keep the joint state space small: three agents get a shorter horizon on bigger graphs
    max_h = 6 if n_agents < 3 or len(g.nodes) <= 6 else 5
    horizon = rng.randint(2, max_h) if rng.random() < 0.9 else 1
    names = [f"A{i}" for i in range(n_agents)]
    region = g.regions["R"]
    agents = []
    for name in names:
        kind = rng.choice(KINDS)
        nodes = frozenset(g.nodes)
        if rng.random() < 0.25:
            nodes = frozenset(rng.sample(g.nodes, rng.randint(1, len(g.nodes))))
        start = rng.choice(sorted(nodes))
        energy = None
        if rng.random() < 0.7:
            cap = rng.choice([0, 1, 2, 2, 3, 3, 4, 4])
            recharge = None
            if rng.random() < 0.5:
                others = [o for o in names if o != name]
                at = region if rng.random() < 0.6 else frozenset()
                with_ = sorted(rng.sample(others, rng.randint(0, len(others))))
                recharge = Recharge(
                    rate=rng.randint(0, 3),
                    at=at,
                    at_region="R" if at else None,
                    with_agents=tuple(with_),
                )
            energy = Energy(
                capacity=cap,
                initial=cap if rng.random() < 0.6 else rng.randint(0, cap),
                move_cost=rng.choice([0, 1, 1, 1, 2]),
                # a paid wait without recharge drains the battery long before H = 6: rare
                wait_cost=rng.choice([0, 1, 1, 2] if recharge or rng.random() < 0.1 else [0]),
                recharge=recharge,
            )
        agents.append(Agent(name, kind, start, nodes, energy))
    sync = {}
    for name in names:
        if rng.random() < 0.5:
            others = [o for o in names if o != name]
            clauses: list[AtRegion | WithAgent] = []
            if not others or rng.random() < 0.6:
                clauses.append(AtRegion("R", region))
            if others and (not clauses or rng.random() < 0.5):
                clauses.append(WithAgent(rng.choice(others)))
                if rng.random() < 0.05:
                    clauses.append(clauses[-1])  # a repeated clause is allowed
            sync[name] = tuple(clauses)
    sites = []
    for n in range(rng.choice([0, 1, 1, 2, 2, 3, 3])):
        # mostly away from the start nodes, so that visiting takes steps
        away = [v for v in g.nodes if v not in {a.start for a in agents}]
        pool = away if away and rng.random() < 0.8 else list(g.nodes)
        site_nodes = frozenset(rng.sample(pool, min(len(pool), rng.choice([1, 1, 2]))))
        kinds = rng.choice([None, None, None, frozenset({"uav"}), frozenset({"ugv"})])
        sites.append(TaskSite(f"s{n}", site_nodes, kinds))
    mission = Mission(
        "random",
        horizon,
        g,
        tuple(agents),
        sync,
        tuple(sites),
        planner=PlannerConfig(objective=objective),  # type: ignore[arg-type]
    )
    # the start: step 0 and the initial state, or a state reached by a random walk
    k = rng.randint(1, horizon - 1) if horizon > 1 and rng.random() < 0.3 else 0
    walk = random_trajectory(mission, to_joint(mission.initial_state()), k, rng)
    k = len(walk) - 1
    start = walk[-1]
    frozen = []
    if rng.random() < 0.5:
        # Φ: prefixes of one random valid joint trajectory from the start
        path = random_trajectory(mission, start, rng.randint(0, horizon - k), rng)
        for i, name in enumerate(names):
            if rng.random() < 0.6:
                offset = rng.randrange(len(path)) if rng.random() < 0.2 else 0
                end = rng.randint(offset, len(path) - 1)
                states = tuple(AgentState(*path[t][i]) for t in range(offset, end + 1))
                frozen.append(FrozenPrefix(name, k + offset, states))
    psi: list[SyncRequirement] = []
    ruled = [name for name in names if name in sync]
    for _ in range(rng.choice([0, 0, 1, 2])):
        # mostly agents with a sync rule; sometimes one without (Ψ is then trivially met);
        # a repeated requirement is allowed
        pool = ruled if ruled and rng.random() < 0.85 else names
        psi.append(SyncRequirement(rng.choice(pool), rng.randint(k, horizon)))
    return PlanningProblem(
        mission=mission,
        step=k,
        start=as_states(start),
        sites=tuple(sites),
        frozen=tuple(frozen),
        sync=tuple(psi),
        objective=objective,  # type: ignore[arg-type]
    )


SEEDS = st.integers(0, 2**63 - 1)


def _check_against_brute_force(problem: PlanningProblem) -> Solution | None:
    expected = brute_force(problem)
    result = solve(problem)
    assert not isinstance(result, Unknown), result
    if not expected.feasible:
        assert isinstance(result, Infeasible), (
            "solver found a plan the brute force says is impossible"
        )
        # the explanation is a real conflict: the named groups alone are already infeasible
        named = set(result.conflict)
        core = dataclasses.replace(
            problem,
            sites=tuple(x for x in problem.sites if f"site {x.id}" in named),
            frozen=tuple(x for x in problem.frozen if x.label() in named),
            sync=tuple(x for x in problem.sync if x.label() in named),
        )
        known = {f"site {x.id}" for x in core.sites} | {x.label() for x in core.frozen}
        assert named <= known | {x.label() for x in core.sync}, named
        assert not brute_force(core).feasible, f"{result.conflict} is not a conflict"
        return None
    assert isinstance(result, Solution), f"brute force finds a plan (makespan {expected.makespan})"
    check_solution(problem, result.plan)
    own_makespan, own_energy = plan_cost(problem, result.plan)  # independent re-check
    assert own_makespan == makespan(problem, result.plan)
    assert own_energy == energy_spent(problem.mission, result.plan)
    assert result.optimal
    if problem.objective == "makespan":
        assert result.value == own_makespan == expected.makespan
    else:
        assert result.value == own_energy == expected.energy
    return result


SETTINGS = settings(
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    database=None,
)


@settings(SETTINGS, max_examples=1200)
@given(SEEDS)
def test_makespan_agrees_with_brute_force(seed: int) -> None:
    problem = random_problem(seed, "makespan")
    _check_against_brute_force(problem)


@settings(SETTINGS, max_examples=800)
@given(SEEDS)
def test_energy_agrees_with_brute_force(seed: int) -> None:
    problem = random_problem(seed, "energy")
    _check_against_brute_force(problem)


@settings(SETTINGS, max_examples=250)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_solving_twice_gives_the_same_answer(seed: int, objective: str) -> None:
    problem = random_problem(seed, objective)
    first = solve(problem)
    second = solve(problem)
    assert type(first) is type(second)
    if isinstance(first, Solution):
        assert isinstance(second, Solution)
        assert first.plan == second.plan
        assert first.value == second.value
    elif isinstance(first, Infeasible):
        assert isinstance(second, Infeasible)
        assert first.conflict == second.conflict


# -- Algorithms 1 and 3: Φ and Ψ from a hand-built request -------------------------------------

LINE = ("n0", "n1", "n2", "n3", "n4")
LINE_EDGES = (("n0", "n1"), ("n1", "n2"), ("n2", "n3"), ("n3", "n4"))


def _depot_mission(algorithm: str) -> Mission:
    """Line n0–n4, depot {n2}, H = 6. G: ugv, no energy, no sync rule (always in sync).
    U: uav, C = 4, move 1, wait 0, recharge +2 per wait at the depot; in sync at the depot.
    One site ``east`` at n3."""
    g = Graph(LINE, LINE_EDGES, {}, {"depot": frozenset({"n2"})})
    agents = (
        Agent("G", "ugv", "n4", frozenset(LINE)),
        Agent(
            "U",
            "uav",
            "n2",
            frozenset(LINE),
            Energy(
                4, 4, move_cost=1, wait_cost=0, recharge=Recharge(2, frozenset({"n2"}), "depot")
            ),
        ),
    )
    return Mission(
        "depot",
        6,
        g,
        agents,
        {"U": (AtRegion("depot", frozenset({"n2"})),)},
        (TaskSite("east", frozenset({"n3"})),),
        planner=PlannerConfig(algorithm=algorithm),  # type: ignore[arg-type]
    )


def _aplan(start: int, *states: tuple[str, int | None]) -> AgentPlan:
    return AgentPlan(start, tuple(AgentState(n, e) for n, e in states))


# τ^0 for the depot mission. U: n2/4 → n1/3 → n0/2 → n1/1 → n2/0 → (wait at the depot:
# min(4, 0 + 2) = 2) n2/2 → n3/1. U is at the depot, hence in sync, at steps 0, 4 and 5.
U_PREV = _aplan(0, ("n2", 4), ("n1", 3), ("n0", 2), ("n1", 1), ("n2", 0), ("n2", 2), ("n3", 1))
G_PREV = _aplan(0, *[("n4", None)] * 7)


def _request(
    mission: Mission,
    k: int,
    previous: dict[str, AgentPlan],
    beliefs: dict[str, AgentPlan] | None = None,
    in_sync: frozenset[str] = frozenset({"G"}),
) -> PlanRequest:
    beliefs = beliefs or previous
    names = mission.agent_names
    prev = JointPlan(previous[names[0]].start, names, tuple(previous[a] for a in names))
    estimate = tuple(beliefs[a].at(k) for a in names)  # realized = believed here
    return PlanRequest(mission, k, estimate, in_sync, beliefs, prev, mission.tasks)


def _check_plan_meets(problem: PlanningProblem) -> JointPlan:
    result = solve(problem)
    assert isinstance(result, Solution), result
    check_solution(problem, result.plan)
    plan_cost(problem, result.plan)
    return result.plan


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_out_of_sync_agent_frozen_to_its_next_sync_step(algorithm: str) -> None:
    # At k = 2, U (at n0, not at the depot) is out of sync. The first step after 2 at which
    # τ^1 puts U in X_sync is k* = 4. Φ: U's believed states on [2, 4] = n0/2, n1/1, n2/0.
    # Ψ: Alg. 1 only at k* = 4; Alg. 3 at every later sync step of τ^1: 4 and 5 (not 6: n3).
    m = _depot_mission(algorithm)
    problem = planning_problem(_request(m, 2, {"G": G_PREV, "U": U_PREV}))
    assert problem.step == 2
    assert problem.start == (AgentState("n4"), AgentState("n0", 2))
    assert problem.frozen == (
        FrozenPrefix("U", 2, (AgentState("n0", 2), AgentState("n1", 1), AgentState("n2", 0))),
    )
    expected_steps = (4,) if algorithm == "alg1" else (4, 5)
    assert problem.sync == tuple(SyncRequirement("U", s) for s in expected_steps)
    assert problem.sites == m.tasks
    assert problem.objective == "makespan"
    plan = _check_plan_meets(problem)
    # G (free) reaches n3 at step 3; U keeps its prefix and stands at the depot where Ψ says.
    assert makespan(problem, plan) == 3
    assert [plan.project("U").at(t).node for t in expected_steps] == ["n2"] * len(expected_steps)


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_frozen_states_come_from_the_belief_and_steps_from_the_previous_plan(
    algorithm: str,
) -> None:
    # The planner's belief of U (after an earlier upload) has one more energy quantum than
    # τ^{k-1}: n1/4, n0/3, n1/2, n2/1, n2/3, n3/2 from step 1. Φ copies the belief's states
    # on [2, 4] (n0/3, n1/2, n2/1); k* = 4 and the Alg. 3 steps {4, 5} come from τ^{k-1}.
    m = _depot_mission(algorithm)
    belief = _aplan(1, ("n1", 4), ("n0", 3), ("n1", 2), ("n2", 1), ("n2", 3), ("n3", 2))
    request = _request(m, 2, {"G": G_PREV, "U": U_PREV}, {"G": G_PREV, "U": belief})
    problem = planning_problem(request)
    assert problem.frozen == (
        FrozenPrefix("U", 2, (AgentState("n0", 3), AgentState("n1", 2), AgentState("n2", 1))),
    )
    expected_steps = (4,) if algorithm == "alg1" else (4, 5)
    assert problem.sync == tuple(SyncRequirement("U", s) for s in expected_steps)
    _check_plan_meets(problem)


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_next_sync_step_is_strictly_after_k(algorithm: str) -> None:
    # At k = 4 τ^3 has U at the depot, but U did not sync (say it was pushed off): k* is the
    # first sync step *after* 4, i.e. 5. Φ: U's states on [4, 5] = n2/0, n2/2; Ψ at 5 for
    # both algorithms (step 6 is n3, out of sync).
    m = _depot_mission(algorithm)
    problem = planning_problem(_request(m, 4, {"G": G_PREV, "U": U_PREV}))
    assert problem.frozen == (FrozenPrefix("U", 4, (AgentState("n2", 0), AgentState("n2", 2))),)
    assert problem.sync == (SyncRequirement("U", 5),)
    _check_plan_meets(problem)


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_no_later_sync_step_freezes_to_the_horizon(algorithm: str) -> None:
    # τ^1 never brings U back to the depot after step 0: U goes n2/4 → n1/3 → n0/2 and waits
    # there (wait cost 0). At k = 2 there is no sync step after k: Φ freezes U's states on
    # [2, H = 6] (five times n0/2) and there is no Ψ.
    m = _depot_mission(algorithm)
    u_prev = _aplan(0, ("n2", 4), ("n1", 3), *[("n0", 2)] * 5)
    problem = planning_problem(_request(m, 2, {"G": G_PREV, "U": u_prev}))
    assert problem.frozen == (FrozenPrefix("U", 2, (AgentState("n0", 2),) * 5),)
    assert problem.sync == ()
    plan = _check_plan_meets(problem)
    assert plan.project("U").states == (AgentState("n0", 2),) * 5


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_in_sync_agents_and_step_zero_are_not_constrained(algorithm: str) -> None:
    # U in sync at k = 2 (both agents in the sync set): no Φ, no Ψ. At step 0 there is no
    # previous plan: no Φ, no Ψ either.
    m = _depot_mission(algorithm)
    request = _request(m, 2, {"G": G_PREV, "U": U_PREV}, in_sync=frozenset({"G", "U"}))
    problem = planning_problem(request)
    assert problem.frozen == () and problem.sync == ()
    start = PlanRequest(m, 0, m.initial_state(), frozenset({"G", "U"}), {}, None, m.tasks)
    problem0 = planning_problem(start)
    assert problem0.frozen == () and problem0.sync == () and problem0.step == 0
    plan = _check_plan_meets(problem0)
    assert makespan(problem0, plan) == 1  # G: n4 → n3, or U: n2 → n3, at step 1


@pytest.mark.parametrize(("algorithm", "expected_steps"), [("alg1", (3,)), ("alg3", (3, 6))])
def test_with_rule_sync_steps_use_the_joint_previous_plan(
    algorithm: str, expected_steps: tuple[int, ...]
) -> None:
    # Line n0–n4, H = 6, no energy. U is in sync only with G. τ^0:
    #   U: n0 n1 n2 n2 n3 n4 n4
    #   G: n4 n3 n3 n2 n2 n3 n4
    # They share a node at steps 3 (n2) and 6 (n4) only. At k = 1 U is out of sync: k* = 3,
    # Φ: U on [1, 3] = n1 n2 n2; Ψ: Alg. 1 {3}, Alg. 3 {3, 6}. The new plan must bring G to
    # U at those steps (G is free to plan).
    g = Graph(LINE, LINE_EDGES)
    m = Mission(
        "rendezvous",
        6,
        g,
        (Agent("G", "ugv", "n4", frozenset(LINE)), Agent("U", "uav", "n0", frozenset(LINE))),
        {"U": (WithAgent("G"),)},
        (TaskSite("west", frozenset({"n0"}), frozenset({"ugv"})),),
        planner=PlannerConfig(algorithm=algorithm),  # type: ignore[arg-type]
    )
    u_prev = _aplan(0, *[(n, None) for n in ("n0", "n1", "n2", "n2", "n3", "n4", "n4")])
    g_prev = _aplan(0, *[(n, None) for n in ("n4", "n3", "n3", "n2", "n2", "n3", "n4")])
    problem = planning_problem(_request(m, 1, {"G": g_prev, "U": u_prev}))
    assert problem.frozen == (
        FrozenPrefix("U", 1, (AgentState("n1"), AgentState("n2"), AgentState("n2"))),
    )
    assert problem.sync == tuple(SyncRequirement("U", s) for s in expected_steps)
    plan = _check_plan_meets(problem)
    for s in expected_steps:
        assert plan.project("G").at(s) == plan.project("U").at(s)
    # G is at n3 at step 1 and must be on n2 with U at 3, so it reaches the ugv site n0 at 5
    # at the earliest. Alg. 3 also needs G with U at 6: U is free after k* = 3 and can
    # follow G (n2 at 3 → n0 or n1 by 6), so the makespan is 5 for both algorithms.
    assert makespan(problem, plan) == 5


# -- Algorithms 1 and 3 in whole runs ------------------------------------------------------------

EXAMPLES = Path("/work/shared/examples")


def _check_run(mission: Mission, run_: Run) -> int:
    """Every replan of ``run_`` keeps Φ and Ψ as Alg. 1 / Alg. 3 say, recomputed here from the
    records alone; returns how many (replan, out-of-sync agent) pairs were checked."""
    model = Model(mission)
    names = mission.agent_names
    horizon = mission.horizon
    alg3 = mission.planner.algorithm == "alg3"
    lost: set[str] = set()
    checked = 0
    for k in range(1, len(run_.records)):
        rec, before = run_.records[k], run_.records[k - 1]
        lost |= {a.agent for a in rec.lost if a.agent is not None}
        realized = to_joint(rec.realized)
        # synced: exactly the agents in X_sync on the realized joint state, minus lost ones
        for i, a in enumerate(names):
            if a in rec.synced:
                assert model.in_sync(i, realized), (k, a)
            elif model.in_sync(i, realized):
                assert a in lost, (k, a)
        for i, a in enumerate(names):
            if a not in rec.synced:
                assert rec.beliefs[i] == before.beliefs[i], "out of sync: belief unchanged"
            if a in rec.delivered:
                assert rec.plan is not None
                assert rec.eigen[i] == rec.beliefs[i] == rec.plan.project(a)
        if not (rec.planner_called and rec.plan_found) or before.plan is None:
            continue
        new, prev = rec.plan, before.plan
        assert new is not None and new.start == k
        for i, a in enumerate(names):
            if a in rec.synced:
                continue
            belief = before.beliefs[i]
            assert belief is not None
            later = [t for t in range(k + 1, horizon + 1) if model.in_sync(i, to_joint(prev.at(t)))]
            last = later[0] if later else horizon
            for t in range(k, last + 1):
                assert new.project(a).at(t) == belief.at(t), f"Φ of {a} broken at {t} (k={k})"
            for t in later if alg3 else later[:1]:
                assert model.in_sync(i, to_joint(new.at(t))), f"Ψ of {a} at {t} (k={k})"
            checked += 1
    return checked


def _single_event_runs(mission: Mission) -> list[Run]:
    """The undisturbed run and one run per single disturbance the envelope allows along it."""
    base = run(mission, SyncPlanner(mission), [])
    runs = [base]
    env = mission.envelope
    if env is None:
        return runs
    for rec in base.records[1:]:
        for agent in env.agents:
            i = mission.index(agent)
            for ev in envelope_events(mission, agent, rec.step, rec.intended[i]):
                runs.append(run(mission, SyncPlanner(mission), [ev]))
    return runs


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
@pytest.mark.parametrize("example", ["e1_line_depot.yaml", "e2_rendezvous_alg1.yaml"])
def test_runs_of_the_examples_keep_phi_and_psi(example: str, algorithm: str) -> None:
    path = EXAMPLES / example
    if not path.exists():
        pytest.skip(f"{path} is not available")
    mission = load_scenario(path).mission
    mission = dataclasses.replace(
        mission, planner=dataclasses.replace(mission.planner, algorithm=algorithm)
    )
    runs = _single_event_runs(mission)
    assert len(runs) > 3
    checked = sum(_check_run(mission, r) for r in runs)
    assert checked > 0, "no replan had an out-of-sync agent: the test checks nothing"


def _two_uav_mission(algorithm: str) -> Mission:
    """3×3 grid, H = 6. G: ugv on the middle row (no sync rule). A1: uav, C = 4, move 1,
    wait 1, recharge +2 with G; in sync with G. A2: uav without energy, in sync at the
    corners {0,0, 2,2}. Sites: two uav sites in the top corners, one anywhere at 1,2.
    Envelope: both uavs, steps 1–4, radius 1, energy loss ≤ 1."""
    g = Graph.grid(3, 3, {"road": ["0,1", "1,1", "2,1"], "corners": ["0,0", "2,2"]})
    road = g.regions["road"]
    agents = (
        Agent("G", "ugv", "0,1", road),
        Agent(
            "A1",
            "uav",
            "0,1",
            frozenset(g.nodes),
            Energy(4, 4, 1, 1, Recharge(2, frozenset(), None, ("G",))),
        ),
        Agent("A2", "uav", "2,2", frozenset(g.nodes)),
    )
    return Mission(
        "two-uavs",
        6,
        g,
        agents,
        {"A1": (WithAgent("G"),), "A2": (AtRegion("corners", g.regions["corners"]),)},
        (
            TaskSite("nw", frozenset({"0,0"}), frozenset({"uav"})),
            TaskSite("ne", frozenset({"2,0"}), frozenset({"uav"})),
            TaskSite("s", frozenset({"1,2"})),
        ),
        planner=PlannerConfig(algorithm=algorithm),  # type: ignore[arg-type]
        envelope=Envelope(("A1", "A2"), 1, 4, radius=1, energy_loss=1, max_events=2),
    )


@pytest.mark.parametrize("algorithm", ["alg1", "alg3"])
def test_runs_of_a_two_uav_mission_keep_phi_and_psi(algorithm: str) -> None:
    mission = _two_uav_mission(algorithm)
    runs = _single_event_runs(mission)
    assert runs[0].records[0].plan is not None
    assert len(runs) > 10
    checked = sum(_check_run(mission, r) for r in runs)
    assert checked > 0


@settings(SETTINGS, max_examples=150)
@given(SEEDS, st.sampled_from(["alg1", "alg3"]))
def test_runs_of_random_missions_keep_phi_and_psi(seed: int, algorithm: str) -> None:
    # A random tiny mission (as above, with its sync rules), an envelope over every agent
    # (radius 1, energy loss ≤ 1) and one random disturbance along the undisturbed run.
    rng = random.Random(seed)
    mission = random_problem(seed).mission
    mission = dataclasses.replace(
        mission,
        planner=dataclasses.replace(mission.planner, algorithm=algorithm),
        envelope=Envelope(mission.agent_names, 1, mission.horizon, 1, 1, 2),
    )
    check_run_and_one_disturbance(mission, rng)


def check_run_and_one_disturbance(mission: Mission, rng: random.Random) -> None:
    """:func:`_check_run` on the mission's undisturbed run and on a run with one disturbance
    of its envelope, drawn by ``rng`` along the undisturbed run (none when it has no plan)."""
    base = run(mission, SyncPlanner(mission), [])
    _check_run(mission, base)
    if base.records[0].plan is None:
        return
    events = [
        ev
        for rec in base.records[1:]
        for a in mission.agent_names
        for ev in envelope_events(mission, a, rec.step, rec.intended[mission.index(a)])
    ]
    if events:
        _check_run(mission, run(mission, SyncPlanner(mission), [rng.choice(events)]))


# -- explanations of infeasible problems -----------------------------------------------------------


def _line_mission(horizon: int, sites: tuple[TaskSite, ...], sync: bool = False) -> Mission:
    """Line n0–n4, one uav U at n0 without energy; with ``sync``, U syncs at the depot {n0}."""
    g = Graph(LINE, LINE_EDGES, {}, {"depot": frozenset({"n0"})})
    rules = {"U": (AtRegion("depot", frozenset({"n0"})),)} if sync else {}
    return Mission("line", horizon, g, (Agent("U", "uav", "n0", frozenset(LINE)),), rules, sites)


FAR = TaskSite("far", frozenset({"n4"}))


def _infeasible(problem: PlanningProblem) -> Infeasible:
    assert not brute_force(problem).feasible
    result = solve(problem)
    assert isinstance(result, Infeasible), result
    return result


def test_unreachable_site_is_named() -> None:
    # n4 is 4 hops from n0 and H = 2: the site alone is in conflict (with the start).
    m = _line_mission(2, (FAR,))
    result = _infeasible(PlanningProblem(m, 0, m.initial_state(), m.tasks))
    assert result.conflict == ("site far",)
    text = result.explanation(PlanningProblem(m, 0, m.initial_state(), m.tasks))
    assert "site far" in text and "horizon 2" in text


def test_site_of_a_kind_nobody_has_is_named() -> None:
    # Only a uav; the site at n1 wants a ugv. Another, satisfiable site is not named.
    m = _line_mission(
        4, (TaskSite("ok", frozenset({"n1"})), TaskSite("g", frozenset({"n1"}), frozenset({"ugv"})))
    )
    result = _infeasible(PlanningProblem(m, 0, m.initial_state(), m.tasks))
    assert result.conflict == ("site g",)


def test_frozen_prefix_that_makes_a_site_unreachable_names_both() -> None:
    # H = 4: U (at n0) reaches n4 only by moving at every step, arriving at step 4. Φ with
    # U on n0, n1 at steps 0, 1 is on the way (feasible); Φ keeping U on n0 at steps 0 and 1
    # leaves 3 steps for 4 hops. Each group alone is satisfiable, so both are named.
    m = _line_mission(4, (FAR,))
    ok = FrozenPrefix("U", 0, (AgentState("n0"), AgentState("n1")))
    assert isinstance(solve(PlanningProblem(m, 0, m.initial_state(), m.tasks, (ok,))), Solution)
    phi = FrozenPrefix("U", 0, (AgentState("n0"), AgentState("n0")))
    problem = PlanningProblem(m, 0, m.initial_state(), m.tasks, (phi,))
    result = _infeasible(problem)
    assert set(result.conflict) == {"site far", "U's frozen prefix to step 1"}
    assert "conflict between" in result.explanation(problem)


def test_sync_requirement_against_a_site_names_both() -> None:
    # H = 4: visiting n4 needs U at n4 exactly at step 4, but Ψ wants U at the depot n0 at 4.
    m = _line_mission(4, (FAR,), sync=True)
    problem = PlanningProblem(m, 0, m.initial_state(), m.tasks, (), (SyncRequirement("U", 4),))
    result = _infeasible(problem)
    assert set(result.conflict) == {"site far", "sync of U at step 4"}


def test_planner_reports_the_explanation() -> None:
    # The example e3 (a battery too small for the trip) through SyncPlanner at step 0.
    path = EXAMPLES / "e3_no_energy.yaml"
    if not path.exists():
        pytest.skip(f"{path} is not available")
    m = load_scenario(path).mission
    request = PlanRequest(m, 0, m.initial_state(), frozenset(m.agent_names), {}, None, m.tasks)
    response = SyncPlanner(m).plan(request)
    assert response.plan is None
    assert response.explanation is not None and "site far" in response.explanation
    assert not brute_force(planning_problem(request)).feasible


# -- regressions: bugs this file found (fixed in b0df56f, encodings) ---------------------------


def _pair_mission(sync: dict[str, tuple[AtRegion | WithAgent, ...]]) -> Mission:
    g = Graph(("n0", "n1", "n2"), (("n0", "n1"), ("n1", "n2")))
    agents = (
        Agent("G", "ugv", "n0", frozenset(g.nodes)),
        Agent("U", "uav", "n0", frozenset(g.nodes)),
    )
    return Mission("pair", 3, g, agents, sync)


def test_repeated_sync_requirement_is_harmless() -> None:
    # Ψ listing U@2 twice means the same as once (it used to redeclare z3 constants).
    m = _pair_mission({"U": (WithAgent("G"),)})
    psi = (SyncRequirement("U", 2), SyncRequirement("U", 2))
    problem = PlanningProblem(m, 0, m.initial_state(), (), (), psi)
    assert brute_force(problem).feasible
    assert isinstance(solve(problem), Solution)


def test_repeated_with_clause_is_harmless() -> None:
    # The loader accepts `[{with: G}, {with: G}]`; it means `[{with: G}]` (it used to crash).
    m = _pair_mission({"U": (WithAgent("G"), WithAgent("G"))})
    problem = PlanningProblem(m, 0, m.initial_state(), (), (), (SyncRequirement("U", 2),))
    assert brute_force(problem).feasible
    assert isinstance(solve(problem), Solution)


def test_sync_requirement_of_an_always_in_sync_agent_is_trivial() -> None:
    # G has no sync rule, so X^G_sync is everything and Ψ for G is met by any plan (it used
    # to be encoded as an empty disjunction: infeasible).
    m = _pair_mission({})
    problem = PlanningProblem(m, 0, m.initial_state(), (), (), (SyncRequirement("G", 2),))
    assert brute_force(problem).feasible
    assert isinstance(solve(problem), Solution)


def test_lost_agent_without_sync_rule_does_not_block_replanning() -> None:
    # Line n0–n3, depot {n0}. G: ugv, C = 2, move 1, wait 0, no sync rule. U: uav, no
    # energy, in sync at the depot; a uav site at n3. At step 1 G loses 3 quanta (2 → −1):
    # it is lost and out of sync from then on. The planner must still plan at steps 1–4
    # (G's Ψ is trivially true; G's frozen belief is n0/2).
    nodes = ("n0", "n1", "n2", "n3")
    g = Graph(nodes, (("n0", "n1"), ("n1", "n2"), ("n2", "n3")), {}, {"depot": frozenset({"n0"})})
    m = Mission(
        "lost-ugv",
        4,
        g,
        (
            Agent("G", "ugv", "n0", frozenset(nodes), Energy(2, 2, 1, 0)),
            Agent("U", "uav", "n0", frozenset(nodes)),
        ),
        {"U": (AtRegion("depot", frozenset({"n0"})),)},
        (TaskSite("far", frozenset({"n3"}), frozenset({"uav"})),),
        envelope=Envelope(("G",), 1, 4, radius=1, energy_loss=3, max_events=1),
    )
    r = run(m, SyncPlanner(m), [DisturbanceEvent(1, "G", None, 3)])
    assert [a.agent for a in r.outcome.aborts] == ["G"]
    assert all(rec.plan_found for rec in r.records[1:]), [rec.explanation for rec in r.records]
