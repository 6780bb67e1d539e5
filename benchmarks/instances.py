"""Instance families for the planner benchmarks: grids × agents × horizon, seeded."""

from __future__ import annotations

import random

from syncguard.model import (
    Agent,
    AgentState,
    AtRegion,
    Energy,
    Graph,
    Mission,
    Recharge,
    TaskSite,
    WithAgent,
)
from syncguard.model.constraints import PlanningProblem


def grid_mission(
    size: int, agents: int, horizon: int, sites: int, *, energy: bool, seed: int = 0
) -> Mission:
    """A ``size × size`` grid with a road along the middle row and depots at its ends; a third
    of the agents are UGVs on the road, the rest UAVs (with energy if ``energy``) that recharge
    at depots or on their coalition's UGV and sync there."""
    rng = random.Random(seed)
    mid = size // 2
    road = [f"{x},{mid}" for x in range(size)]
    depots = [road[0], road[-1], road[len(road) // 2]]
    graph = Graph.grid(size, size, {"road": road, "depot": depots})
    n_ugv = max(1, agents // 3)
    team: list[Agent] = []
    sync = {}
    for a in range(agents):
        if a < n_ugv:
            team.append(Agent(f"G{a}", "ugv", road[(a * 7) % size], frozenset(road)))
            continue
        partner = f"G{a % n_ugv}"
        cap = 2 * size
        spec = (
            Energy(cap, cap, 1, 1, Recharge(cap // 3, frozenset(depots), "depot", (partner,)))
            if energy
            else None
        )
        start = depots[a % len(depots)]
        team.append(Agent(f"A{a}", "uav", start, frozenset(graph.nodes), spec))
        sync[f"A{a}"] = (AtRegion("depot", frozenset(depots)), WithAgent(partner))
    nodes = list(graph.nodes)
    tasks = tuple(
        TaskSite(f"s{j}", frozenset({rng.choice(nodes)}), frozenset({"uav"})) for j in range(sites)
    )
    return Mission(f"grid{size}-a{agents}-h{horizon}", horizon, graph, tuple(team), sync, tasks)


def initial_problem(mission: Mission) -> PlanningProblem:
    """The step-0 call of 𝒪 (no Φ, Ψ)."""
    start: tuple[AgentState, ...] = mission.initial_state()
    return PlanningProblem(mission, 0, start, mission.tasks, objective=mission.planner.objective)
