"""The reference executor: the plan–execute loop of docs/design.md §3, steps 1–6 in that order.

The executor is a pure function on immutable run states, in the style of omega's steps:
``init()`` gives the state after step 0, ``step(state, events)`` the state after the next
step. Branching runs (the verifier's search over disturbances) share prefixes for free.
A step that is not enabled raises: a disturbance outside the envelope
(:class:`DisturbanceError`), an eigen plan that is not a transition, or a planner's plan that
fails its checks (:class:`PlanError`).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

from syncguard.executor.protocol import Planner, PlanRequest, PlanResponse
from syncguard.executor.records import (
    Abort,
    AppliedDisturbance,
    Outcome,
    Run,
    StepRecord,
    Upload,
)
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
    ModelError,
    PlanError,
    Recovery,
    TaskSite,
    TransitionError,
    check_event,
    deviates,
    disturbed_state,
    envelope_events,
    next_nodes,
    recover,
    shortest_recoveries,
    successor,
    validate_joint_plan,
)

RecoveryPaths = Callable[[Agent, Graph, AgentState, AgentPlan, int], tuple[Recovery, ...] | None]
"""Every shortest recovery path of an agent (Algorithm 2's choices, for :meth:`Executor.branches`;
the first is the one :meth:`Executor.step` takes); ``None`` when it cannot recover."""

Visit = tuple[int, str, str]
"""``(step, agent, site)``: the agent's realized node satisfied the (active) site at step."""


@dataclass(frozen=True)
class ExecState:
    """The whole state of a run after step ``step`` (immutable; share it freely)."""

    step: int
    realized: tuple[JointState, ...]
    eigen: tuple[AgentPlan | None, ...]
    beliefs: tuple[AgentPlan | None, ...]
    plan: JointPlan | None
    lost: frozenset[str]
    last_sync: tuple[int, ...]
    visits: tuple[Visit, ...]
    confirmed: frozenset[str]
    events: tuple[DisturbanceEvent, ...]
    aborts: tuple[Abort, ...]
    records: tuple[StepRecord, ...]
    finished: bool


@dataclass
class _Executed:
    """The result of sub-step 1: where everyone ended up, and what that cost."""

    joint: JointState
    intended: JointState
    applied: tuple[AppliedDisturbance, ...]
    lost: set[str]
    newly_lost: list[Abort]
    events: list[DisturbanceEvent]


class Executor:
    """Runs a mission with a planner under given disturbances.

    Parameters
    ----------
    mission
        The mission to run.
    planner
        Any object with ``plan(PlanRequest) -> PlanResponse`` (and, for :meth:`branches`,
        ``answers(PlanRequest) -> tuple[PlanResponse, ...]``: a :class:`ChoicePlanner`).
    recovery_paths
        Algorithm 2's choices for :meth:`branches` (default: every shortest recovery path).
    """

    def __init__(
        self,
        mission: Mission,
        planner: Planner,
        *,
        recovery_paths: RecoveryPaths = shortest_recoveries,
    ) -> None:
        self.mission = mission
        self.planner = planner
        self.recovery_paths = recovery_paths
        self._names = mission.agent_names

    # -- protocol ---------------------------------------------------------------------------
    def init(self) -> ExecState:
        """Step 0: everyone in sync, the planner plans from the start state, all receive it."""
        return self._init(every=False)[0]

    def init_branches(self) -> tuple[ExecState, ...]:
        """Every state step 0 can end in: one per optimal answer of the planner to τ^0
        (``planner.answers``), the first being :meth:`init`'s.

        Raises
        ------
        BudgetExceeded, TypeError
            As :meth:`branches`.
        """
        return tuple(self._init(every=True))

    def _init(self, *, every: bool) -> list[ExecState]:
        m = self.mission
        start = m.initial_state()
        visits = self._visits(0, start, frozenset())
        everyone = self._names
        uploads = tuple(
            Upload(a, start[i], self._sites_of(visits, a, -1, 0)) for i, a in enumerate(everyone)
        )
        confirmed = frozenset(s for u in uploads for s in u.sites)
        working = tuple(s for s in m.sites_at(0) if s.id not in confirmed)
        request = PlanRequest(m, 0, start, frozenset(everyone), {}, None, working)
        responses = self._answers(request) if every else (self._call_planner(request),)
        return [
            self._initial_state(start, visits, uploads, confirmed, working, response)
            for response in responses
        ]

    def _initial_state(
        self,
        start: JointState,
        visits: tuple[Visit, ...],
        uploads: tuple[Upload, ...],
        confirmed: frozenset[str],
        working: tuple[TaskSite, ...],
        response: PlanResponse,
    ) -> ExecState:
        m = self.mission
        everyone = self._names
        none: tuple[AgentPlan | None, ...] = tuple(None for _ in everyone)
        aborts: tuple[Abort, ...]
        if response.plan is None:
            why = response.explanation or "the planner found no plan"
            abort = Abort(0, None, f"no initial plan: {why}")
            eigen, plan, aborts, finished = none, None, (abort,), True
        else:
            plan = response.plan
            eigen = tuple(plan.project(a) for a in everyone)
            aborts, finished = (), m.horizon == 0
        record = StepRecord(
            step=0,
            realized=start,
            intended=start,
            disturbances=(),
            recoveries=(),
            unrecoverable=(),
            lost=(),
            synced=everyone,
            uploads=uploads,
            satisfied=self._first_satisfied(visits, (), 0),
            confirmed=tuple(sorted(confirmed)),
            working_set=tuple(s.id for s in working),
            planner_called=True,
            plan_found=plan is not None,
            explanation=response.explanation,
            delivered=everyone if plan is not None else (),
            plan=plan,
            eigen=eigen,
            beliefs=eigen,
        )
        return ExecState(
            step=0,
            realized=(start,),
            eigen=eigen,
            beliefs=eigen,
            plan=plan,
            lost=frozenset(),
            last_sync=tuple(0 for _ in everyone),
            visits=visits,
            confirmed=confirmed,
            events=(),
            aborts=aborts,
            records=(record,),
            finished=finished,
        )

    def step(self, state: ExecState, events: Iterable[DisturbanceEvent] = ()) -> ExecState:
        """Run step ``state.step + 1`` with the given disturbance events (all of that step).

        Raises
        ------
        DisturbanceError
            An event outside the envelope, for a lost agent, or for another step.
        TransitionError
            The run is over, or an eigen plan asks for a move that is not a transition.
        PlanError
            The planner returned a plan that is not valid for the request.
        """
        return self._step(state, events, every=False)[0]

    def branches(
        self, state: ExecState, events: Iterable[DisturbanceEvent] = ()
    ) -> tuple[ExecState, ...]:
        """Every state step ``state.step + 1`` can end in with ``events``, one per choice the
        paper leaves open: every shortest recovery path of every agent that recovers
        (Algorithm 2, :func:`~syncguard.model.shortest_recoveries`) and every optimal answer
        of the planner (``planner.answers``, a :class:`ChoicePlanner`). The first is
        :meth:`step`'s (the tie-broken recovery and the planner's own plan).

        Raises
        ------
        DisturbanceError, TransitionError, PlanError
            As :meth:`step`.
        BudgetExceeded
            When a choice has too many options to list.
        TypeError
            When the planner cannot list its answers.
        """
        return tuple(self._step(state, events, every=True))

    def _step(
        self, state: ExecState, events: Iterable[DisturbanceEvent], *, every: bool
    ) -> list[ExecState]:
        ex = self._execute(state, events)
        # 2. Recover (Alg. 2, at the agent, on its own transition system).
        out: list[ExecState] = []
        options = self._recovery_options(state, ex) if every else [self._recover(state, ex)]
        for eigen_plans, recoveries, unrecoverable in options:
            out.extend(
                self._after_recovery(state, ex, eigen_plans, recoveries, unrecoverable, every)
            )
        return out

    def _after_recovery(
        self,
        state: ExecState,
        ex: _Executed,
        eigen_after: list[AgentPlan | None],
        recoveries: tuple[Recovery, ...],
        unrecoverable: tuple[str, ...],
        every: bool,
    ) -> list[ExecState]:
        """Sub-steps 3–6 after one choice of recoveries: one state per planner answer."""
        m = self.mission
        k = state.step + 1
        joint = ex.joint
        lost = set(ex.lost)
        newly_lost = list(ex.newly_lost)
        eigen_plans = list(eigen_after)

        # 3. Sync on the realized joint state; uploads.
        synced = tuple(a for a in self._names if a not in lost and m.in_sync(a, joint))
        for a in unrecoverable:
            if a not in synced:
                lost.add(a)
                newly_lost.append(Abort(k, a, f"unrecoverable disturbance out of sync at step {k}"))
        visits = state.visits + self._visits(k, joint, frozenset(lost))
        beliefs = list(state.beliefs)
        last_sync = list(state.last_sync)
        uploads = []
        for a in synced:
            i = m.index(a)
            uploads.append(Upload(a, joint[i], self._sites_of(visits, a, last_sync[i], k)))
            beliefs[i] = eigen_plans[i]
            last_sync[i] = k

        # 4. Tasks: this step's updates are in sites_at(k); confirmed sites leave; sites an
        #    out-of-sync agent's believed plan visited since its last sync leave too.
        confirmed = state.confirmed | {s for u in uploads for s in u.sites}
        believed = self._believed_visited(k, synced, beliefs, last_sync)
        working = tuple(s for s in m.sites_at(k) if s.id not in confirmed and s.id not in believed)

        # 5. Plan.
        waiting = [a for a in unrecoverable if a in synced]
        responses: tuple[PlanResponse, ...] = (PlanResponse(None),)
        called = k % m.planner.replan_every == 0 or bool(waiting)
        if called:
            estimate = tuple(
                joint[i] if a in synced else self._believed(beliefs[i], a, k)
                for i, a in enumerate(self._names)
            )
            belief_map = {a: b for a, b in zip(self._names, beliefs, strict=True) if b is not None}
            request = PlanRequest(
                m, k, estimate, frozenset(synced), belief_map, state.plan, working
            )
            responses = self._answers(request) if every else (self._call_planner(request),)

        out = []
        for response in responses:
            # 6. Deliver to the agents in sync.
            lost_now = set(lost)
            lost_here = list(newly_lost)
            eigen_now = list(eigen_plans)
            beliefs_now = list(beliefs)
            plan = state.plan if response.plan is None else response.plan
            delivered: tuple[str, ...] = ()
            if response.plan is not None:
                delivered = synced
                for a in synced:
                    i = m.index(a)
                    eigen_now[i] = beliefs_now[i] = response.plan.project(a)
            else:
                for a in waiting:
                    lost_now.add(a)
                    lost_here.append(
                        Abort(k, a, f"unrecoverable disturbance and no new plan at step {k}")
                    )
            record = StepRecord(
                step=k,
                realized=joint,
                intended=ex.intended,
                disturbances=ex.applied,
                recoveries=recoveries,
                unrecoverable=unrecoverable,
                lost=tuple(lost_here),
                synced=synced,
                uploads=tuple(uploads),
                satisfied=self._first_satisfied(visits, state.visits, k),
                confirmed=tuple(sorted(confirmed)),
                working_set=tuple(s.id for s in working),
                planner_called=called,
                plan_found=response.plan is not None,
                explanation=response.explanation,
                delivered=delivered,
                plan=plan,
                eigen=tuple(eigen_now),
                beliefs=tuple(beliefs_now),
            )
            out.append(
                ExecState(
                    step=k,
                    realized=(*state.realized, joint),
                    eigen=tuple(eigen_now),
                    beliefs=tuple(beliefs_now),
                    plan=plan,
                    lost=frozenset(lost_now),
                    last_sync=tuple(last_sync),
                    visits=visits,
                    confirmed=frozenset(confirmed),
                    events=tuple(ex.events),
                    aborts=(*state.aborts, *lost_here),
                    records=(*state.records, record),
                    finished=k == m.horizon,
                )
            )
        return out

    def finish(
        self,
        state: ExecState,
        source: Callable[[ExecState], Iterable[DisturbanceEvent]] | None = None,
        *,
        until: int | None = None,
        on_step: Callable[[ExecState], None] | None = None,
    ) -> ExecState:
        """Run the remaining steps: to the horizon, or to step ``until`` if the run gets there
        first. ``source`` gives each next step's events from the run so far (none: no
        disturbance); ``on_step`` sees every state reached.

        Raises
        ------
        DisturbanceError, TransitionError, PlanError
            As :meth:`step`.
        """
        while not state.finished and (until is None or state.step < until):
            state = self.step(state, () if source is None else source(state))
            if on_step is not None:
                on_step(state)
        return state

    def recoveries_after(
        self, state: ExecState, events: Iterable[DisturbanceEvent]
    ) -> tuple[JointState, tuple[Recovery, ...], tuple[str, ...]]:
        """Sub-steps 1–2 only (no sync, no planner): where everyone ends up after the next
        step with ``events``, Algorithm 2's recoveries, and the agents it cannot recover."""
        ex = self._execute(state, events)
        _, recoveries, unrecoverable = self._recover(state, ex)
        return ex.joint, recoveries, unrecoverable

    def _recover(
        self, state: ExecState, ex: _Executed
    ) -> tuple[list[AgentPlan | None], tuple[Recovery, ...], tuple[str, ...]]:
        """Sub-step 2: every agent off its eigen plan recovers (Alg. 2) or is unrecoverable."""
        m = self.mission
        k = state.step + 1
        eigen_plans = list(state.eigen)
        recoveries: list[Recovery] = []
        unrecoverable: list[str] = []
        for i, agent in enumerate(m.agents):
            plan_i = eigen_plans[i]
            if agent.name in ex.lost or plan_i is None:
                continue
            if not deviates(ex.joint[i], plan_i.at(k)):
                continue
            rec = recover(agent, m.graph, ex.joint[i], plan_i, k)
            if rec is None:
                unrecoverable.append(agent.name)
            else:
                recoveries.append(rec)
                eigen_plans[i] = plan_i.splice(rec.path, k)
        return eigen_plans, tuple(recoveries), tuple(unrecoverable)

    def _recovery_options(
        self, state: ExecState, ex: _Executed
    ) -> list[tuple[list[AgentPlan | None], tuple[Recovery, ...], tuple[str, ...]]]:
        """Sub-step 2 with every choice: one entry per combination of shortest recovery paths
        (agents in scenario order, each agent's paths in :func:`shortest_recoveries`' order, so
        the first combination is :meth:`_recover`'s)."""
        m = self.mission
        k = state.step + 1
        per_agent: list[tuple[int, tuple[Recovery, ...]]] = []
        unrecoverable: list[str] = []
        for i, agent in enumerate(m.agents):
            plan_i = state.eigen[i]
            if agent.name in ex.lost or plan_i is None:
                continue
            if not deviates(ex.joint[i], plan_i.at(k)):
                continue
            paths = self.recovery_paths(agent, m.graph, ex.joint[i], plan_i, k)
            if paths is None:
                unrecoverable.append(agent.name)
            else:
                per_agent.append((i, paths))
        out = []
        for combo in itertools.product(*(paths for _, paths in per_agent)):
            eigen_plans = list(state.eigen)
            for (i, _), rec in zip(per_agent, combo, strict=True):
                plan_i = eigen_plans[i]
                assert plan_i is not None
                eigen_plans[i] = plan_i.splice(rec.path, k)
            out.append((eigen_plans, tuple(combo), tuple(unrecoverable)))
        return out

    def _answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        answers = getattr(self.planner, "answers", None)
        if answers is None:
            raise TypeError("the planner cannot list its answers (plans: every-optimal)")
        responses: tuple[PlanResponse, ...] = answers(request)
        for response in responses:
            self._check_response(request, response)
        return responses

    def check_events(self, state: ExecState, events: Iterable[DisturbanceEvent]) -> None:
        """Raise :class:`DisturbanceError` unless ``events`` can all happen at the next step
        (inside the envelope, for agents that take their step); changes nothing."""
        self._execute(state, events)

    def _execute(self, state: ExecState, events: Iterable[DisturbanceEvent]) -> _Executed:
        """Sub-step 1 of docs/design.md §3: execute the eigen plans in the realized joint state and
        apply the disturbance events."""
        m = self.mission
        if state.finished:
            raise TransitionError("the run is over: no step is enabled")
        k = state.step + 1
        events = tuple(sorted(events, key=lambda e: m.index(e.agent)))
        by_agent: dict[str, DisturbanceEvent] = {}
        for ev in events:
            if ev.step != k:
                raise DisturbanceError(f"disturbance for step {ev.step} given at step {k}")
            if ev.agent in by_agent:
                raise DisturbanceError(f"at most one event per agent and step ({ev.agent}, {k})")
            m.index(ev.agent)
            by_agent[ev.agent] = ev

        prev = state.realized[-1]
        lost = set(state.lost)
        newly_lost: list[Abort] = []

        # 1. Execute: intended nodes from the eigen plans, then where agents really end up.
        intended_nodes: list[str] = []
        final_nodes: list[str] = []
        stuck: set[str] = set()  # cannot pay for the planned move
        for i, agent in enumerate(m.agents):
            here = prev[i]
            if agent.name in lost:
                if agent.name in by_agent:
                    raise DisturbanceError(f"{agent.name} is lost at step {k}: no disturbance")
                intended_nodes.append(here.node)
                final_nodes.append(here.node)
                continue
            eigen = state.eigen[i]
            if eigen is None or not eigen.covers(k):
                raise TransitionError(f"{agent.name} has no plan for step {k}")
            target = eigen.at(k).node
            if target not in next_nodes(agent, m.graph, here.node):
                raise TransitionError(
                    f"{agent.name}'s eigen plan moves {here.node}→{target} at step {k}: "
                    "not a transition"
                )
            intended_nodes.append(target)
            pay = (
                agent.energy is None or here.energy is None or here.energy >= agent.energy.move_cost
            )
            if target != here.node and not pay:
                stuck.add(agent.name)
                if agent.name in by_agent:
                    raise DisturbanceError(f"{agent.name} cannot take its step {k}: no disturbance")
                final_nodes.append(here.node)
            elif agent.name in by_agent and by_agent[agent.name].to is not None:
                final_nodes.append(by_agent[agent.name].to or target)
            else:
                final_nodes.append(target)

        realized: list[AgentState] = []
        intended: list[AgentState] = []
        applied: list[AppliedDisturbance] = []
        earlier = list(state.events)
        for i, agent in enumerate(m.agents):
            here = prev[i]
            if agent.name in lost:
                realized.append(here)
                intended.append(here)
                continue
            target = intended_nodes[i]
            charging = target == here.node and any(
                prev[m.index(p)].node == here.node and final_nodes[m.index(p)] == here.node
                for p in agent.recharge_partners
            )
            nxt = (
                None
                if agent.name in stuck
                else successor(agent, here, target, partner_present=charging)
            )
            if nxt is None:
                dead = AgentState(here.node, 0)
                realized.append(dead)
                intended.append(dead)
                lost.add(agent.name)
                newly_lost.append(Abort(k, agent.name, f"out of energy at step {k}"))
                if agent.name in by_agent:
                    raise DisturbanceError(f"{agent.name} cannot take its step {k}: no disturbance")
                continue
            intended.append(nxt)
            event = by_agent.get(agent.name)
            if event is None:
                realized.append(nxt)
                continue
            check_event(m, event, nxt, earlier)
            earlier.append(event)
            actual = disturbed_state(nxt, event)
            if actual.energy is not None and actual.energy < 0:
                actual = AgentState(actual.node, 0)
                lost.add(agent.name)
                newly_lost.append(
                    Abort(k, agent.name, f"disturbance drained its energy at step {k}")
                )
            applied.append(AppliedDisturbance(event, nxt, actual))
            realized.append(actual)
        return _Executed(
            tuple(realized), tuple(intended), tuple(applied), lost, newly_lost, earlier
        )

    def disturbance_options(self, state: ExecState) -> dict[str, tuple[DisturbanceEvent, ...]]:
        """Every single disturbance the envelope allows at the next step, per agent; agents
        that are lost or cannot take their planned step have none. Each event is enabled on
        its own; a combination may not be (a partner pushed away can leave an agent without
        its recharge): :meth:`check_events` decides. ``max_events`` is the caller's to respect
        (``state.events`` holds the events used so far)."""
        m = self.mission
        env = m.envelope
        k = state.step + 1
        out: dict[str, tuple[DisturbanceEvent, ...]] = {}
        if state.finished or env is None or len(state.events) >= env.max_events:
            return out
        for name, intended in self.intended(state).items():
            if not env.covers(name, k):
                continue
            options = envelope_events(m, name, k, intended)
            if options:
                out[name] = options
        return out

    def intended(self, state: ExecState) -> dict[str, AgentState]:
        """The agents a disturbance can hit at the next step, each with its intended next
        state, in scenario order: every agent that is not lost and takes its planned step
        (not stuck for want of the energy to move, not out of energy), with the state its
        eigen plan and the undisturbed step give it. Empty once the run is over.

        Raises
        ------
        TransitionError
            An eigen plan asks for a move that is not a transition (as :meth:`step`).
        """
        if state.finished:
            return {}
        undisturbed = self._execute(state, ())
        return {
            agent.name: undisturbed.intended[i]
            for i, agent in enumerate(self.mission.agents)
            if agent.name not in undisturbed.lost
        }

    def outcome(self, state: ExecState) -> Outcome:
        """Task time (first step by which every required site was satisfied) and aborts; a run
        that ended without reaching its task time aborts at the horizon."""
        task_time = task_time_of(self.mission, state.visits)
        aborts = state.aborts
        if state.finished and task_time is None and not any(a.agent is None for a in aborts):
            aborts = (*aborts, Abort(state.step, None, "horizon reached before the task was done"))
        return Outcome(task_time, aborts)

    def to_run(self, state: ExecState) -> Run:
        return Run(self.mission.name, state.records, self.outcome(state))

    # -- helpers ----------------------------------------------------------------------------
    def _call_planner(self, request: PlanRequest) -> PlanResponse:
        response = self.planner.plan(request)
        self._check_response(request, response)
        return response

    def _check_response(self, request: PlanRequest, response: PlanResponse) -> None:
        if response.plan is not None:
            if response.plan.start != request.step:
                raise PlanError(
                    f"the planner's plan starts at step {response.plan.start}, not {request.step}"
                )
            validate_joint_plan(self.mission, response.plan, request.estimate)

    def _believed(self, belief: AgentPlan | None, agent: str, k: int) -> AgentState:
        if belief is None or not belief.covers(k):
            raise ModelError(f"the planner has no belief of {agent} at step {k}")
        return belief.at(k)

    def _visits(self, k: int, joint: JointState, lost: frozenset[str]) -> tuple[Visit, ...]:
        m = self.mission
        out: list[Visit] = []
        for site in m.sites_at(k):
            here = [
                agent.name
                for agent, x in zip(m.agents, joint, strict=True)
                if agent.name not in lost and site.satisfied_by(agent.kind, x.node)
            ]
            if len(here) >= site.count:  # a collaborative site: all of them together
                out.extend((k, name, site.id) for name in here)
        return tuple(out)

    def _sites_of(
        self, visits: Sequence[Visit], agent: str, after: int, upto: int
    ) -> tuple[str, ...]:
        """Sites ``agent`` satisfied at steps in ``(after, upto]``, in site order, once each."""
        seen = {s for (t, a, s) in visits if a == agent and after < t <= upto}
        return tuple(s.id for s in self.mission.all_sites if s.id in seen)

    def _first_satisfied(
        self, visits: tuple[Visit, ...], before: tuple[Visit, ...], k: int
    ) -> tuple[tuple[str, str], ...]:
        """``(site, agent)`` for sites first satisfied at step ``k``."""
        done = {s for (_, _, s) in before}
        out: list[tuple[str, str]] = []
        for t, a, s in visits:
            if t == k and s not in done:
                done.add(s)
                out.append((s, a))
        return tuple(out)

    def _believed_visited(
        self,
        k: int,
        synced: tuple[str, ...],
        beliefs: list[AgentPlan | None],
        last_sync: list[int],
    ) -> frozenset[str]:
        m = self.mission
        out: set[str] = set()
        for i, agent in enumerate(m.agents):
            belief = beliefs[i]
            if agent.name in synced or belief is None:
                continue
            for t in range(max(last_sync[i] + 1, belief.start), min(k, belief.end + 1)):
                node = belief.at(t).node
                for site in m.sites_at(t):
                    if site.satisfied_by(agent.kind, node) and (
                        site.count == 1 or self._believed_together(site, beliefs, t)
                    ):
                        out.add(site.id)
        return frozenset(out)

    def _believed_together(self, site: TaskSite, beliefs: list[AgentPlan | None], t: int) -> bool:
        """Whether the planner's beliefs at step ``t`` put as many agents on the collaborative
        ``site`` as its count (agents whose belief does not cover ``t`` are not counted)."""
        return site.satisfied_at(
            (agent.kind, belief.at(t).node)
            for agent, belief in zip(self.mission.agents, beliefs, strict=True)
            if belief is not None and belief.covers(t)
        )


def task_time_of(mission: Mission, visits: Iterable[Visit]) -> int | None:
    """First step by which every required site has been satisfied, or ``None``."""
    first: dict[str, int] = {}
    for t, _, s in visits:
        first.setdefault(s, t)
    required: tuple[TaskSite, ...] = mission.required_sites()
    if any(s.id not in first for s in required):
        return None
    return max((first[s.id] for s in required), default=0)


__all__ = ["ExecState", "Executor", "Visit", "task_time_of"]
