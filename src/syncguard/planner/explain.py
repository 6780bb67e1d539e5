"""Why a planning problem has no plan, in people's words, from cheap checks without a solver.

The planner's conflict names the constraint groups in conflict (a site, a frozen prefix, a sync
requirement): the preferred minimal conflict of :mod:`syncguard.planner.conflict`, a function
of the problem alone. For each group of the conflict this module tries graph searches that
over-approximate what an agent can do (hops inside the nodes it may enter; energy with every
recharge it could possibly get, and no obligation to keep going after the visit), so a reason
it finds is a proof that the group alone cannot be met:

- a site: no agent of its kinds, no such agent may enter its nodes, none is connected to it,
  the nearest one is more hops away than steps remain, or each one in range runs out of energy;
  a collaborative site (``count`` k > 1): fewer than k agents pass one of those checks;
- a sync requirement: the agent can reach none of its sync regions or partners in time;
- an empty conflict (the start state itself admits no trajectory): an agent runs out of energy.

Groups with such a reason are reported alone (``site s2 cannot be visited: …``); otherwise the
conflict is reported as it is, "between" only for two or more groups. Everything is in scenario
order (agents, nodes, the problem's groups), so the text is deterministic.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from syncguard.model import (
    Agent,
    AtRegion,
    Graph,
    InRange,
    Relay,
    TaskSite,
    WithAgent,
    next_nodes,
)
from syncguard.model.constraints import FrozenPrefix, PlanningProblem, SyncRequirement

MAX_NODES_SHOWN = 4


def explanation(problem: PlanningProblem, conflict: tuple[str, ...]) -> str:
    """The whole message: ``no plan from step K within horizon H: …``."""
    where = f"no plan from step {problem.step} within horizon {problem.mission.horizon}"
    if not conflict:
        reasons = dead_ends(problem)
        text = f"{where}: the start state itself admits no trajectory"
        return text + (": " + "; ".join(reasons) if reasons else "")
    return f"{where}: {describe(problem, conflict)}"


def describe(problem: PlanningProblem, conflict: tuple[str, ...]) -> str:
    """The core ``conflict`` (group labels) explained, without the ``no plan …`` prefix."""
    groups = _groups(problem, conflict)
    explained = []
    for label, group in groups:
        reason = why_alone(problem, group)
        if reason is not None:
            explained.append(f"{_name(label, group)} {_failure(group)}: {reason}")
    if explained:
        return "; ".join(explained)
    if len(groups) == 1:
        label, group = groups[0]
        return f"{_name(label, group)} {_failure(group)}"
    return "conflict between " + _and([_name(label, group) for label, group in groups])


# -- the groups of a core -------------------------------------------------------------------

Group = TaskSite | FrozenPrefix | SyncRequirement | None


def _groups(problem: PlanningProblem, conflict: tuple[str, ...]) -> list[tuple[str, Group]]:
    """The core's groups in the problem's order (sites, Φ, Ψ); unknown labels last."""
    known: list[tuple[str, Group]] = [(f"site {s.id}", s) for s in problem.sites]
    known += [(phi.label(), phi) for phi in problem.frozen]
    known += [(psi.label(), psi) for psi in problem.sync]
    wanted = set(conflict)
    out: list[tuple[str, Group]] = []
    for label, group in known:
        if label in wanted and all(label != seen for seen, _ in out):
            out.append((label, group))
    named = {label for label, _ in out}
    out += [(label, None) for label in dict.fromkeys(conflict) if label not in named]
    return out


def _name(label: str, group: Group) -> str:
    if isinstance(group, SyncRequirement):
        return f"sync requirement of {group.agent} at step {group.step}"
    return label


def _failure(group: Group) -> str:
    if isinstance(group, TaskSite):
        return "cannot be visited"
    if isinstance(group, FrozenPrefix):
        return "cannot be kept"
    return "cannot be met"


def why_alone(problem: PlanningProblem, group: Group) -> str | None:
    """Why ``group`` (a site or a sync requirement of ``problem``) cannot be met even alone,
    or ``None`` when the cheap checks find no reason (it may or may not be possible)."""
    if isinstance(group, TaskSite):
        return _site_reason(problem, group)
    if isinstance(group, SyncRequirement):
        return _sync_reason(problem, group)
    return None


# -- sites ----------------------------------------------------------------------------------


def _site_reason(problem: PlanningProblem, site: TaskSite) -> str | None:
    if site.count > 1:
        return _collaborative_reason(problem, site)
    m = problem.mission
    g = m.graph
    left = m.horizon - problem.step
    of_kind = [i for i, a in enumerate(m.agents) if site.kinds is None or a.kind in site.kinds]
    if not of_kind:
        assert site.kinds is not None
        kinds = _or(sorted(site.kinds))
        team = ", ".join(dict.fromkeys(a.kind for a in m.agents))
        return f"it is for agents of kind {kinds} and the team has none (kinds: {team})"
    allowed = [i for i in of_kind if site.nodes & m.agents[i].nodes]
    nodes = _nodes(g, site.nodes)
    if not allowed:
        who = "no agent" if site.kinds is None else f"no agent of kind {_or(sorted(site.kinds))}"
        return f"{who} may enter its nodes ({nodes})"
    hops = {i: _hops(g, m.agents[i].nodes, problem.start[i].node, site.nodes) for i in allowed}
    connected = [i for i in allowed if hops[i] is not None]
    if not connected:
        who = ", ".join(_at(problem, i) for i in allowed)
        return f"no agent that may visit it ({who}) has a path to its nodes ({nodes})"
    in_range = [i for i in connected if _le(hops[i], left)]
    if not in_range:
        nearest = min(connected, key=lambda i: (hops[i], i))
        return (
            f"it is {_count(hops[nearest], 'hop')} from the nearest agent that may visit it "
            f"({_at(problem, nearest)}); {_left(problem)}"
        )
    short = []
    for i in in_range:
        why = _short_of_energy(problem, i, site, hops[i])
        if why is None:
            return None  # this one may well make it: no cheap reason
        short.append(why)
    rest = len(connected) - len(in_range)
    if rest:
        others = "the other agent" if rest == 1 else f"the {rest} other agents"
        short.append(f"{others} that may visit it are more than {_count(left, 'hop')} away")
    return "; ".join(short)


def _collaborative_reason(problem: PlanningProblem, site: TaskSite) -> str | None:
    """Why fewer than ``site.count`` agents can be on the collaborative ``site`` together:
    too few of its kinds, allowed on its nodes, connected to them, within reach before the
    horizon, or with the energy to get there. The checks look at each agent alone (at some
    step), so ``None`` does not mean that the agents can be there at one same step."""
    m = problem.mission
    g = m.graph
    left = m.horizon - problem.step
    need = site.count
    nodes = _nodes(g, site.nodes)
    of_kind = [i for i, a in enumerate(m.agents) if site.kinds is None or a.kind in site.kinds]
    who = "agents" if site.kinds is None else f"agents of kind {_or(sorted(site.kinds))}"
    head = f"it needs {need} {who} on its nodes ({nodes}) at one step"
    if len(of_kind) < need:
        return f"{head}, and the team has {len(of_kind)}"
    allowed = [i for i in of_kind if site.nodes & m.agents[i].nodes]
    if len(allowed) < need:
        return f"{head}, and {_only(len(allowed))} may enter them"
    hops = {i: _hops(g, m.agents[i].nodes, problem.start[i].node, site.nodes) for i in allowed}
    connected = [i for i in allowed if hops[i] is not None]
    if len(connected) < need:
        return f"{head}, and {_only(len(connected))} can reach them"
    in_range = [i for i in connected if _le(hops[i], left)]
    if len(in_range) < need:
        return (
            f"{head}, and {_only(len(in_range))} can reach them within "
            f"{_count(left, 'hop')}; {_left(problem)}"
        )
    able = [i for i in in_range if _short_of_energy(problem, i, site, hops[i]) is None]
    if len(able) < need:
        return f"{head}, and {_only(len(able))} can get there with the energy they have"
    return None


def _only(n: int) -> str:
    return "no agent" if n == 0 else f"only {_count(n, 'agent')}"


def _short_of_energy(
    problem: PlanningProblem, i: int, site: TaskSite, hops: int | None
) -> str | None:
    """Why agent ``i`` (``hops`` away, in range) cannot get to ``site`` before the horizon for
    lack of energy, or ``None`` if it might."""
    agent = problem.mission.agents[i]
    energy = agent.energy
    level = problem.start[i].energy
    if energy is None or level is None:
        return None
    reach = _energy_search(problem, i, site.nodes)
    if reach.arrives:
        return None
    if energy.capacity == level:
        battery = f"capacity {energy.capacity}"
    else:
        battery = f"energy {level} of capacity {energy.capacity}"
    who = f"{agent.name} ({_where(problem, i)}, {_count(hops, 'hop')} away)"
    if not reach.charges and energy.move_cost > 0:
        recharge = "no recharge" if not _can_recharge(agent) else "no recharge reachable"
        moves = _count(level // energy.move_cost, "move")
        return f"{who} can make at most {moves} with {battery} and {recharge}"
    return f"{who} cannot get there with {battery}, even recharging wherever it could"


# -- sync requirements ----------------------------------------------------------------------


def _sync_reason(problem: PlanningProblem, psi: SyncRequirement) -> str | None:
    m = problem.mission
    g = m.graph
    if m.always_in_sync(psi.agent):
        return None
    i = m.index(psi.agent)
    agent = m.agents[i]
    steps = psi.step - problem.step
    mine = set(g.within_hops(problem.start[i].node, steps, agent.nodes))
    parts = []
    for clause in m.sync_rule(psi.agent):
        if isinstance(clause, AtRegion):
            if mine & clause.nodes:
                return None
            hops = _hops(g, agent.nodes, problem.start[i].node, clause.nodes)
            away = "out of its reach" if hops is None else f"{_count(hops, 'hop')} away"
            parts.append(f"reach region {clause.region} ({away})")
        elif isinstance(clause, WithAgent):
            j = m.index(clause.agent)
            theirs = g.within_hops(problem.start[j].node, steps, m.agents[j].nodes)
            if mine.intersection(theirs):
                return None
            parts.append(f"meet {clause.agent} ({_where(problem, j, step=False)})")
        elif isinstance(clause, InRange):
            j = m.index(clause.agent)
            theirs = g.within_hops(problem.start[j].node, steps, m.agents[j].nodes)
            if any(m.reach(clause, u).intersection(theirs) for u in mine):
                return None
            parts.append(f"come {clause.describe()} ({_where(problem, j, step=False)})")
        elif isinstance(clause, Relay):
            if _may_relay(problem, clause, i, steps):
                return None
            parts.append(f"be {clause.describe()} to a grounded agent")
    if not parts:
        return None
    within = f"by step {psi.step}"
    if len(parts) == 1:
        return f"{_at(problem, i)} cannot {parts[0]} {within}"
    return f"{_at(problem, i)} can neither {', '.join(parts[:-1])} nor {parts[-1]} {within}"


def _may_relay(problem: PlanningProblem, clause: Relay, i: int, steps: int) -> bool:
    """Whether agent ``i`` could be relayed by ``clause`` if every agent could stand on any
    node it can reach in ``steps`` steps (independently of the others): an over-approximation,
    so ``False`` is a reason."""
    m = problem.mission
    g = m.graph
    n = len(m.agents)
    places = [set(g.within_hops(problem.start[k].node, steps, m.agents[k].nodes)) for k in range(n)]
    reach = m.ground_reach(clause)
    grounded = {
        k for k in range(n) if m.always_in_sync(m.agents[k].name) or not places[k].isdisjoint(reach)
    }
    seen = {i}
    frontier = {i}
    for depth in range(clause.layers(n) + 1):
        if frontier & grounded:
            return True
        if depth == clause.layers(n):
            break
        frontier = {
            j
            for j in range(n)
            if j not in seen
            and any(
                not places[j].isdisjoint(m.reach(clause, u)) for k in frontier for u in places[k]
            )
        }
        if not frontier:
            break
        seen |= frontier
    return False


# -- energy ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Reach:
    arrives: bool
    """Some node of the targets is reachable by the horizon."""
    charges: bool
    """A recharging wait is reachable."""
    dies: int | None
    """The first step at which no state is reachable (the agent cannot go on after it)."""


def _energy_search(problem: PlanningProblem, i: int, targets: frozenset[str]) -> _Reach:
    """Agent ``i`` alone, from its start state, keeping the highest energy per node and step
    (more energy never allows less). Over-approximates the joint system: a partner recharge is
    assumed wherever a partner may go, and nothing is owed after reaching a target."""
    m = problem.mission
    g = m.graph
    agent = m.agents[i]
    energy = agent.energy
    level = problem.start[i].energy
    assert energy is not None and level is not None
    recharge = energy.recharge
    chargers: frozenset[str] = frozenset()
    if recharge is not None:  # a recharging wait pays no wait cost, even at rate 0
        chargers = recharge.at.union(*(m.agent(p).nodes for p in recharge.with_agents))
    best = {problem.start[i].node: level}
    charges = False
    for t in range(problem.step, m.horizon + 1):
        if targets.intersection(best):
            return _Reach(True, charges, None)
        if t == m.horizon:
            break
        after: dict[str, int] = {}
        for v in sorted(best, key=g.index):
            e = best[v]
            for u in next_nodes(agent, g, v):
                options = []
                if u != v:
                    options.append(e - energy.move_cost)
                else:
                    options.append(e - energy.wait_cost)
                    if v in chargers:
                        assert recharge is not None
                        charges = True
                        options.append(min(energy.capacity, e + recharge.rate))
                e2 = max(options)
                if e2 >= 0 and e2 > after.get(u, -1):
                    after[u] = e2
        if not after:
            return _Reach(False, charges, t)
        best = after
    return _Reach(False, charges, None)


def _can_recharge(agent: Agent) -> bool:
    r = agent.energy.recharge if agent.energy is not None else None
    return r is not None and bool(r.at or r.with_agents)


def dead_ends(problem: PlanningProblem) -> list[str]:
    """Why the start state admits no trajectory to the horizon at all: the agents that run
    out of energy whatever they do (empty when the cheap checks find none)."""
    return [r for i in range(len(problem.mission.agents)) if (r := _dead_end(problem, i))]


def _dead_end(problem: PlanningProblem, i: int) -> str | None:
    """Why agent ``i`` has no trajectory to the horizon at all (energy), or ``None``."""
    agent = problem.mission.agents[i]
    energy = agent.energy
    if energy is None or problem.start[i].energy is None:
        return None
    reach = _energy_search(problem, i, frozenset())
    if reach.dies is None:
        return None
    costs = f"move cost {energy.move_cost}, wait cost {energy.wait_cost}"
    recharge = "" if _can_recharge(agent) else ", no recharge"
    return (
        f"{agent.name} ({_where(problem, i)}, energy {problem.start[i].energy}; {costs}{recharge}) "
        f"runs out of energy at step {reach.dies} whatever it does; {_left(problem)}"
    )


# -- words ----------------------------------------------------------------------------------


def _hops(graph: Graph, allowed: frozenset[str], source: str, targets: Iterable[str]) -> int | None:
    """The fewest hops from ``source`` to a node of ``targets`` inside ``allowed``."""
    goal = set(targets) & allowed
    if source not in allowed or not goal:
        return None
    seen = {source: 0}
    queue = deque([source])
    while queue:
        v = queue.popleft()
        if v in goal:
            return seen[v]
        for u in graph.neighbours(v):
            if u in allowed and u not in seen:
                seen[u] = seen[v] + 1
                queue.append(u)
    return None


def _le(value: int | None, bound: int) -> bool:
    return value is not None and value <= bound


def _where(problem: PlanningProblem, i: int, *, step: bool = True) -> str:
    """``at NODE`` (``at NODE at step K`` after step 0): where agent ``i`` starts the problem."""
    node = problem.start[i].node
    return f"at {node}" + (f" at step {problem.step}" if step and problem.step else "")


def _at(problem: PlanningProblem, i: int) -> str:
    return f"{problem.mission.agents[i].name} {_where(problem, i)}"


def _left(problem: PlanningProblem) -> str:
    h = problem.mission.horizon
    if problem.step == 0:
        return f"the horizon is {h}"
    left = h - problem.step
    return f"{_count(left, 'step')} {'remains' if left == 1 else 'remain'} to the horizon {h}"


def _count(n: int | None, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _nodes(graph: Graph, nodes: frozenset[str]) -> str:
    ordered = sorted(nodes, key=graph.index)
    if len(ordered) <= MAX_NODES_SHOWN:
        return ", ".join(ordered)
    return ", ".join(ordered[:MAX_NODES_SHOWN]) + f" and {len(ordered) - MAX_NODES_SHOWN} more"


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _or(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]
