"""n-step backward reachability, n-step recoverability and Algorithm 2 (recovery at the agent).

Everything here works on the agent's *own* transition system ``S_i`` (static recharge only).
In ``S_i`` more energy never hurts: from ``(v, e)`` every path open to ``(v, e')`` with
``e' <= e`` is open too and keeps at least as much energy. So "reach a state dominating the
planned one" (same node, energy >= planned) is decided per node by one energy threshold, and
forward exploration needs to keep only the highest energy per node.

Tie-break (documented in docs/semantics.md): among all shortest recovery paths, Algorithm 2
takes the one whose node sequence is lexicographically least in the graph's node order.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from syncguard.model.agents import Agent
from syncguard.model.exceptions import BudgetExceeded
from syncguard.model.graph import Graph
from syncguard.model.state import AgentPlan, AgentState
from syncguard.model.transitions import next_nodes, own_successors

Thresholds = dict[str, int]
"""Per node, the least energy from which the target can still be reached (0 without energy)."""


def _level(state: AgentState) -> int:
    return 0 if state.energy is None else state.energy


def all_states(agent: Agent) -> tuple[AgentState, ...]:
    """Every state of ``S_i``, nodes in name order and energies ascending."""
    if agent.energy is None:
        return tuple(AgentState(v) for v in sorted(agent.nodes))
    cap = agent.energy.capacity
    return tuple(AgentState(v, e) for v in sorted(agent.nodes) for e in range(cap + 1))


def _preimage_thresholds(agent: Agent, graph: Graph, target: Thresholds) -> Thresholds:
    """Thresholds one step earlier: least energy at each node to reach ``target`` next step."""
    energy = agent.energy
    out: Thresholds = {}
    for v in agent.nodes:
        best: int | None = None
        for u in next_nodes(agent, graph, v):
            if u not in target:
                continue
            if energy is None:
                need = 0
            elif u != v:
                need = target[u] + energy.move_cost
            elif energy.recharge is not None and v in energy.recharge.at:
                need = max(0, target[u] - energy.recharge.rate)
            else:
                need = target[u] + energy.wait_cost
            if energy is not None and need > energy.capacity:
                continue
            if best is None or need < best:
                best = need
        if best is not None:
            out[v] = best
    return out


def backward_thresholds(agent: Agent, graph: Graph, target: AgentState, n: int) -> list[Thresholds]:
    """``[B_0, ..., B_n]`` where ``B_j`` says from which states a state dominating ``target``
    is reachable in exactly ``j`` transitions."""
    layers: list[Thresholds] = [{target.node: _level(target)}]
    for _ in range(n):
        layers.append(_preimage_thresholds(agent, graph, layers[-1]))
    return layers


def reach_n(
    agent: Agent, graph: Graph, target: AgentState, n: int, *, dominating: bool = False
) -> frozenset[AgentState]:
    """``Reach_n(target)``: states of ``S_i`` from which ``n`` transitions lead to ``target``.

    With ``dominating=True``, to a state at ``target``'s node with at least its energy (the
    rejoin condition of docs/design.md §3).

    Raises
    ------
    ValueError
        If ``n < 0``.
    """
    if n < 0:
        raise ValueError("n must be >= 0")
    if dominating:
        last = backward_thresholds(agent, graph, target, n)[-1]
        return frozenset(
            s for s in all_states(agent) if s.node in last and _level(s) >= last[s.node]
        )
    layer = frozenset({target})
    states = all_states(agent)
    for _ in range(n):
        layer = frozenset(
            s for s in states if any(t in layer for t in own_successors(agent, graph, s))
        )
    return layer


@dataclass(frozen=True)
class Recovery:
    """Algorithm 2's answer: from ``path[0] = ζ_i(step)``, ``n_star`` transitions back onto the
    eigen plan; ``path[-1]`` dominates the eigen plan's state at ``step + n_star``."""

    agent: str
    step: int
    n_star: int
    path: tuple[AgentState, ...]


def least_recovery_steps(
    agent: Agent, graph: Graph, state: AgentState, eigen: AgentPlan, step: int
) -> int | None:
    """Least ``n >= 1`` with ``state ∈ Reach_n(eigen(step + n))`` (dominating), ``step + n``
    within the plan; ``None`` if there is none."""
    frontier: dict[str, int] = {state.node: _level(state)}
    for n in range(1, eigen.end - step + 1):
        nxt: dict[str, int] = {}
        for node, level in frontier.items():
            here = AgentState(node, None if agent.energy is None else level)
            for s in own_successors(agent, graph, here):
                lv = _level(s)
                if nxt.get(s.node, -1) < lv:
                    nxt[s.node] = lv
        frontier = nxt
        planned = eigen.at(step + n)
        if planned.node in frontier and frontier[planned.node] >= _level(planned):
            return n
        if not frontier:
            return None
    return None


def recover(
    agent: Agent, graph: Graph, state: AgentState, eigen: AgentPlan, step: int
) -> Recovery | None:
    """Algorithm 2: the shortest path from ``state`` (at ``step``) that rejoins ``eigen``,
    lexicographically least in node order among the shortest; ``None`` if none exists."""
    n_star = least_recovery_steps(agent, graph, state, eigen, step)
    if n_star is None:
        return None
    layers = backward_thresholds(agent, graph, eigen.at(step + n_star), n_star)
    path = [state]
    for remaining in range(n_star - 1, -1, -1):
        want = layers[remaining]
        for s in own_successors(agent, graph, path[-1]):
            if s.node in want and _level(s) >= want[s.node]:
                path.append(s)
                break
        else:  # pragma: no cover - the forward search said a path exists
            raise AssertionError("recovery path reconstruction failed")
    return Recovery(agent.name, step, n_star, tuple(path))


def _useful_successors(
    agent: Agent, graph: Graph, state: AgentState, want: Thresholds
) -> Iterator[AgentState]:
    """Own successors of ``state`` (node order) that still meet the thresholds ``want``."""
    for s in own_successors(agent, graph, state):
        if s.node in want and _level(s) >= want[s.node]:
            yield s


def shortest_recoveries(
    agent: Agent,
    graph: Graph,
    state: AgentState,
    eigen: AgentPlan,
    step: int,
    *,
    limit: int = 1000,
) -> tuple[Recovery, ...] | None:
    """Every shortest recovery path Algorithm 2 could pick, least first.

    A path starts at ``state`` (at ``step``), takes ``n_star`` transitions of the agent's own
    system ``S_i`` (``n_star`` as in :func:`least_recovery_steps`) and ends dominating
    ``eigen.at(step + n_star)``. Only successors from which the rejoin is still reachable are
    followed (the :func:`backward_thresholds` layers), so every branch explored yields a path.

    Parameters
    ----------
    agent, graph
        The agent and the graph; together they define ``S_i``.
    state
        The realized (disturbed) state at ``step``.
    eigen
        The agent's eigen plan to rejoin.
    step
        The absolute step of ``state``.
    limit
        The most paths returned; more than this is an error (see Raises).

    Returns
    -------
    tuple of Recovery or None
        ``None`` if the agent cannot recover (exactly when :func:`recover` gives ``None``).
        Otherwise every distinct path (distinct state sequences), in lexicographic order of
        ``(node index in graph order, energy)`` along the path; the first is :func:`recover`'s
        answer. Within one step each successor has its own node, so this is the node order.

    Raises
    ------
    BudgetExceeded
        If there are more than ``limit`` shortest recovery paths.
    ValueError
        If ``limit < 1``.
    """
    if limit < 1:
        raise ValueError("limit must be >= 1")
    n_star = least_recovery_steps(agent, graph, state, eigen, step)
    if n_star is None:
        return None
    layers = backward_thresholds(agent, graph, eigen.at(step + n_star), n_star)
    found: list[Recovery] = []
    path = [state]
    # stack[j] yields the useful successors of path[j]; depth-first in node order.
    stack = [_useful_successors(agent, graph, state, layers[n_star - 1])]
    while stack:
        nxt = next(stack[-1], None)
        if nxt is None:
            stack.pop()
            path.pop()
            continue
        path.append(nxt)
        remaining = n_star - (len(path) - 1)
        if remaining > 0:
            stack.append(_useful_successors(agent, graph, nxt, layers[remaining - 1]))
            continue
        if len(found) == limit:
            raise BudgetExceeded(
                f"more than {limit} shortest recovery paths for agent {agent.name!r} "
                f"from {state} at step {step}"
            )
        found.append(Recovery(agent.name, step, n_star, tuple(path)))
        path.pop()
    return tuple(found)


def recoverable_within(
    agent: Agent, graph: Graph, state: AgentState, eigen: AgentPlan, step: int, n: int
) -> bool:
    """Whether the disturbance ``state`` at ``step`` is ``n``-step recoverable: Algorithm 2
    rejoins ``eigen`` within at most ``n`` steps."""
    least = least_recovery_steps(agent, graph, state, eigen, step)
    return least is not None and least <= n


def deviates(state: AgentState, planned: AgentState) -> bool:
    """Whether a realized state is off its plan (not dominating the planned state)."""
    return not state.dominates(planned)
