"""An explicit-state checker of the six properties of docs/design.md §5, written apart from the
verifier.

Nothing here imports ``syncguard.verifier``. The system under check is the reference executor
(``syncguard.executor.Executor``) driven by the project's planner (``syncguard.planner.
SyncPlanner``); what is re-implemented here, as plain enumeration, is

- the quantification over disturbance sequences: every set of at most ``max_events`` events of
  the envelope (at most one per agent and step, steps in the window, a node within ``radius``
  hops of the intended node along the agent's nodes, an energy loss ``0..energy_loss``, never
  the no-change event), each sequence run by the executor *from scratch* — no prefix sharing,
  no search state kept between runs;
- the properties themselves, judged on each finished run, and the aggregation of the runs'
  judgements into a status (``holds`` / ``violated`` / ``vacuous``).

The one concession to speed is :class:`MemoPlanner`: the planner is a deterministic function of
the request (``SyncPlanner``'s contract), so its answers are remembered under the *whole* request
(every field, not the verifier's planning-problem key). That changes no answer.

Readings (docs/design.md §3–§5, docs/semantics.md):

- ``X^i_sync`` (:func:`in_sync_rule`, for ``k*``) is computed by hand, by the exhaustive
  planner's ``sync_by_hand`` (tests/bruteforce_planner.py): ``at:`` and ``with:``;
  range links by the Euclidean distance of the node coordinates (``math.dist``) or the
  shortest path on the whole graph (breadth-first search over the edge list); relays by a
  breadth-first search over the agents' communication graph (an edge where two agents are
  within the relay's range), grounded agents (no sync rule, or within range of a node of the
  ground region) at most ``max_relays + 1`` edges away. ``Mission.in_sync`` is not called.

- ``τ^f_plan`` is the plan the planner holds after step ``f`` (``records[f].plan``); ``k*_i`` is
  the first step ``> f`` at which it puts the joint state in ``X^i_sync``; ``Ξ_f`` is the
  planner's working set at ``f``.
- A *disturbance* at ``κ`` is any agent whose realized state at ``κ`` is off its eigen plan —
  in the records: a recovery (``n*``), an unrecoverable deviation, or a loss (no ``n*``). It is
  ``n``-step recoverable when ``n*`` exists and ``n* <= n``.
- ``sync``: hypothesis over every agent's disturbances at ``κ ∈ [f, k*]`` (bound ``k* − κ``);
  conclusion: the agent is among the synced agents at exactly ``k*``.
- ``satisfaction``: ``k'`` = the last step in ``[f, k*]`` at which the plan puts the agent on a
  site of ``Ξ_f`` (allowed kind), ``X̂'`` that site (first in ``Ξ_f`` order on a tie);
  hypothesis over the agent's own disturbances at ``κ ∈ [f, k']`` (bound ``k' − κ``);
  conclusion: at exactly ``k'`` the agent is not lost and its realized node is in ``X̂'``.
- ``theorem2``: condition 1 = no site added after ``f`` (else vacuous); ``i_max`` = argmax of
  ``k'_i`` (the first listed agent on a tie); conditions 2 and 3 = ``i_max``'s disturbances at
  ``κ ∈ [f, k*_{i_max}]`` within ``k*_{i_max} − κ`` and at ``κ ∈ [f, k'_max]`` within
  ``k'_max − κ``. ``theorem1``: only the undisturbed run, vacuous if a task update happens after
  ``f``. Both conclude: every site of ``Ξ_f`` is visited at some step of ``[f, H]`` by an agent
  of an allowed kind that is not lost at that step (an agent lost only in sub-step 6 — in sync,
  unrecoverable, no new plan — still stood there at that step, docs/semantics.md).
- ``recoverability``: every single event at every step of the undisturbed run; bound
  ``max_steps``, or (``until_sync``) the steps from the event's step to the agent's next sync
  step (``>`` the event's step) of the plan held before the step, no bound when there is none
  or the agent is always in sync (then it need only be recoverable at all). An event that
  leaves the agent on its eigen plan (it dominates the planned state) is not a disturbance: it
  needs no recovery (``n = 0``).

Aggregation: ``violated`` if any run violates; ``holds`` if some run meets hypothesis and
conclusion and none violates; ``vacuous`` otherwise (every run excluded by the hypothesis, or
the step the conclusion speaks of does not exist).

``plans: every-optimal`` (``Spec.plans``; docs/design.md §5, "Plan quantifier") widens the runs
to every choice the paper leaves open, again by plain enumeration and without the verifier's
or src's lists of choices:

- at every planning call, every plan an optimal 𝒪 could return: :class:`OptimalPlanner` builds
  the call's problem (``syncguard.planner.planning_problem``, the definition of Alg. 1/3's Φ
  and Ψ), lists every plan answering it by ``tests/bruteforce_planner.py:all_plans`` and keeps
  those of least ``joints_cost`` (makespan or energy, as the problem's objective says); no
  plan: one answer without a plan. When ``all_plans`` gives up (more than 20 000 plans to
  list), or more than 1000 plans are optimal (the verifier's own limit, beyond which it
  answers unknown), the check answers ``too-many`` (:class:`TooManyChoices`);
- at every recovery, every shortest recovery path: :func:`brute_recovery_paths`, the least
  ``n >= 1`` (up to the eigen plan's end) for which some sequence of ``n`` transitions of the
  agent's own system (``syncguard.model.own_successors``) from the disturbed state ends
  dominating ``eigen.at(step + n)``, and every such sequence (``path[0]`` the disturbed state);
  it is handed to the executor as ``recovery_paths=``;
- the runs are the leaves of a depth-first walk over (events, choice) pairs: at each step every
  set of events the envelope allows around the intended nodes *of that branch* (within what is
  left of ``max_events``; the executor refuses those that cannot happen), and for each every
  state ``Executor.branches`` gives (the product of the recovery paths and the planner's
  answers), runs with fewer events first. Each run is judged by :func:`judge_run` and the
  judgements are aggregated as above. Three shortcuts, none of which changes a status: a
  branch ends as soon as its judgement is settled (:func:`settled_judgement`: ``judge_run``
  reads nothing later for it); a state equal to one met before in every field but its records
  (:func:`run_state`, taken field by field) and in what the judgement reads of its records
  (:func:`judged_view`) is not explored again (same future, judged alike); and the walk ends at
  the first violating run (the status is then ``violated`` whatever the other runs say). The
  walk keeps each branch's (immutable) executor state instead of re-running its prefix from
  step 0 for every run (that would cost the size of the tree times its depth); the first run,
  the violating one and every 256th are re-run from step 0 by their choice indices and must
  give the same records (:meth:`ChoiceSystem.replay`), and those that were settled early are
  finished (no events, first branches) to check that the rest changes nothing. There is no
  folding of plans that differ only where nothing reads them (the verifier's free tails):
  every optimal plan is its own branch.
- ``recoverability``: every single event at every step of every undisturbed run (every plan
  choice, and every recovery path of the deviations a run may have without events), the
  recovery measured on the state after the event's step (``n*`` does not depend on which
  shortest path is taken; the planner is not asked at that step: the bound reads the plan
  held before it).
"""

from __future__ import annotations

import dataclasses
import itertools
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from bruteforce_planner import all_plans, as_states, joints_cost, sync_by_hand
from syncguard.executor import ExecState, Executor, StepRecord
from syncguard.model import (
    Agent,
    AgentPlan,
    AgentState,
    DisturbanceError,
    DisturbanceEvent,
    Graph,
    JointPlan,
    JointState,
    Mission,
    PlanRequest,
    PlanResponse,
    Recovery,
    own_successors,
)
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import SyncPlanner, planning_problem

LATE_LOSS_STANDS = True
"""docs/semantics.md: an agent lost only in sub-step 6 "did satisfy and upload at that step".
(Set to ``False`` to take the other reading, where it counts as lost at that step already.)"""

PROPERTY_NAMES = ("plan", "theorem1", "sync", "satisfaction", "theorem2", "recoverability")


@dataclass(frozen=True)
class Spec:
    """A property and its parameters (the fields of a scenario's ``check:`` entry)."""

    name: str
    agent: str | None = None
    from_step: int = 0
    assume: str | None = None
    max_steps: int | None = None
    until_sync: bool = False
    plans: str = "own"  # or "every-optimal"

    @property
    def hypothesis(self) -> bool:
        return self.assume != "none"


@dataclass
class Result:
    """The checker's verdict with what it saw."""

    status: str
    runs: int = 0
    kinds: Counter[str] = field(default_factory=Counter)
    reasons: list[str] = field(default_factory=list)
    violating_events: tuple[DisturbanceEvent, ...] | None = None
    notes: list[str] = field(default_factory=list)  # where a neighbouring reading differs
    violating_records: tuple[StepRecord, ...] | None = None  # (every-optimal) the first such run
    choice_points: int = 0  # (every-optimal) states with more than one branch


# -- the system under check -------------------------------------------------------------------


class MemoPlanner:
    """``SyncPlanner`` with its answers remembered under the whole request."""

    def __init__(self, mission: Mission) -> None:
        self.inner = SyncPlanner(mission)
        self.memo: dict[object, PlanResponse] = {}

    def plan(self, request: PlanRequest) -> PlanResponse:
        key = (
            request.step,
            request.estimate,
            request.in_sync,
            tuple(sorted(request.beliefs.items())),
            request.previous,
            request.working_set,
        )
        if key not in self.memo:
            self.memo[key] = self.inner.plan(request)
            self.inner.calls.clear()
        return self.memo[key]


def with_algorithm(mission: Mission, algorithm: str) -> Mission:
    """The same mission planned by ``algorithm``."""
    if mission.planner.algorithm == algorithm:
        return mission
    planner = dataclasses.replace(mission.planner, algorithm=algorithm)
    return dataclasses.replace(mission, planner=planner)


class System:
    """Runs a mission from scratch under a given event sequence."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.planner = MemoPlanner(mission)
        self.executions = 0

    def run(
        self, events: Sequence[DisturbanceEvent], upto: int | None = None
    ) -> tuple[StepRecord, ...] | None:
        """The records of the run with ``events`` from step 0 to the horizon (or ``upto``);
        ``None`` if the executor refuses an event (it cannot happen in that run)."""
        self.executions += 1
        executor = Executor(self.mission, self.planner)
        last = self.mission.horizon if upto is None else upto
        try:
            state = executor.init()
            while not state.finished and state.step < last:
                k = state.step + 1
                state = executor.step(state, [e for e in events if e.step == k])
        except DisturbanceError:
            return None
        return state.records


# -- the envelope, enumerated -----------------------------------------------------------------


def hop_ball(mission: Mission, agent: str, source: str, radius: int) -> list[str]:
    """Nodes at most ``radius`` hops from ``source`` along the agent's nodes, in node order."""
    allowed = mission.agent(agent).nodes
    if source not in allowed:
        return []
    adjacent: dict[str, set[str]] = {v: set() for v in mission.graph.nodes}
    for a, b in mission.graph.edges:
        adjacent[a].add(b)
        adjacent[b].add(a)
    reached = {source}
    frontier = {source}
    for _ in range(radius):
        frontier = {u for v in frontier for u in adjacent[v] if u in allowed} - reached
        reached |= frontier
    return [v for v in mission.graph.nodes if v in reached]


def candidate_events(
    mission: Mission, agent: str, step: int, intended_node: str
) -> list[DisturbanceEvent]:
    """Every event of the envelope for ``agent`` at ``step`` around ``intended_node``."""
    env = mission.envelope
    assert env is not None
    has_energy = mission.agent(agent).energy is not None
    losses = range(env.energy_loss + 1) if has_energy else range(1)
    out = []
    for node in hop_ball(mission, agent, intended_node, env.radius):
        for loss in losses:
            if node == intended_node and loss == 0:
                continue  # the no-change event is no disturbance
            out.append(DisturbanceEvent(step, agent, None if node == intended_node else node, loss))
    return out


def intended_node(system: System, prefix: Sequence[DisturbanceEvent], step: int, agent: str):
    """Where ``agent``'s eigen plan sends it at ``step`` after the events ``prefix`` (all at
    earlier steps); ``None`` if the run ended or the agent has no plan for ``step``."""
    records = system.run(prefix, upto=step - 1)
    if records is None or len(records) < step:
        return None
    eigen = records[step - 1].eigen[system.mission.index(agent)]
    if eigen is None or not eigen.start <= step <= eigen.end:
        return None
    return eigen.at(step).node


def disturbance_sequences(system: System) -> Iterator[tuple[DisturbanceEvent, ...]]:
    """Every candidate sequence of the envelope, by number of events then slot order. The
    executor still decides whether a sequence can happen (it refuses events of lost agents or
    of agents that cannot take their step)."""
    m = system.mission
    env = m.envelope
    yield ()
    if env is None or env.max_events == 0:
        return
    steps = range(max(1, env.first), min(env.last, m.horizon) + 1)
    agents = [a for a in m.agent_names if a in env.agents]
    slots = [(s, a) for s in steps for a in agents]
    for size in range(1, env.max_events + 1):
        for chosen in itertools.combinations(slots, size):
            yield from _assign(system, list(chosen), ())


def _assign(
    system: System, slots: list[tuple[int, str]], chosen: tuple[DisturbanceEvent, ...]
) -> Iterator[tuple[DisturbanceEvent, ...]]:
    if not slots:
        yield chosen
        return
    (step, agent), rest = slots[0], slots[1:]
    earlier = tuple(e for e in chosen if e.step < step)
    node = intended_node(system, earlier, step, agent)
    if node is None:
        return
    for event in candidate_events(system.mission, agent, step, node):
        yield from _assign(system, rest, (*chosen, event))


# -- every optimal plan and every shortest recovery path (plans: every-optimal) ---------------


class TooManyChoices(Exception):
    """The brute force cannot list a planning call's plans (``all_plans`` gave up), or a check
    has more runs than the checker's limit: the check answers ``too-many``."""


class OptimalPlanner:
    """Every plan an optimal 𝒪 could return, by the exhaustive planner: every plan answering
    the call's problem (``all_plans``) of least ``joints_cost`` in the problem's objective;
    one answer without a plan when none answers. Remembered per problem (the hint left out:
    it changes which plan 𝒪 returns, not which plans are optimal)."""

    def __init__(self, mission: Mission, *, limit: int = 20_000, optimal: int = 1000) -> None:
        self.mission = mission
        self.limit = limit
        self.optimal = optimal
        self.memo: dict[object, tuple[PlanResponse, ...]] = {}

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        problem = planning_problem(request)
        key = (
            problem.step,
            problem.start,
            problem.sites,
            problem.frozen,
            problem.sync,
            problem.objective,
        )
        found = self.memo.get(key)
        if found is None:
            found = self.memo[key] = self._answers(problem)
        return found

    def _answers(self, problem: PlanningProblem) -> tuple[PlanResponse, ...]:
        plans = all_plans(problem, limit=self.limit)
        if plans is None:
            raise TooManyChoices(
                f"more than {self.limit} plans answer the planning call of step {problem.step}"
            )
        if not plans:
            return (PlanResponse(None, "no plan answers the problem (brute force)"),)
        which = 0 if problem.objective == "makespan" else 1
        costs = [joints_cost(problem, joints)[which] for joints in plans]
        best = min(costs)
        if costs.count(best) > self.optimal:
            raise TooManyChoices(
                f"more than {self.optimal} optimal plans at the planning call of step "
                f"{problem.step}"
            )
        names = self.mission.agent_names
        return tuple(
            PlanResponse(JointPlan.from_states(problem.step, names, [as_states(j) for j in joints]))
            for joints, cost in zip(plans, costs, strict=True)
            if cost == best
        )

    def plan(self, request: PlanRequest) -> PlanResponse:
        return self.answers(request)[0]


class BlindPlanner:
    """Answers every call without a plan: for looking at sub-steps 1–2 of a step only."""

    def plan(self, request: PlanRequest) -> PlanResponse:
        return PlanResponse(None, "not asked")

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        return (self.plan(request),)


def own_paths(
    agent: Agent, graph: Graph, start: AgentState, n: int
) -> Iterator[tuple[AgentState, ...]]:
    """Every sequence of ``n`` transitions of the agent's own system from ``start``."""
    if n == 0:
        yield (start,)
        return
    for nxt in own_successors(agent, graph, start):
        for rest in own_paths(agent, graph, nxt, n - 1):
            yield (start, *rest)


def brute_recovery_paths(
    agent: Agent, graph: Graph, state: AgentState, eigen: AgentPlan, step: int
) -> tuple[Recovery, ...] | None:
    """Every shortest recovery path: the least ``n >= 1`` (with ``step + n`` in the plan) for
    which some ``n``-transition sequence from ``state`` ends dominating ``eigen.at(step + n)``,
    and all those sequences; ``None`` if there is no such ``n``."""
    for n in range(1, eigen.end - step + 1):
        target = eigen.at(step + n)
        found = [p for p in own_paths(agent, graph, state, n) if p[-1].dominates(target)]
        if found:
            return tuple(Recovery(agent.name, step, n, p) for p in found)
    return None


Judged = tuple[str, str]
"""A run's judgement: ``(kind, reason)`` as :func:`judge_run` gives it."""

RunPath = tuple[int, tuple[tuple[tuple[DisturbanceEvent, ...], int], ...]]
"""A run of the choice tree: the index of τ^0 among the optimal plans, then per step its events
and the index of the branch taken among ``Executor.branches``'."""


class ChoiceSystem:
    """Runs a mission under every choice: the brute-force optimal plans and recovery paths."""

    def __init__(self, mission: Mission, *, max_runs: int = 200_000) -> None:
        self.mission = mission
        self.max_runs = max_runs
        self.planner = OptimalPlanner(mission)
        self._paths: dict[object, tuple[Recovery, ...] | None] = {}
        self.executor = Executor(mission, self.planner, recovery_paths=self.recovery_paths)
        self.blind = Executor(mission, BlindPlanner(), recovery_paths=self.recovery_paths)
        self.replays = 0
        self.merged = 0

    def recovery_paths(
        self, agent: Agent, graph: Graph, state: AgentState, eigen: AgentPlan, step: int
    ) -> tuple[Recovery, ...] | None:
        key = (agent.name, state, eigen, step)
        if key not in self._paths:
            self._paths[key] = brute_recovery_paths(agent, graph, state, eigen, step)
        return self._paths[key]

    def walk(
        self,
        budget: int,
        settle: Callable[[ExecState], Judged | None] | None = None,
        *,
        exact: bool = False,
        view: Callable[[Sequence[StepRecord]], object] | None = None,
    ) -> Iterator[tuple[ExecState, RunPath, Judged | None]]:
        """Every state of every run with at most ``budget`` events, depth first (a state
        before its children; events in :func:`event_sets` order, then branches in order), with
        ``settle``'s judgement of it; a state with one is not extended (nothing later can
        change it). With ``exact``, a state from which ``budget`` events can no longer all
        happen (too few steps and agents left in the envelope) is not extended either.

        With ``view`` (what the judgement reads of the records), a state equal to one met
        before in every field but its records (:func:`run_state`: the executor reads nothing
        else, so they have the same futures) and in ``view`` of its records (so every
        extension is judged alike) is left out: the statuses cannot tell them apart."""
        roots = self.executor.init_branches()
        stack: list[tuple[ExecState, RunPath]] = [
            (state, (i, ())) for i, state in reversed(list(enumerate(roots)))
        ]
        env = self.mission.envelope
        seen: set[object] = set()
        while stack:
            state, path = stack.pop()
            if view is not None:
                key = (run_state(state), view(state.records))
                if key in seen:
                    self.merged += 1
                    continue
                seen.add(key)
            judged = None if settle is None else settle(state)
            yield state, path, judged
            if state.finished or judged is not None:
                continue
            left = budget - len(state.events)
            if exact and left > 0:
                assert env is not None
                steps = env.last - max(env.first, state.step + 1) + 1
                if max(0, steps) * len(env.agents) < left:
                    continue
            children: list[tuple[ExecState, RunPath]] = []
            for events in event_sets(self.mission, state, left):
                try:
                    after = self.executor.branches(state, events)
                except DisturbanceError:
                    continue  # this combination cannot happen in this run
                children.extend(
                    (s, (path[0], (*path[1], (events, j)))) for j, s in enumerate(after)
                )
            stack.extend(reversed(children))

    def runs(
        self,
        budget: int,
        settle: Callable[[ExecState], Judged | None],
        view: Callable[[Sequence[StepRecord]], object] | None = None,
    ) -> Iterator[tuple[ExecState, RunPath, Judged]]:
        """Every run, finished or settled, with its judgement: those with no event first, then
        those with exactly one, … up to ``budget`` (one walk per number of events, each
        counting only its own runs; at most :attr:`max_runs` runs, else
        :class:`TooManyChoices`)."""
        count = 0
        for exact in range(budget + 1):
            for state, path, judged in self.walk(exact, settle, exact=True, view=view):
                if judged is None and not state.finished:
                    continue
                assert judged is not None, "a finished run must be judged"
                if len(state.events) != exact:
                    continue  # a run of an earlier walk
                count += 1
                if count > self.max_runs:
                    raise TooManyChoices(f"more than {self.max_runs} runs")
                yield state, path, judged

    def finish(self, state: ExecState) -> ExecState:
        """The run from ``state`` on without events, taking the first branch at every step."""
        while not state.finished:
            state = self.executor.branches(state, ())[0]
        return state

    def replay(self, path: RunPath) -> ExecState:
        """The run of ``path`` again, from step 0."""
        self.replays += 1
        root, steps = path
        state = self.executor.init_branches()[root]
        for events, j in steps:
            state = self.executor.branches(state, events)[j]
        return state


def run_state(state: ExecState) -> tuple[object, ...]:
    """Every field of ``state`` but its records: what the executor's next steps read (it only
    appends to the records). Taken field by field, so a field added later is not left out."""
    return tuple(getattr(state, f.name) for f in dataclasses.fields(state) if f.name != "records")


def judged_view(mission: Mission, spec: Spec) -> Callable[[Sequence[StepRecord]], object]:
    """What :func:`judge_run` and :func:`settled_judgement` read of a run's records for
    ``spec``: at ``from``, ``Ξ_from`` and what they take from the plan made there (whether
    there is one; ``k*``, ``(k', X̂')``, ``(i_max, k*, k')`` as the property needs), and of
    every step the realized states, the synced agents, the recoveries' ``n*``, the
    unrecoverable and the lost agents (their abort records)."""
    f = spec.from_step

    def plan_facts(plan: JointPlan | None, work: Sequence[str]) -> object:
        if plan is None:
            return None
        if spec.name == "theorem2" and spec.hypothesis:
            return i_max_of(mission, plan, f, work)
        if spec.name in ("sync", "satisfaction"):
            assert spec.agent is not None
            ks = k_star(mission, plan, spec.agent, f)
            if spec.name == "sync" or ks is None:
                return ks
            return ks, k_prime(mission, plan, spec.agent, f, ks, work)
        return True  # the theorems' conclusions read Ξ_from only

    def view(records: Sequence[StepRecord]) -> object:
        at_from = None
        if len(records) > f:
            work = records[f].working_set
            at_from = (plan_facts(records[f].plan, work), work)
        steps = tuple(
            (
                r.step,
                r.realized,
                r.synced,
                tuple((x.agent, x.n_star) for x in r.recoveries),
                r.unrecoverable,
                r.lost,
            )
            for r in records
        )
        return at_from, steps

    return view


def event_sets(
    mission: Mission, state: ExecState, left: int
) -> Iterator[tuple[DisturbanceEvent, ...]]:
    """No event, then every set of at most ``left`` events of the envelope at the next step
    (at most one per agent), around the intended nodes of ``state``'s eigen plans."""
    yield ()
    env = mission.envelope
    k = state.step + 1
    if env is None or left <= 0 or not (max(1, env.first) <= k <= min(env.last, mission.horizon)):
        return
    options = []
    for agent in mission.agent_names:
        if agent not in env.agents:
            continue
        eigen = state.eigen[mission.index(agent)]
        if eigen is None or not eigen.start <= k <= eigen.end:
            continue
        events = candidate_events(mission, agent, k, eigen.at(k).node)
        if events:
            options.append(events)
    for size in range(1, min(left, len(options)) + 1):
        for chosen in itertools.combinations(options, size):
            yield from itertools.product(*chosen)


# -- reading plans and records ----------------------------------------------------------------


def in_sync_rule(mission: Mission, agent: str, joint: JointState) -> bool:
    """Whether ``joint`` is in ``X^agent_sync`` (no rule: always), by the exhaustive
    planner's own sync test (:func:`bruteforce_planner.sync_by_hand`: written from the docs,
    no model code)."""
    return sync_by_hand(mission, agent, tuple(s.node for s in joint))


def joint_at(plan: JointPlan, step: int) -> JointState:
    return tuple(p.states[step - p.start] for p in plan.plans)


def k_star(mission: Mission, plan: JointPlan, agent: str, f: int) -> int | None:
    for k in range(f + 1, plan.end + 1):
        if k >= plan.start and in_sync_rule(mission, agent, joint_at(plan, k)):
            return k
    return None


def on_site(mission: Mission, agent: str, node: str, site_id: str) -> bool:
    site = mission.site(site_id)
    kind = mission.agent(agent).kind
    return node in site.nodes and (site.kinds is None or kind in site.kinds)


def enough_on(mission: Mission, nodes: Sequence[str], site_id: str, skip: Sequence[str] = ()):
    """Whether the joint ``nodes`` (one per agent; agents in ``skip`` left out) have as many
    allowed agents on ``site_id`` as its ``count`` (a collaborative site; 1 otherwise)."""
    on = [
        a
        for a, node in zip(mission.agent_names, nodes, strict=True)
        if a not in skip and on_site(mission, a, node, site_id)
    ]
    return len(on) >= mission.site(site_id).count


def k_prime(
    mission: Mission, plan: JointPlan, agent: str, f: int, ks: int, sites: Sequence[str]
) -> tuple[int, str] | None:
    i = mission.agent_names.index(agent)
    for k in range(ks, f - 1, -1):
        node = joint_at(plan, k)[i].node
        for site_id in sites:
            joint = [x.node for x in joint_at(plan, k)]
            if on_site(mission, agent, node, site_id) and enough_on(mission, joint, site_id):
                return k, site_id
    return None


def disturbances(
    records: Sequence[StepRecord], first: int, last: int, agent: str | None
) -> list[tuple[int, str, int | None]]:
    """``(κ, agent, n*)`` of every disturbance at ``κ ∈ [first, last]`` (of ``agent``, or of
    anyone); ``n*`` is ``None`` when there is no recovery."""
    out = []
    for rec in records:
        if not first <= rec.step <= last:
            continue
        for r in rec.recoveries:
            out.append((rec.step, r.agent, r.n_star))
        for a in rec.unrecoverable:
            out.append((rec.step, a, None))
        for abort in rec.lost:
            if abort.agent is not None:
                out.append((rec.step, abort.agent, None))
    return [d for d in out if agent is None or d[1] == agent]


def all_recoverable(
    records: Sequence[StepRecord], first: int, target: int, agent: str | None
) -> bool:
    return all(
        n is not None and n <= target - k for k, _, n in disturbances(records, first, target, agent)
    )


def lost_by(records: Sequence[StepRecord], agent: str, step: int) -> bool:
    """Whether ``agent`` is lost at ``step`` as far as standing on a site goes: lost at an
    earlier step, or at ``step`` in sub-steps 1–3 (not the sub-step 6 loss of an agent that was
    in sync and unrecoverable when no new plan came)."""
    for rec in records[: step + 1]:
        for abort in rec.lost:
            if abort.agent != agent:
                continue
            late = rec.step == step and agent in rec.unrecoverable and agent in rec.synced
            if not (late and LATE_LOSS_STANDS):
                return True
    return False


def all_visited(mission: Mission, records: Sequence[StepRecord], f: int, sites: Sequence[str]):
    """The sites of ``sites`` no non-lost allowed agent's realized node visits in ``[f, H]``."""
    missing = []
    for site_id in sites:
        seen = False
        for rec in records[f:]:
            lost = [a for a in mission.agent_names if lost_by(records, a, rec.step)]
            if enough_on(mission, [x.node for x in rec.realized], site_id, lost):
                seen = True
        if not seen:
            missing.append(site_id)
    return missing


# -- judging one run --------------------------------------------------------------------------


def i_max_of(
    mission: Mission, plan: JointPlan, f: int, work: Sequence[str]
) -> tuple[str, int, int] | None:
    """``(i_max, k*_{i_max}, k'_max)`` of Theorem 2 (the first listed agent on a tie)."""
    best: tuple[str, int, int] | None = None
    for agent in mission.agent_names:
        ks = k_star(mission, plan, agent, f)
        if ks is None:
            continue
        kp = k_prime(mission, plan, agent, f, ks, work)
        if kp is None:
            continue
        if best is None or kp[0] > best[2]:
            best = (agent, ks, kp[0])
    return best


def settled_judgement(
    mission: Mission, spec: Spec, records: Sequence[StepRecord], notes: list[str]
) -> tuple[str, str] | None:
    """The judgement of every run that starts with ``records`` (the steps so far), when
    :func:`judge_run` reads nothing of a later step to make it; ``None`` while a later step
    may still change it. What :func:`judge_run` reads, property by property: records up to
    ``from`` (the plan, ``Ξ_from``) for every vacuous case; ``sync`` records up to ``k*``;
    ``satisfaction`` up to ``k'``; ``theorem2``'s hypothesis up to ``k*_{i_max}`` (``k'_max``
    is at most that); the theorems' conclusion, once every site of ``Ξ_from`` is visited,
    nothing more (a visit at step ``t`` and whether its agent is lost then depend on records up
    to ``t``; more steps only add visits)."""
    t = len(records) - 1
    f = spec.from_step
    if t < f:
        return None
    plan = records[f].plan
    need = f  # the last step judge_run reads (but for the theorems' visits)
    if plan is not None:
        work = records[f].working_set
        if spec.name == "theorem2" and spec.hypothesis:
            best = i_max_of(mission, plan, f, work)
            need = f if best is None else best[1]
        elif spec.name in ("sync", "satisfaction"):
            assert spec.agent is not None
            ks = k_star(mission, plan, spec.agent, f)
            if ks is not None:
                need = ks
                if spec.name == "satisfaction":
                    kp = k_prime(mission, plan, spec.agent, f, ks, work)
                    need = f if kp is None else kp[0]
    if t < need:
        return None
    kind, reason = judge_run(mission, spec, records, notes)
    if kind == "fail" and spec.name in ("theorem1", "theorem2"):
        return None  # a site unvisited so far may still be visited
    return kind, reason


def judge_run(
    mission: Mission, spec: Spec, records: Sequence[StepRecord], notes: list[str]
) -> tuple[str, str]:
    """``(kind, reason)`` with kind ``excluded`` / ``vacuous`` / ``ok`` / ``fail``."""
    f = spec.from_step
    if len(records) <= f or records[f].plan is None:
        return "vacuous", f"no plan at step {f}"
    plan = records[f].plan
    assert plan is not None
    work = records[f].working_set
    if spec.name in ("theorem1", "theorem2"):
        updated = any(u.step > f and (u.add or u.remove) for u in mission.task_updates)
        if spec.hypothesis and spec.name == "theorem1" and updated:
            return "vacuous", "task updates after from"
        if spec.hypothesis and spec.name == "theorem2":
            if any(u.step > f and u.add for u in mission.task_updates):
                return "vacuous", "condition 1"
            best = i_max_of(mission, plan, f, work)
            if best is None:
                return "vacuous", "no i_max"
            i_max, ks, kp_max = best
            if not all_recoverable(records, f, ks, i_max):
                return "excluded", "condition 2"
            if not all_recoverable(records, f, kp_max, i_max):
                return "excluded", "condition 3"
        missing = all_visited(mission, records, f, work)
        return ("fail", f"unvisited {missing}") if missing else ("ok", "")
    agent = spec.agent
    assert agent is not None
    i = mission.agent_names.index(agent)
    ks = k_star(mission, plan, agent, f)
    if ks is None:
        return "vacuous", "no k*"
    if spec.name == "sync":
        if spec.hypothesis and not all_recoverable(records, f, ks, None):
            return "excluded", "Lemma 1 hypothesis"
        if agent in records[ks].synced:
            return "ok", ""
        return "fail", f"{agent} not in sync at k*={ks}"
    if spec.name == "satisfaction":
        kp = k_prime(mission, plan, agent, f, ks, work)
        if kp is None:
            return "vacuous", "no k'"
        kpr, site_id = kp
        if spec.hypothesis and not all_recoverable(records, f, kpr, agent):
            return "excluded", "Lemma 2 hypothesis"
        node = records[kpr].realized[i].node
        ok = on_site(mission, agent, node, site_id) and not lost_by(records, agent, kpr)
        lost = [a for a in mission.agent_names if lost_by(records, a, kpr)]
        ok = ok and enough_on(mission, [x.node for x in records[kpr].realized], site_id, lost)
        if ok and not mission.site_active(site_id, kpr):
            notes.append(f"satisfaction: {site_id} stood on at k'={kpr} but no longer active")
        return ("ok", "") if ok else ("fail", f"{agent} not on {site_id} at k'={kpr}")
    raise ValueError(spec.name)


# -- the properties ---------------------------------------------------------------------------


def check_explicit(mission: Mission, spec: Spec, systems: dict[str, Any] | None = None) -> Result:
    """The status of ``spec`` on ``mission`` by plain enumeration: ``holds``, ``violated``,
    ``vacuous``, or (``plans: every-optimal``) ``too-many`` when the brute force cannot list
    the choices (the reason says which).

    ``systems`` (by planner algorithm, and quantifier) lets several checks of one mission share
    planner answers; pass a fresh dict per mission.
    """
    if spec.plans == "every-optimal":
        try:
            return _check_every_optimal(mission, spec, {} if systems is None else systems)
        except TooManyChoices as exc:
            return Result("too-many", reasons=[str(exc)])
    if spec.plans != "own":
        raise ValueError(f"plans: {spec.plans}")

    def system_for(algorithm: str) -> System:
        if systems is None:
            return System(with_algorithm(mission, algorithm))
        if algorithm not in systems:
            systems[algorithm] = System(with_algorithm(mission, algorithm))
        return systems[algorithm]

    if spec.name == "plan":
        records = system_for(mission.planner.algorithm).run((), upto=0)
        assert records is not None
        return Result("holds" if records[0].plan is not None else "violated", runs=1)
    if spec.name == "recoverability":
        return _recoverability(system_for(mission.planner.algorithm), spec)
    system = system_for("alg1" if spec.name == "theorem1" else "alg3")
    if spec.name == "theorem1" and spec.hypothesis:
        sequences: Iterator[tuple[DisturbanceEvent, ...]] = iter([()])
    else:
        sequences = disturbance_sequences(system)
    result = Result("vacuous")
    for events in sequences:
        records = system.run(events)
        if records is None:
            continue
        result.runs += 1
        kind, reason = judge_run(system.mission, spec, records, result.notes)
        result.kinds[kind] += 1
        if kind == "fail" and result.violating_events is None:
            result.violating_events = events
            result.reasons.append(reason)
    if result.kinds["fail"]:
        result.status = "violated"
    elif result.kinds["ok"]:
        result.status = "holds"
    return result


def _check_every_optimal(mission: Mission, spec: Spec, systems: dict[str, ChoiceSystem]) -> Result:
    def system_for(algorithm: str) -> ChoiceSystem:
        key = f"{algorithm}/every-optimal"
        if key not in systems:
            systems[key] = ChoiceSystem(with_algorithm(mission, algorithm))
        return systems[key]

    if spec.name == "plan":
        system = system_for(mission.planner.algorithm)
        try:
            roots = system.executor.init_branches()
        except TooManyChoices:
            return Result("holds", runs=1, notes=["too many plans to list: so there is one"])
        return Result("holds" if roots[0].plan is not None else "violated", runs=len(roots))
    if spec.name == "recoverability":
        return _recoverability_every(system_for(mission.planner.algorithm), spec)
    system = system_for("alg1" if spec.name == "theorem1" else "alg3")
    env = system.mission.envelope
    undisturbed = (spec.name == "theorem1" and spec.hypothesis) or env is None
    budget = 0 if undisturbed or env is None else env.max_events
    result = Result("vacuous")

    def settle(state: ExecState) -> Judged | None:
        if state.finished:
            return judge_run(system.mission, spec, state.records, result.notes)
        return settled_judgement(system.mission, spec, state.records, result.notes)

    view = judged_view(system.mission, spec)
    for state, path, (kind, reason) in system.runs(budget, settle, view):
        result.runs += 1
        result.kinds[kind] += 1
        first_fail = kind == "fail" and result.violating_events is None
        if result.runs == 1 or first_fail or result.runs % REPLAY_EVERY == 0:
            again = system.replay(path)
            assert again.records == state.records, f"the run {path} differs when run again"
            if not state.finished:  # settled early: the rest of the run changes nothing
                full = system.finish(state)
                later = judge_run(system.mission, spec, full.records, [])
                assert later[0] == kind, f"settled {kind} at step {state.step}, then {later}"
        if first_fail:
            result.violating_events = state.events
            result.violating_records = state.records
            result.reasons.append(reason)
            break  # violated: no other run can change that
    if result.kinds["fail"]:
        result.status = "violated"
    elif result.kinds["ok"]:
        result.status = "holds"
    return result


REPLAY_EVERY = 256
"""Under every-optimal, every this many runs (and the first, and the first violating one) are
run again from step 0 by their choices, to check that the walk's shared states changed nothing,
and, when the run was settled before the horizon, finished (no events, first branches) to check
that the rest of the run does not change its judgement."""


def _n_star_of(record: StepRecord, agent: str) -> int | None:
    found = [r.n_star for r in record.recoveries if r.agent == agent]
    if found:
        return found[0]
    if agent in record.unrecoverable or any(a.agent == agent for a in record.lost):
        return None
    return 0  # still on its eigen plan: no disturbance, nothing to recover


def _recoverability_every(system: ChoiceSystem, spec: Spec) -> Result:
    """Every single event at every step of every undisturbed run (every choice)."""
    m = system.mission
    env = m.envelope
    result = Result("vacuous")
    if env is None or env.max_events == 0:
        return result
    # of a state, what follows reads its eigen plans (a field of run_state) and the plan it
    # holds (records[-1].plan, the bound's)
    for before, _, _ in system.walk(0, view=lambda records: records[-1].plan):
        if before.finished:
            continue
        k = before.step + 1
        for agent in m.agent_names:
            if not (agent in env.agents and env.first <= k <= env.last):
                continue
            if spec.agent is not None and agent != spec.agent:
                continue
            i = m.index(agent)
            eigen = before.eigen[i]
            if eigen is None or not eigen.start <= k <= eigen.end:
                continue
            for event in candidate_events(m, agent, k, eigen.at(k).node):
                try:  # sub-steps 1-2 decide n*; the blind planner is not consulted for it
                    afters = system.blind.branches(before, (event,))
                except DisturbanceError:
                    continue
                result.runs += 1
                found = {_n_star_of(a.records[k], agent) for a in afters}
                assert len(found) == 1, f"n* depends on the recovery path taken: {found}"
                n = found.pop()
                if n == 0:
                    result.notes.append(f"{event} leaves {agent} on its plan")
                bound = _bound(m, spec, afters[0].records, k, agent)
                bad = n is None or (bound is not None and n > bound)
                result.kinds["fail" if bad else "ok"] += 1
                if bad:
                    result.violating_events = (event,)
                    result.violating_records = afters[0].records
                    result.reasons.append(f"{event}: n*={n}, bound {bound}")
                    result.status = "violated"
                    return result  # no other disturbance can change that
    if result.kinds["fail"]:
        result.status = "violated"
    elif result.kinds["ok"]:
        result.status = "holds"
    return result


def _recoverability(system: System, spec: Spec) -> Result:
    mission = system.mission
    env = mission.envelope
    result = Result("vacuous")
    if env is None or env.max_events == 0:
        return result
    base = system.run(())
    assert base is not None
    m = mission
    for k in range(1, len(base)):
        for agent in m.agent_names:
            if not (agent in env.agents and env.first <= k <= env.last):
                continue
            if spec.agent is not None and agent != spec.agent:
                continue
            i = m.index(agent)
            eigen = base[k - 1].eigen[i]
            if eigen is None or not eigen.start <= k <= eigen.end:
                continue
            for event in candidate_events(m, agent, k, eigen.at(k).node):
                records = system.run((event,))
                if records is None:
                    continue
                result.runs += 1
                rec = records[k]
                n: int | None
                found = [r.n_star for r in rec.recoveries if r.agent == agent]
                if found:
                    n = found[0]
                elif agent in rec.unrecoverable or any(a.agent == agent for a in rec.lost):
                    n = None
                else:
                    n = 0  # still on its eigen plan: no disturbance, nothing to recover
                    result.notes.append(f"{event} leaves {agent} on its plan")
                bound = _bound(m, spec, records, k, agent)
                bad = n is None or (bound is not None and n > bound)
                result.kinds["fail" if bad else "ok"] += 1
                if bad and result.violating_events is None:
                    result.violating_events = (event,)
                    result.reasons.append(f"{event}: n*={n}, bound {bound}")
    if result.kinds["fail"]:
        result.status = "violated"
    elif result.kinds["ok"]:
        result.status = "holds"
    return result


def _bound(
    mission: Mission, spec: Spec, records: Sequence[StepRecord], k: int, agent: str
) -> int | None:
    if spec.max_steps is not None:
        return spec.max_steps
    if not mission.sync.get(agent):
        return None  # always in sync: recoverable at all suffices
    plan = records[k - 1].plan
    if plan is None:
        return None
    nxt = k_star(mission, plan, agent, k)
    return None if nxt is None else nxt - k


__all__ = [
    "PROPERTY_NAMES",
    "ChoiceSystem",
    "MemoPlanner",
    "OptimalPlanner",
    "Result",
    "Spec",
    "System",
    "TooManyChoices",
    "brute_recovery_paths",
    "check_explicit",
    "disturbance_sequences",
    "with_algorithm",
]
