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
"""

from __future__ import annotations

import dataclasses
import itertools
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from syncguard.executor import Executor, StepRecord
from syncguard.model import (
    AtRegion,
    DisturbanceError,
    DisturbanceEvent,
    JointPlan,
    JointState,
    Mission,
    PlanRequest,
    PlanResponse,
    WithAgent,
)
from syncguard.planner import SyncPlanner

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


# -- reading plans and records ----------------------------------------------------------------


def in_sync_rule(mission: Mission, agent: str, joint: JointState) -> bool:
    """Whether ``joint`` is in ``X^agent_sync`` (no rule: always)."""
    rule = mission.sync.get(agent, ())
    if not rule:
        return True
    names = mission.agent_names
    node = joint[names.index(agent)].node
    for clause in rule:
        if isinstance(clause, AtRegion) and node in clause.nodes:
            return True
        if isinstance(clause, WithAgent) and joint[names.index(clause.agent)].node == node:
            return True
    return False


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


def k_prime(
    mission: Mission, plan: JointPlan, agent: str, f: int, ks: int, sites: Sequence[str]
) -> tuple[int, str] | None:
    i = mission.agent_names.index(agent)
    for k in range(ks, f - 1, -1):
        node = joint_at(plan, k)[i].node
        for site_id in sites:
            if on_site(mission, agent, node, site_id):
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
            for i, agent in enumerate(mission.agent_names):
                node = rec.realized[i].node
                if on_site(mission, agent, node, site_id) and not lost_by(records, agent, rec.step):
                    seen = True
        if not seen:
            missing.append(site_id)
    return missing


# -- judging one run --------------------------------------------------------------------------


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
        if ok and not mission.site_active(site_id, kpr):
            notes.append(f"satisfaction: {site_id} stood on at k'={kpr} but no longer active")
        return ("ok", "") if ok else ("fail", f"{agent} not on {site_id} at k'={kpr}")
    raise ValueError(spec.name)


# -- the properties ---------------------------------------------------------------------------


def check_explicit(
    mission: Mission, spec: Spec, systems: dict[str, System] | None = None
) -> Result:
    """The status of ``spec`` on ``mission`` by plain enumeration.

    ``systems`` (by planner algorithm) lets several checks of one mission share planner
    answers; pass a fresh dict per mission.
    """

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
    "MemoPlanner",
    "Result",
    "Spec",
    "System",
    "check_explicit",
    "disturbance_sequences",
    "with_algorithm",
]
