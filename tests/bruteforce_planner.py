"""An exhaustive planner written from docs/design.md §2 and §4 alone, to check the z3 planner
against.

Nothing here reuses ``syncguard.model.transitions``, ``syncguard.model.plans`` or the encodings:
successors, energies, sync predicates and site visits are computed by hand from the raw
mission data (the graph's edge list, each agent's node set and energy record). Only the plain
data classes (``Mission``, ``PlanningProblem``, ``AgentState``, ``JointPlan``) are read.

The search is a dynamic program over ``(step, joint state, set of visited sites)``:

1. forward: the joint states reachable at each step ``t = k .. H`` that keep Φ and Ψ at ``t``;
2. backward: of those, the ones from which some continuation keeps Φ and Ψ up to ``H``
   ("alive" states);
3. forward again over alive states with a bit mask of visited sites, keeping the least energy
   spent per ``(joint, mask)``. The optimal makespan is the first step at which an alive state
   carries the full mask (alive means it extends to ``H``, and the mask only grows); the
   optimal energy is the least cost of a full-mask state at ``H``.

States are plain tuples ``((node, energy), ...)`` for speed.
"""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

from syncguard.model import (
    AgentState,
    AtRegion,
    Graph,
    InRange,
    JointPlan,
    Mission,
    Relay,
    WithAgent,
)
from syncguard.model.constraints import PlanningProblem

Local = tuple[str, int | None]
Joint = tuple[Local, ...]


@dataclass(frozen=True)
class _AgentSpec:
    index: int
    kind: str
    options: dict[str, tuple[str, ...]]  # node -> nodes one step later (waiting included)
    energy: bool
    capacity: int
    move_cost: int
    wait_cost: int
    rate: int | None  # None: no recharge rule
    static: frozenset[str]
    partners: tuple[int, ...]


class Model:
    """docs/design.md §2's coupled transition system, rebuilt from the mission's raw data."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        names = [a.name for a in mission.agents]
        adjacent: dict[str, set[str]] = {v: set() for v in mission.graph.nodes}
        for a, b in mission.graph.edges:
            adjacent[a].add(b)
            adjacent[b].add(a)
        self.specs: list[_AgentSpec] = []
        for i, agent in enumerate(mission.agents):
            options = {
                v: tuple(sorted({v} | (adjacent[v] & agent.nodes))) for v in sorted(agent.nodes)
            }
            en = agent.energy
            rech = en.recharge if en is not None else None
            self.specs.append(
                _AgentSpec(
                    index=i,
                    kind=agent.kind,
                    options=options,
                    energy=en is not None,
                    capacity=en.capacity if en else 0,
                    move_cost=en.move_cost if en else 0,
                    wait_cost=en.wait_cost if en else 0,
                    rate=rech.rate if rech is not None else None,
                    static=frozenset(rech.at) if rech is not None else frozenset(),
                    partners=tuple(names.index(p) for p in rech.with_agents)
                    if rech is not None
                    else (),
                )
            )
        # sync rules as (region nodes | None, partner index | None) clauses; a rule with a
        # range link or a relay is judged by sync_by_hand instead (kept per joint state)
        self.rules: list[list[tuple[frozenset[str] | None, int | None]]] = []
        self.ranged_rule: list[bool] = []
        for name in names:
            clauses: list[tuple[frozenset[str] | None, int | None]] = []
            rule = mission.sync.get(name, ())
            for clause in rule:
                if isinstance(clause, AtRegion):
                    clauses.append((frozenset(clause.nodes), None))
                elif isinstance(clause, WithAgent):
                    clauses.append((None, names.index(clause.agent)))
            self.rules.append(clauses)
            self.ranged_rule.append(any(isinstance(c, InRange | Relay) for c in rule))
        self._names = names
        self._ranged_memo: dict[tuple[int, tuple[str, ...]], bool] = {}
        self._succ: dict[Joint, list[tuple[Joint, int]]] = {}

    # -- the transition relation ----------------------------------------------------------
    def successors(self, joint: Joint) -> list[tuple[Joint, int]]:
        """Every joint successor with the energy it spends (moves and non-recharging waits)."""
        cached = self._succ.get(joint)
        if cached is not None:
            return cached
        choices = []
        for spec, (node, _) in zip(self.specs, joint, strict=True):
            choices.append(spec.options.get(node, (node,)))
        out: list[tuple[Joint, int]] = []
        for nodes in itertools.product(*choices):
            nxt: list[Local] = []
            cost = 0
            ok = True
            for spec, (node, energy), target in zip(self.specs, joint, nodes, strict=True):
                if not spec.energy:
                    nxt.append((target, None))
                    continue
                assert energy is not None
                if target != node:
                    level = energy - spec.move_cost
                    spent = spec.move_cost
                elif spec.rate is not None and (
                    node in spec.static
                    or any(joint[j][0] == node and nodes[j] == node for j in spec.partners)
                ):
                    level = min(spec.capacity, energy + spec.rate)
                    spent = 0
                else:
                    level = energy - spec.wait_cost
                    spent = spec.wait_cost
                if level < 0:
                    ok = False
                    break
                nxt.append((target, level))
                cost += spent
            if ok:
                out.append((tuple(nxt), cost))
        self._succ[joint] = out
        return out

    def step_cost(self, before: Joint, after: Joint) -> int | None:
        """The energy a transition spends, or ``None`` if it is not a transition."""
        for nxt, cost in self.successors(before):
            if nxt == after:
                return cost
        return None

    def in_sync(self, i: int, joint: Joint) -> bool:
        if self.ranged_rule[i]:
            nodes = tuple(n for n, _ in joint)
            found = self._ranged_memo.get((i, nodes))
            if found is None:
                found = sync_by_hand(self.mission, self._names[i], nodes)
                self._ranged_memo[(i, nodes)] = found
            return found
        rule = self.rules[i]
        if not rule:
            return True
        node = joint[i][0]
        for region, partner in rule:
            if region is not None and node in region:
                return True
            if partner is not None and joint[partner][0] == node:
                return True
        return False

    def site_mask(
        self, sites: list[tuple[frozenset[str], frozenset[str] | None, int]], joint: Joint
    ):
        """The sites ``joint`` satisfies: at least ``count`` agents of the kinds on the nodes."""
        mask = 0
        for b, (nodes, kinds, count) in enumerate(sites):
            if _on_site(self.specs, joint, nodes, kinds) >= count:
                mask |= 1 << b
        return mask


def _on_site(
    specs: list[_AgentSpec], joint: Joint, nodes: frozenset[str], kinds: frozenset[str] | None
) -> int:
    """How many agents of ``joint`` (of ``kinds``, if given) stand on ``nodes``."""
    return sum(
        1
        for spec, (node, _) in zip(specs, joint, strict=True)
        if node in nodes and (kinds is None or spec.kind in kinds)
    )


# -- sync by hand (range links and relays) ----------------------------------------------------


def graph_hops(graph: Graph, source: str) -> dict[str, int]:
    """Shortest path lengths (in edges) from ``source`` on the *whole* graph (every edge, not
    an agent's own nodes: a radio link does not follow roads), by breadth-first search over
    the edge list; unreachable nodes are absent."""
    adjacent: dict[str, list[str]] = {v: [] for v in graph.nodes}
    for a, b in graph.edges:
        adjacent[a].append(b)
        adjacent[b].append(a)
    dist = {source: 0}
    queue = [source]
    while queue:
        nxt = []
        for v in queue:
            for u in adjacent[v]:
                if u not in dist:
                    dist[u] = dist[v] + 1
                    nxt.append(u)
        queue = nxt
    return dist


def ranged(graph: Graph, metres: float | None, hops: int | None, a: str, b: str) -> bool:
    """Whether nodes ``a`` and ``b`` are within a range of ``metres`` (Euclidean distance of
    the coordinates, ``math.dist`` as docs/semantics.md says) or ``hops`` (shortest path on the
    whole graph)."""
    if metres is not None:
        (xa, ya), (xb, yb) = graph.coords[a], graph.coords[b]
        return math.dist((xa, ya), (xb, yb)) <= metres
    assert hops is not None
    found = graph_hops(graph, a).get(b)
    return found is not None and found <= hops


def relayed_by_hand(mission: Mission, agent: str, nodes: Sequence[str], clause: Relay) -> bool:
    """A relay clause (docs/semantics.md, "Relays"): the communication graph over all agents
    (an edge where two agents' nodes are within the relay's range), breadth-first from
    ``agent``; in sync when a grounded agent (no sync rule, or a node within range of a node
    of the ground region) is at most ``max_relays + 1`` edges away (itself: 0 edges)."""
    g = mission.graph
    names = [a.name for a in mission.agents]

    def grounded(j: int) -> bool:
        if not mission.sync.get(names[j]):
            return True
        ground = clause.ground or frozenset()
        return any(ranged(g, clause.metres, clause.hops, nodes[j], x) for x in sorted(ground))

    start = names.index(agent)
    dist = {start: 0}
    queue = [start]
    while queue:
        nxt = []
        for i in queue:
            for j in range(len(names)):
                if j not in dist and ranged(g, clause.metres, clause.hops, nodes[i], nodes[j]):
                    dist[j] = dist[i] + 1
                    nxt.append(j)
        queue = nxt
    most = None if clause.max_relays is None else clause.max_relays + 1
    return any(grounded(j) and (most is None or d <= most) for j, d in dist.items())


def sync_by_hand(mission: Mission, agent: str, nodes: Sequence[str]) -> bool:
    """Whether the agents standing on ``nodes`` (one per agent, in the mission's order) put
    ``agent`` in ``X^agent_sync`` (no rule: always): every clause kind of docs/semantics.md
    from the raw mission data."""
    rule = mission.sync.get(agent, ())
    if not rule:
        return True
    names = [a.name for a in mission.agents]
    node = nodes[names.index(agent)]
    for clause in rule:
        if isinstance(clause, AtRegion) and node in clause.nodes:
            return True
        if isinstance(clause, WithAgent) and nodes[names.index(clause.agent)] == node:
            return True
        if isinstance(clause, InRange):
            other = nodes[names.index(clause.agent)]
            if ranged(mission.graph, clause.metres, clause.hops, node, other):
                return True
        if isinstance(clause, Relay) and relayed_by_hand(mission, agent, nodes, clause):
            return True
    return False


_MODELS: dict[int, tuple[Mission, Model]] = {}


def model_of(mission: Mission) -> Model:
    """One :class:`Model` per mission (it is a function of the mission alone; its successor
    cache only grows), so that :func:`all_plans` and :func:`joints_cost`, called once per
    planning problem and once per plan, do not rebuild it every time."""
    found = _MODELS.get(id(mission))
    if found is not None and found[0] is mission:
        return found[1]
    if len(_MODELS) > 256:
        _MODELS.clear()
    model = Model(mission)
    _MODELS[id(mission)] = (mission, model)
    return model


@dataclass(frozen=True)
class Answer:
    """What the exhaustive search found."""

    feasible: bool
    makespan: int | None
    energy: int | None
    states: int  # joint states explored (for sizing the random scenarios)


def to_joint(states: tuple[AgentState, ...]) -> Joint:
    return tuple((s.node, s.energy) for s in states)


def _fixed_and_sync(
    problem: PlanningProblem,
) -> tuple[dict[int, list[tuple[int, Local]]], dict[int, list[int]]]:
    """Φ as ``step -> [(agent index, state)]`` and Ψ as ``step -> [agent index]``."""
    names = [a.name for a in problem.mission.agents]
    frozen: dict[int, list[tuple[int, Local]]] = {}
    for phi in problem.frozen:
        i = names.index(phi.agent)
        for j, s in enumerate(phi.states):
            frozen.setdefault(phi.first + j, []).append((i, (s.node, s.energy)))
    psi: dict[int, list[int]] = {}
    for req in problem.sync:
        psi.setdefault(req.step, []).append(names.index(req.agent))
    return frozen, psi


def brute_force(problem: PlanningProblem) -> Answer:
    """Exhaustive optimum of ``problem`` (both objectives at once)."""
    mission = problem.mission
    model = Model(mission)
    k, horizon = problem.step, mission.horizon
    frozen, psi = _fixed_and_sync(problem)
    bad_steps = [t for t in list(frozen) + list(psi) if not k <= t <= horizon]
    if bad_steps:
        return Answer(False, None, None, 0)

    def allowed(t: int, joint: Joint) -> bool:
        for i, s in frozen.get(t, ()):
            if joint[i] != s:
                return False
        return all(model.in_sync(i, joint) for i in psi.get(t, ()))

    start = to_joint(problem.start)
    layers: list[set[Joint]] = [{start} if allowed(k, start) else set()]
    for t in range(k + 1, horizon + 1):
        layer: set[Joint] = set()
        for joint in layers[-1]:
            for nxt, _ in model.successors(joint):
                if nxt not in layer and allowed(t, nxt):
                    layer.add(nxt)
        layers.append(layer)
    explored = sum(len(layer) for layer in layers)
    alive: list[set[Joint]] = [set() for _ in layers]
    alive[-1] = set(layers[-1])
    for t in range(len(layers) - 2, -1, -1):
        later = alive[t + 1]
        alive[t] = {j for j in layers[t] if any(n in later for n, _ in model.successors(j))}
    if not alive[0]:
        return Answer(False, None, None, explored)

    sites = [
        (frozenset(s.nodes), None if s.kinds is None else frozenset(s.kinds), s.count)
        for s in problem.sites
    ]
    full = (1 << len(sites)) - 1
    best_makespan: int | None = None
    cost: dict[tuple[Joint, int], int] = {(start, model.site_mask(sites, start)): 0}
    masks: dict[Joint, int] = {}
    for t in range(k, horizon + 1):
        if best_makespan is None and any(mask == full for _, mask in cost):
            best_makespan = t
        if t == horizon:
            break
        later = alive[t - k + 1]
        nxt_cost: dict[tuple[Joint, int], int] = {}
        for (joint, mask), c in cost.items():
            for nxt, spent in model.successors(joint):
                if nxt not in later:
                    continue
                m2 = masks.get(nxt)
                if m2 is None:
                    m2 = masks[nxt] = model.site_mask(sites, nxt)
                key = (nxt, mask | m2)
                old = nxt_cost.get(key)
                if old is None or c + spent < old:
                    nxt_cost[key] = c + spent
        cost = nxt_cost
    if best_makespan is None:
        return Answer(False, None, None, explored)
    energy = min(c for (_, mask), c in cost.items() if mask == full)
    return Answer(True, best_makespan, energy, explored)


# -- independent checks of a returned plan ----------------------------------------------------


def plan_cost(problem: PlanningProblem, plan: JointPlan) -> tuple[int, int]:
    """``(makespan, energy)`` of ``plan`` computed by hand; raises ``AssertionError`` if the
    plan is not a trajectory answering ``problem``."""
    mission = problem.mission
    model = Model(mission)
    names = [a.name for a in mission.agents]
    assert plan.agents == tuple(names)
    assert plan.start == problem.step and plan.end == mission.horizon
    joints = [to_joint(plan.at(t)) for t in range(plan.start, plan.end + 1)]
    assert joints[0] == to_joint(problem.start)
    energy = 0
    for t, (a, b) in enumerate(itertools.pairwise(joints), start=problem.step):
        spent = model.step_cost(a, b)
        assert spent is not None, f"step {t}->{t + 1} is not a transition: {a} -> {b}"
        energy += spent
    for phi in problem.frozen:
        i = names.index(phi.agent)
        for j, s in enumerate(phi.states):
            assert joints[phi.first + j - problem.step][i] == (s.node, s.energy)
    for req in problem.sync:
        assert model.in_sync(names.index(req.agent), joints[req.step - problem.step])
    visits = []
    for s in problem.sites:
        first = None
        for t, joint in enumerate(joints, start=problem.step):
            if _on_site(model.specs, joint, s.nodes, s.kinds) >= s.count:
                first = t
                break
        assert first is not None, f"site {s.id} is never visited"
        visits.append(first)
    return max(visits, default=problem.step), energy


def random_trajectory(
    mission: Mission, start: Joint, steps: int, rng: random.Random
) -> list[Joint]:
    """A random joint trajectory of ``steps`` transitions from ``start`` (shorter if stuck)."""
    model = Model(mission)
    out = [start]
    for _ in range(steps):
        succ = model.successors(out[-1])
        if not succ:
            break
        out.append(rng.choice(succ)[0])
    return out


def as_states(joint: Joint) -> tuple[AgentState, ...]:
    return tuple(AgentState(node, energy) for node, energy in joint)


# -- every feasible plan (for the canonical order) --------------------------------------------


def all_plans(problem: PlanningProblem, limit: int = 20_000) -> list[list[Joint]] | None:
    """Every joint trajectory answering ``problem`` (from ``problem.step`` to the horizon), or
    ``None`` if there are more than ``limit`` of them.

    A forward pass over ``(joint, visited-site mask)`` counts the trajectories; a backward pass
    keeps the pairs that reach the full mask at the horizon; a depth-first walk over those lists
    the trajectories (each walk ends in a plan, so the walk costs what the plans do).
    """
    mission = problem.mission
    model = model_of(mission)
    k, horizon = problem.step, mission.horizon
    frozen, psi = _fixed_and_sync(problem)

    def allowed(t: int, joint: Joint) -> bool:
        if any(joint[i] != s for i, s in frozen.get(t, ())):
            return False
        return all(model.in_sync(i, joint) for i in psi.get(t, ()))

    sites = [
        (frozenset(s.nodes), None if s.kinds is None else frozenset(s.kinds), s.count)
        for s in problem.sites
    ]
    full = (1 << len(sites)) - 1
    start = to_joint(problem.start)
    if not allowed(k, start):
        return []
    Node = tuple[Joint, int]
    layers: list[dict[Node, int]] = [{(start, model.site_mask(sites, start)): 1}]
    for t in range(k + 1, horizon + 1):
        layer: dict[Node, int] = {}
        for (joint, mask), count in layers[-1].items():
            for nxt, _ in model.successors(joint):
                if allowed(t, nxt):
                    key = (nxt, mask | model.site_mask(sites, nxt))
                    layer[key] = layer.get(key, 0) + count
        layers.append(layer)
    if sum(c for (_, mask), c in layers[-1].items() if mask == full) > limit:
        return None
    useful: list[set[Node]] = [set() for _ in layers]
    useful[-1] = {n for n in layers[-1] if n[1] == full}
    for t in range(len(layers) - 2, -1, -1):
        later = useful[t + 1]
        for joint, mask in layers[t]:
            nexts = (
                (nxt, mask | model.site_mask(sites, nxt))
                for nxt, _ in model.successors(joint)
                if allowed(k + t + 1, nxt)
            )
            if any(n in later for n in nexts):
                useful[t].add((joint, mask))
    out: list[list[Joint]] = []

    def walk(path: list[Joint], mask: int) -> None:
        t = len(path) - 1
        if t == len(layers) - 1:
            out.append(list(path))
            return
        for nxt, _ in model.successors(path[-1]):
            m2 = mask | model.site_mask(sites, nxt)
            if (nxt, m2) in useful[t + 1] and allowed(k + t + 1, nxt):
                path.append(nxt)
                walk(path, m2)
                path.pop()

    if useful[0]:
        walk([start], model.site_mask(sites, start))
    return out


def joints_cost(problem: PlanningProblem, joints: list[Joint]) -> tuple[int, int]:
    """``(makespan, energy)`` of a trajectory from :func:`all_plans`, by hand."""
    model = model_of(problem.mission)
    energy = 0
    for a, b in itertools.pairwise(joints):
        spent = model.step_cost(a, b)
        assert spent is not None
        energy += spent
    visits = []
    for s in problem.sites:
        visits.append(
            next(
                t
                for t, joint in enumerate(joints, start=problem.step)
                if _on_site(model.specs, joint, s.nodes, s.kinds) >= s.count
            )
        )
    return max(visits, default=problem.step), energy
