"""The UAV–UGV road mission (case_studies/uav_ugv_road): builder, quanta, and the claim that
the conservative quantization is sound, checked by replaying abstract trajectories in
continuous energy (docs/design.md §2: "The builder's tests check that claim").

The full mission is planned and run once (``test_full_mission_...``, about a minute);
everything else uses a small parameterization of the same builder or no planner at all.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the case studies live at the repository root, not in src/
    sys.path.insert(0, str(ROOT))

from case_studies.uav_ugv_road import continuous  # noqa: E402
from case_studies.uav_ugv_road.build import (  # noqa: E402
    RoadMissionParams,
    derive,
    layout,
    main,
    params_from_args,
    scenario_text,
    uav_power_w,
    ugv_power_w,
)

from syncguard.executor import run  # noqa: E402
from syncguard.model import (  # noqa: E402
    AgentState,
    AtRegion,
    Energy,
    JointPlan,
    JointState,
    Mission,
    WithAgent,
    joint_successor,
    next_nodes,
)
from syncguard.model.constraints import PlanningProblem  # noqa: E402
from syncguard.planner import Solution, SyncPlanner, solve  # noqa: E402
from syncguard.scenario import load_scenario, parse_scenario  # noqa: E402

SCENARIO = ROOT / "case_studies" / "uav_ugv_road" / "scenario.yaml"
DEFAULT = RoadMissionParams()
# the same builder on a 9×9 map with a 19-node road, a short horizon and a small UAV battery
# (18 quanta: the UAVs must recharge within the horizon)
SMALL = RoadMissionParams(
    name="uav-ugv-road-small",
    width=9,
    height=9,
    road=((1, 1), (7, 1), (7, 7), (3, 7)),
    horizon=16,
    uav_battery_j=80e3,
)


def mission_of(p: RoadMissionParams) -> Mission:
    return parse_scenario(scenario_text(p), f"<{p.name}>").mission


def states(plan: JointPlan) -> list[JointState]:
    return [plan.at(k) for k in range(plan.start, plan.end + 1)]


def initial_plan(mission: Mission) -> Solution:
    problem = PlanningProblem(
        mission, 0, mission.initial_state(), mission.sites_at(0), objective="makespan"
    )
    result = solve(problem, seed=mission.planner.seed)
    assert isinstance(result, Solution)
    return result


# -- the builder ---------------------------------------------------------------------------------


def test_builder_reproduces_the_checked_in_scenario_byte_for_byte(tmp_path: Path) -> None:
    expected = SCENARIO.read_bytes()
    assert scenario_text().encode("utf-8") == expected
    out = tmp_path / "s.yaml"
    assert main(["-o", str(out)]) == 0
    assert out.read_bytes() == expected
    deep = SCENARIO.with_name("scenario_deep.yaml").read_bytes()
    assert main(["--checks", "deep", "-o", str(out)]) == 0
    assert out.read_bytes() == deep
    assert deep.split(b"\ncheck:")[0] == expected.split(b"\ncheck:")[0]  # one mission


def test_module_entry_point_from_the_repository_root(tmp_path: Path) -> None:
    out = tmp_path / "s.yaml"
    done = subprocess.run(
        [sys.executable, "-m", "case_studies.uav_ugv_road.build", "-o", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert out.read_bytes() == SCENARIO.read_bytes()


def test_command_line_overrides() -> None:
    p, out = params_from_args(
        ["--horizon", "20", "--road", "1,1 7,1 7,7", "--uav-battery-j", "1e5", "-o", "x.yaml"]
    )
    assert out == "x.yaml"
    assert p == dataclasses.replace(
        DEFAULT, horizon=20, road=((1, 1), (7, 1), (7, 7)), uav_battery_j=1e5
    )
    assert params_from_args([]) == (DEFAULT, None)


def test_derived_quanta_are_the_readme_table() -> None:
    d = derive(DEFAULT)
    assert (d.uav.capacity, d.uav.move_cost, d.uav.wait_cost, d.uav.rate) == (65, 3, 4, 5)
    assert (d.ugv.capacity, d.ugv.move_cost, d.ugv.wait_cost, d.ugv.rate) == (100, 2, 1, 0)
    assert DEFAULT.speed_mps == 10.0
    # the physics behind them (README table)
    assert uav_power_w(10.0) == pytest.approx(208.529, abs=1e-3)
    assert uav_power_w(0.0) == pytest.approx(241.08, abs=1e-3)
    assert ugv_power_w(10.0) == pytest.approx(5254.515, abs=1e-3)
    assert ugv_power_w(0.0) == pytest.approx(374.115, abs=1e-3)
    # endurance and range: UAV full battery at 10 m/s ≈ 23 min, 13.8 km; UGV ≈ 79 min, 95 steps
    uav_s = DEFAULT.uav_battery_j / uav_power_w(10.0)
    assert round(uav_s / 60) == 23 and round(uav_s * 10 / 1e3, 1) == 13.8
    ugv_s = DEFAULT.ugv_battery_j / ugv_power_w(10.0)
    assert round(ugv_s / 60) == 79 and math.floor(ugv_s / DEFAULT.dt_s) == 95
    # abstract endurance: 21 UAV moves (17.5 min), 50 UGV moves (> the horizon of 40)
    assert d.uav.capacity // d.uav.move_cost == 21
    assert d.ugv.capacity // d.ugv.move_cost == 50 > DEFAULT.horizon


def test_rounding_is_conservative_and_tight() -> None:
    """Spent rounded up, gained rounded down, each by less than one quantum."""
    p, d = DEFAULT, derive(DEFAULT)
    dt, v = p.dt_s, p.speed_mps
    for q, spent, cost in [
        (d.uav, uav_power_w(v) * dt, d.uav.move_cost),
        (d.uav, uav_power_w(0) * dt, d.uav.wait_cost),
        (d.ugv, ugv_power_w(v) * dt, d.ugv.move_cost),
        (d.ugv, ugv_power_w(0) * dt, d.ugv.wait_cost),
    ]:
        assert (cost - 1) * q.quantum_j < spent <= cost * q.quantum_j
    gained = p.uav_charge_power_w * p.uav_charge_efficiency * dt
    assert d.uav.rate * d.uav.quantum_j <= gained < (d.uav.rate + 1) * d.uav.quantum_j
    usable = p.uav_taper_soc * p.uav_battery_j
    assert d.uav.capacity_j <= usable < d.uav.capacity_j + d.uav.quantum_j
    assert d.ugv.capacity_j <= p.ugv_battery_j


def test_checked_in_scenario_validates_and_matches_the_layout() -> None:
    mission = load_scenario(SCENARIO).mission
    lay = layout(DEFAULT)
    assert mission.agent_names == ("G0", "G1", "A0", "A1", "A2", "A3")
    assert len(lay.road) == 37 and len(set(lay.road)) == 37
    assert len(mission.tasks) == 9
    assert {n for s in mission.tasks for n in s.nodes} == set(lay.road)
    assert all(s.kinds == frozenset({"uav"}) for s in mission.tasks)
    assert lay.depots == (lay.road[0], lay.road[18], lay.road[-1])
    for a, b in itertools.pairwise(lay.road):  # consecutive road nodes adjacent
        assert b in mission.graph.neighbours(a)
    for ugv in lay.ugvs:
        agent = mission.agent(ugv)
        assert agent.nodes == frozenset(lay.road)
        assert mission.always_in_sync(ugv)
    for uav in lay.uavs:
        agent = mission.agent(uav)
        assert agent.nodes == frozenset(mission.graph.nodes)
        assert agent.start == agent.start == mission.agent(lay.coalition[uav]).start
        assert agent.energy is not None and agent.energy.recharge is not None
        assert agent.energy.recharge.at == frozenset(lay.depots)
        assert agent.energy.recharge.with_agents == (lay.coalition[uav],)
        (at, with_) = mission.sync_rule(uav)
        assert isinstance(at, AtRegion) and at.nodes == frozenset(lay.depots)
        assert isinstance(with_, WithAgent) and with_.agent == lay.coalition[uav]
    assert [c.spec.name for c in load_scenario(SCENARIO).checks] == [
        "plan",
        "theorem1",
        "recoverability",
        "recoverability",
    ]


def test_syncguard_validate_accepts_it() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "syncguard", "validate", str(SCENARIO)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_bad_parameters_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ValueError, match="axis-parallel"):
        scenario_text(dataclasses.replace(DEFAULT, road=((0, 0), (3, 3))))
    with pytest.raises(ValueError, match="outside"):
        scenario_text(dataclasses.replace(DEFAULT, road=((0, 0), (20, 0))))
    assert main(["--road", "0,0 2,0 2,2 0,2 0,0"]) == 2  # crosses itself
    assert "crosses itself" in capsys.readouterr().err


# -- continuous energy ---------------------------------------------------------------------------


def test_charging_curve() -> None:
    p = DEFAULT
    # constant 380 W below the taper: 19 kJ per step
    assert continuous.charge_gain_j(100e3, p) == pytest.approx(19e3)
    # tapering above 80 %: less than 19 kJ, never beyond the full battery
    gain = continuous.charge_gain_j(0.9 * p.uav_battery_j, p)
    assert 0 < gain < 19e3
    level = 0.0
    for _ in range(200):
        level += continuous.charge_gain_j(level, p)
        assert level <= p.uav_battery_j + 1e-6
    assert level == pytest.approx(p.uav_battery_j, rel=1e-6)
    assert continuous.charge_gain_j(p.uav_battery_j, p) == 0.0


def assert_conservative(
    agents: tuple[str, ...],
    abstract: list[JointState],
    traces: dict[str, tuple[float, ...]],
    p: RoadMissionParams,
) -> None:
    assert all(len(t) == len(abstract) for t in traces.values())
    problems = continuous.violations(agents, abstract, traces, p)
    assert problems == []


def test_full_mission_initial_plan_and_run_are_conservative() -> None:
    """The checked-in mission: τ^0 and a `simulate` run (the scheduled gust), replanning every
    step with the real planner (about a minute)."""
    mission = load_scenario(SCENARIO).mission
    result = run(mission, SyncPlanner(mission))
    plan0 = result.records[0].plan
    assert plan0 is not None and plan0.start == 0 and plan0.end == DEFAULT.horizon
    traces = continuous.replay(plan0)
    assert_conservative(plan0.agents, states(plan0), traces, DEFAULT)
    assert result.records[3].disturbances  # the scheduled gust happened
    realized = [r.realized for r in result.records]
    traces = continuous.replay_run(result, mission.agent_names)
    assert_conservative(mission.agent_names, realized, traces, DEFAULT)
    # every plan the planner delivered on the way is conservative too (from full batteries
    # is not the right start for a later plan: start at the plan's own abstract levels)
    for r in result.records[1:]:
        if r.plan is not None and r.planner_called:
            start = continuous.tight_start(r.plan.agents, r.plan.at(r.plan.start), DEFAULT)
            tr = continuous.replay(r.plan, DEFAULT, initial_j=start)
            assert_conservative(r.plan.agents, states(r.plan), tr, DEFAULT)
    assert result.outcome.task_time is not None


def test_small_mission_plan_and_run_are_conservative() -> None:
    mission = mission_of(SMALL)
    solution = initial_plan(mission)
    traces = continuous.replay(solution.plan, SMALL)
    assert_conservative(solution.plan.agents, states(solution.plan), traces, SMALL)
    result = run(mission, SyncPlanner(mission))
    realized = [r.realized for r in result.records]
    assert any(r.disturbances for r in result.records)
    traces = continuous.replay_run(result, mission.agent_names, SMALL)
    assert_conservative(mission.agent_names, realized, traces, SMALL)
    # the UAVs do recharge along the run (the check covers the charging curve)
    uav_levels = [[js[i].energy or 0 for js in realized] for i in range(2, 6)]
    assert any(b > a for lv in uav_levels for a, b in itertools.pairwise(lv))


# -- random walks of the coupled system ----------------------------------------------------------


@st.composite
def walks(draw: st.DrawFn, mission: Mission, tight: bool) -> list[JointState]:
    """A random valid trajectory of the joint system (joint_successor), from a random start
    (random nodes, random energies when ``tight``), biased towards the moves that charge: a
    UAV follows or sits on its UGV, UGVs often wait."""
    g = mission.graph
    lay_ugv = {a.name for a in mission.agents if a.kind == "ugv"}
    start: list[AgentState] = []
    for a in mission.agents:
        assert a.energy is not None
        nodes = sorted(a.nodes, key=g.index)
        if tight:
            v = draw(st.sampled_from(nodes))
            cap = a.energy.capacity  # mostly enough energy for a long walk, sometimes little
            e = draw(st.one_of(st.integers(cap // 3, cap), st.integers(0, cap)))
        else:
            v, e = a.start, a.energy.initial
        start.append(AgentState(v, e))
    if tight:  # some UAVs start on their UGV, so that co-location charging happens
        for i, a in enumerate(mission.agents):
            if a.kind == "uav" and draw(st.booleans()):
                partner = a.recharge_partners[0]
                start[i] = AgentState(start[mission.index(partner)].node, start[i].energy)
    traj = [tuple(start)]
    length = draw(st.integers(4, 30))
    for _ in range(length):
        before = traj[-1]
        chosen: list[str] = []
        for i, a in enumerate(mission.agents):
            here = before[i]
            options = list(next_nodes(a, g, here.node))
            options += [here.node] * (2 if a.name in lay_ugv else 1)
            if a.kind == "uav":
                j = mission.index(a.recharge_partners[0])
                if chosen[j] in options:
                    options += [chosen[j]] * 3
            feasible = [v for v in options if _step_ok(mission, a.name, before, chosen, v)]
            if not feasible:
                return traj
            chosen.append(draw(st.sampled_from(feasible)))
        after = joint_successor(mission, before, tuple(chosen))
        assert after is not None
        traj.append(after)
    return traj


def _step_ok(mission: Mission, name: str, before: JointState, chosen: list[str], v: str) -> bool:
    """Whether agent ``name`` can go to ``v`` (energy), given the choices of the agents before
    it (a UAV's coalition UGV is listed before it)."""
    i = mission.index(name)
    a = mission.agent(name)
    energy = a.energy
    assert energy is not None and before[i].energy is not None
    e = before[i].energy
    if v != before[i].node:
        return e >= energy.move_cost
    charging = energy.recharge is not None and (
        v in energy.recharge.at
        or any(
            before[mission.index(p)].node == v and chosen[mission.index(p)] == v
            for p in a.recharge_partners
        )
    )
    return charging or e >= energy.wait_cost


DEFAULT_MISSION = load_scenario(SCENARIO).mission


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_walks_from_the_tight_start_are_conservative(data: st.DataObject) -> None:
    """From any abstract state, with the continuous energy exactly abstract × quantum."""
    traj = data.draw(walks(DEFAULT_MISSION, tight=True))
    agents = DEFAULT_MISSION.agent_names
    nodes = [[x.node for x in js] for js in traj]
    start = continuous.tight_start(agents, traj[0], DEFAULT)
    traces = continuous.replay_nodes(agents, nodes, DEFAULT, initial_j=start)
    assert_conservative(agents, traj, traces, DEFAULT)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_random_walks_from_the_mission_start_are_conservative(data: st.DataObject) -> None:
    traj = data.draw(walks(DEFAULT_MISSION, tight=False))
    agents = DEFAULT_MISSION.agent_names
    traces = continuous.replay_nodes(agents, [[x.node for x in js] for js in traj], DEFAULT)
    assert_conservative(agents, traj, traces, DEFAULT)


# -- the check can fail ------------------------------------------------------------------------


def with_uav_energy(mission: Mission, **changes: int) -> Mission:
    agents = tuple(
        dataclasses.replace(
            a,
            energy=dataclasses.replace(a.energy, **changes),
        )
        if a.kind == "uav" and isinstance(a.energy, Energy)
        else a
        for a in mission.agents
    )
    return dataclasses.replace(mission, agents=agents)


def walk(mission: Mission, start: JointState, moves: list[dict[str, str]]) -> list[JointState]:
    traj = [start]
    for step in moves:
        names = zip(mission.agent_names, traj[-1], strict=True)
        nodes = tuple(step.get(a, x.node) for a, x in names)
        after = joint_successor(mission, traj[-1], nodes)
        assert after is not None, f"not a transition of the mission at step {len(traj)}"
        traj.append(after)
    return traj


def test_move_cost_rounded_down_is_caught() -> None:
    """floor(P_a(10)·Δt / q) = 2 instead of 3: from the real full battery, A0 shuttling
    between two fields is still fine in the abstraction after 32 moves, but really empty."""
    p = DEFAULT
    assert math.floor(uav_power_w(p.speed_mps) * p.dt_s / p.uav_quantum_j) == 2
    bad = with_uav_energy(DEFAULT_MISSION, move_cost=2)
    start = DEFAULT_MISSION.initial_state()
    moves = [{"A0": "3,4"}] + [{"A0": "3,5" if n % 2 == 0 else "3,4"} for n in range(31)]
    traj = walk(bad, start, moves)
    assert traj[-1][2].energy == 65 - 2 * 32 >= 0
    agents = bad.agent_names
    traces = continuous.replay_nodes(agents, [[x.node for x in js] for js in traj], p)
    problems = continuous.violations(agents, traj, traces, p)
    assert any("A0" in s and "< 0" in s for s in problems)
    # the conservative mission refuses that walk (A0 runs out after 21 moves)
    with pytest.raises(AssertionError, match="not a transition"):
        walk(DEFAULT_MISSION, start, moves)
    # and from the tight start one move is enough to catch it
    tight = continuous.tight_start(agents, traj[0], p)
    traces = continuous.replay_nodes(
        agents, [[x.node for x in js] for js in traj[:2]], p, initial_j=tight
    )
    assert continuous.violations(agents, traj[:2], traces, p)


def test_ignoring_the_charging_taper_is_caught() -> None:
    """Capacity = the whole battery (82 quanta) with the constant rate: the abstraction
    charges 5 quanta per step up to 82, the real charger tapers above 80 % and falls behind."""
    p = DEFAULT
    full = math.floor(p.uav_battery_j / p.uav_quantum_j)
    assert full == 82
    bad = with_uav_energy(DEFAULT_MISSION, capacity=full, initial=full)
    start = tuple(
        AgentState(x.node, 60) if a.kind == "uav" else x
        for a, x in zip(bad.agents, DEFAULT_MISSION.initial_state(), strict=True)
    )
    traj = walk(bad, start, [{} for _ in range(6)])  # everyone waits: UAVs charge at the depot
    assert [js[2].energy for js in traj] == [60, 65, 70, 75, 80, 82, 82]
    agents = bad.agent_names
    tight = continuous.tight_start(agents, traj[0], p)
    traces = continuous.replay_nodes(
        agents, [[x.node for x in js] for js in traj], p, initial_j=tight
    )
    assert any("A0" in s for s in continuous.violations(agents, traj, traces, p))
    # the same waits in the real (conservative) mission: capped at 65, never caught
    good = walk(DEFAULT_MISSION, start, [{} for _ in range(6)])
    traces = continuous.replay_nodes(
        agents, [[x.node for x in js] for js in good], p, initial_j=tight
    )
    assert continuous.violations(agents, good, traces, p) == []


# `verify` on the checked-in mission (its quick `check:` entries) is the README's main job:
# tests/test_readme.py runs it, compares its output with the README's and replays its traces.
