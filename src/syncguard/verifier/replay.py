"""Replaying a counterexample trace by the reference executor, and judging it again.

Replaying runs the executor with the recorded events and the recorded plans, checks every step
against the trace, checks every recorded plan against its planning problem (Φ, Ψ, Ξ; by the
model's rules) and for being optimal, and judges the property again on the replayed run
(:func:`rejudge`). A trace of ``plans: every-optimal`` may record any optimal plan and any
shortest recovery path: the replay takes the recorded one after checking it is one of them.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, fields, replace

from syncguard.executor import ExecState, Executor, StepRecord
from syncguard.model import (
    DisturbanceError,
    JointPlan,
    Mission,
    ModelError,
    PlanError,
    PlanRequest,
    PlanResponse,
    TraceError,
    TransitionError,
)
from syncguard.model.constraints import PlanningProblem, check_solution, objective_value
from syncguard.model.properties import PropertySpec
from syncguard.planner import Infeasible, Solution, planning_problem, solve, solve_once
from syncguard.planner.oracle import Backend, solver_backend
from syncguard.verifier.coverage import Bound, Violation
from syncguard.verifier.properties import judge, planned_by
from syncguard.verifier.recoverability import event_text, recovery_bound, recovery_of
from syncguard.verifier.trace import FORMAT, Trace, TracePlanner, parse_trace


class ReplayPlanner:
    """Answers each planner call with the plan the trace recorded for that step, after
    checking that plan against the call's planning problem (Φ, Ψ, Ξ) and that it is optimal
    (𝒪's optimum, computed again); under ``plans: own`` (``own``), that it is 𝒪's own plan,
    the canonical one the verifier's runs take. A call the trace records as failed is asked
    of 𝒪 again: it must find no plan, for the reason the trace gives."""

    def __init__(
        self, mission: Mission, records: Sequence[StepRecord], *, own: bool = False
    ) -> None:
        self.mission = mission
        self.records = records
        self.own = own
        self.problems: list[str] = []

    def answers(self, request: PlanRequest) -> tuple[PlanResponse, ...]:
        """The recorded answer, as the only choice (``plans: every-optimal`` replays)."""
        return (self.plan(request),)

    def plan(self, request: PlanRequest) -> PlanResponse:
        k = request.step
        if k >= len(self.records):
            self.problems.append(f"step {k}: the trace has no record of this planner call")
            return PlanResponse(None, "not in trace")
        record = self.records[k]
        if not record.planner_called:
            self.problems.append(f"step {k}: the executor called the planner; the trace did not")
        if not record.plan_found:
            self._check_no_plan(k, planning_problem(request), record.explanation)
            return PlanResponse(None, record.explanation)
        plan = record.plan
        if plan is None:
            self.problems.append(f"step {k}: the trace says a plan was found but records none")
            return PlanResponse(None, "not in trace")
        problem = planning_problem(request)
        try:
            check_solution(problem, plan)
        except PlanError as exc:
            self.problems.append(f"step {k}: the recorded plan does not answer its problem: {exc}")
        else:
            best = self._check_optimal(k, problem, plan)
            optimal = best is not None and best.value == objective_value(problem, plan)
            if self.own and optimal and best is not None and best.plan != plan:
                self.problems.append(
                    f"step {k}: the recorded plan is optimal but not 𝒪's own (canonical) "
                    "plan, which plans: own runs take"
                )
        return PlanResponse(plan, record.explanation)

    def _check_no_plan(self, k: int, problem: PlanningProblem, explanation: str | None) -> None:
        """A planning call the trace records as failed: 𝒪, asked again (no budget), must find
        no plan, and explain it as the trace does."""
        why = no_plan_problem(problem, self.mission.planner.seed, explanation)
        if why is not None:
            self.problems.append(f"step {k}: {why}")

    def _check_optimal(self, k: int, problem: PlanningProblem, plan: JointPlan) -> Solution | None:
        """The recorded plan's objective value must be 𝒪's optimum for the problem; 𝒪's
        answer (``None``: it has none)."""
        best = solve_once(problem, seed=self.mission.planner.seed, timeout_ms=None)
        if not isinstance(best, Solution):
            self.problems.append(f"step {k}: 𝒪 finds no plan for the recorded plan's problem")
            return None
        value = objective_value(problem, plan)
        if value != best.value:
            self.problems.append(
                f"step {k}: the recorded plan is not optimal ({best.objective} {value}, "
                f"𝒪's optimum {best.value})"
            )
        return best


def _other_backend() -> Backend:
    return "cadical" if solver_backend() == "z3" else "z3"


def no_plan_problem(problem: PlanningProblem, seed: int, explanation: str | None) -> str | None:
    """Whether 𝒪 (no budget) finds no plan for ``problem``, for the reason ``explanation``
    gives: ``None`` if so, else what differs. The reason names an unsatisfiable core, and the
    other solver back end may name another (as real a conflict): it is asked too before the
    reason is refused. A ``solver gave no answer`` of a budget cannot be re-derived: 𝒪 finds
    a plan or proves there is none."""
    result = solve_once(problem, seed=seed, timeout_ms=None)
    if isinstance(result, Solution):
        found = f"{result.objective} {result.value}"
        return f"the trace says 𝒪 found no plan, but 𝒪 finds one ({found})"
    if not isinstance(result, Infeasible):  # pragma: no cover - no budget: z3 answers
        return None
    mine = result.explanation(problem)
    if explanation == mine:
        return None
    other = solve(problem, seed=seed, timeout_ms=None, backend=_other_backend())
    if isinstance(other, Infeasible) and other.explanation(problem) == explanation:
        return None
    return f"the trace's reason for finding no plan is not 𝒪's ({mine!r})"


@dataclass(frozen=True)
class Replay:
    """What replaying a trace found: ``confirmed`` only if nothing differs."""

    confirmed: bool
    problems: tuple[str, ...]
    records: tuple[StepRecord, ...]


def _same_check(a: PropertySpec, b: PropertySpec) -> bool:
    """Whether ``a`` and ``b`` are one check but for the plan quantifier (which
    ``verify --plans`` sets on every check)."""
    return replace(a, plans="own") == replace(b, plans="own")


def _differences(replayed: StepRecord, recorded: StepRecord) -> list[str]:
    """The fields in which a replayed step record differs from the trace's."""
    return [
        f.name for f in fields(StepRecord) if getattr(replayed, f.name) != getattr(recorded, f.name)
    ]


def _header_problems(trace: Trace, mission: Mission) -> list[str]:
    """What in the trace's header the scenario and the property do not give: a confirmed trace
    has every field re-derived (the tool versions and the coverage counts excepted, which
    describe the search that found it)."""
    problems = []
    expected = TracePlanner(
        mission.planner.algorithm, mission.planner.objective, mission.planner.replan_every
    )
    if trace.planner != expected:
        problems.append(
            f"the trace's planner ({trace.planner.algorithm}, {trace.planner.objective}, "
            f"replan_every {trace.planner.replan_every}) is not the property's ("
            f"{expected.algorithm}, {expected.objective}, replan_every {expected.replan_every})"
        )
    if trace.seed != mission.planner.seed:
        problems.append(
            f"the trace's seed {trace.seed} is not the scenario's {mission.planner.seed}"
        )
    if trace.horizon != mission.horizon:
        problems.append(
            f"the trace's horizon {trace.horizon} is not the scenario's {mission.horizon}"
        )
    if trace.scenario.name != mission.name:
        problems.append(f"the trace's mission {trace.scenario.name!r} is not {mission.name!r}")
    if trace.status != "violated":
        problems.append(f"the trace's verdict is {trace.status}, not violated")
    bound = Bound.of(mission, trace.spec)
    if trace.bound != bound:
        problems.append("the trace's bound (horizon, envelope) is not the property's")
    if bound.envelope is None and trace.events:
        problems.append("the property's runs have no disturbance, but the trace has some")
    return problems


def replay(
    trace: Trace | Mapping[str, object],
    mission: Mission,
    sha256: str | None = None,
    *,
    specs: Collection[PropertySpec] | None = None,
) -> Replay:
    """Re-run ``trace`` through the executor and check it step by step.

    Parameters
    ----------
    trace
        A trace (of :func:`~syncguard.verifier.trace.load_trace`, or as built by the
        verifier), or a ``syncguard-trace/1`` document (schema-checked and decoded here).
    mission
        The scenario's mission (planned by the property's planner, as the verifier does).
    sha256
        The scenario file's hash, checked against the trace's when given.
    specs
        The properties that may have been checked on the scenario (``syncguard verify``'s:
        its ``check:`` entries and the ``--property`` defaults); when given, the trace's
        property must be one of them, whatever its plan quantifier (``--plans`` sets any).
        Without it the property is taken as given and only judged again on the replay.

    Raises
    ------
    syncguard.model.TraceError
        ``trace`` is a document that is not a valid trace.
    """
    problems: list[str] = []
    if not isinstance(trace, Trace):
        if trace.get("format") != FORMAT:
            return Replay(False, (f"not a {FORMAT} trace",), ())
        trace = parse_trace(trace)
    if sha256 is not None and trace.scenario.sha256 != sha256:
        problems.append("the scenario file changed since the trace was written (SHA-256 differs)")
    if specs is not None and not any(_same_check(trace.spec, s) for s in specs):
        problems.append(
            f"the trace's property ({trace.spec.label()}) is not one verify checks on the "
            "scenario (a check: entry, or a --property default)"
        )
    m = planned_by(mission, trace.spec.algorithm)
    if trace.agents != m.agent_names:
        return Replay(
            False,
            (
                *problems,
                f"the trace's agents ({', '.join(trace.agents)}) are not the scenario's "
                f"({', '.join(m.agent_names)})",
            ),
            (),
        )
    if trace.spec.agent is not None and trace.spec.agent not in m.agent_names:
        unknown = f"the property's agent {trace.spec.agent!r} is not an agent of the scenario"
        return Replay(False, (*problems, unknown), ())
    planner = ReplayPlanner(m, trace.records, own=trace.spec.plans == "own")
    executor = Executor(m, planner)
    problems.extend(_header_problems(trace, m))
    try:
        state = _run(executor, trace, problems)
    except (DisturbanceError, TransitionError, PlanError, ModelError, TraceError) as exc:
        return Replay(False, (*problems, f"the executor refused the trace: {exc}"), ())
    problems.extend(planner.problems)
    if executor.outcome(state) != trace.outcome:
        problems.append("the replayed outcome (task time, aborts) differs from the trace's")
    if state.events != trace.events:
        problems.append(
            "the trace's disturbances are not the ones the replay applied (each must be of a "
            "step of the run, in step order)"
        )
    records = state.records
    if len(records) != len(trace.records):
        problems.append(f"the trace has {len(trace.records)} steps, the replay {len(records)}")
    for rec, recorded in zip(records, trace.records, strict=False):
        differ = _differences(rec, recorded)
        if differ:
            problems.append(
                f"step {rec.step}: the replayed record differs from the trace ({', '.join(differ)})"
            )
    violation = rejudge(m, trace.spec, records, trace.violation)
    if violation is not None:
        problems.append(violation)
    return Replay(not problems, tuple(problems), records)


def _run(executor: Executor, trace: Trace, problems: list[str]) -> ExecState:
    """The replayed run: the recorded events and plans; Algorithm 2's own recovery paths, or
    (``plans: every-optimal``) the recorded ones, each checked to be a shortest one."""
    state = executor.init()
    every = trace.spec.plans == "every-optimal"
    while not state.finished:
        k = state.step + 1
        events = [e for e in trace.events if e.step == k]
        if not every:
            state = executor.step(state, events)
            continue
        branches = executor.branches(state, events)
        recorded = trace.records[k].recoveries if k < len(trace.records) else None
        chosen = next((b for b in branches if b.records[-1].recoveries == recorded), None)
        if chosen is None:
            problems.append(
                f"step {k}: the recorded recoveries are not shortest recovery paths of "
                "Algorithm 2 (or not the ones the step needs)"
            )
            chosen = branches[0]
        state = chosen
    return state


def rejudge(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], claimed: Violation
) -> str | None:
    """Judge the replayed run again: ``None`` if it shows the ``claimed`` violation (a trace's
    ``violation``) — its step, agent and words, each derived again as the verifier derives
    them — else why not."""
    if spec.name == "plan":
        return _rejudge_plan(mission, records, claimed)
    if spec.name == "recoverability":
        return _rejudge_recoverability(mission, spec, records, claimed)
    j = judge(mission, spec, records, final=True)
    if j.kind != "counterexample":
        return f"the replayed run does not violate the property ({j.kind}: {j.reason})"
    if j.step != claimed.step or j.agent != claimed.agent:
        return f"the replayed violation is at step {j.step} ({j.agent}), not as claimed"
    if j.reason != claimed.what:
        return f"the replayed violation reads {j.reason!r}, not as claimed"
    return None


def _rejudge_plan(
    mission: Mission, records: Sequence[StepRecord], claimed: Violation
) -> str | None:
    """``plan``: τ^0 does not exist — 𝒪, asked again, finds no initial plan — at step 0, of
    no single agent, for the reason 𝒪 gives (see :func:`no_plan_problem`)."""
    if not records or records[0].plan is not None or claimed.step != 0:
        return "the replay made an initial plan: the claimed infeasibility is not shown"
    if claimed.agent is not None:
        return f"an infeasible initial plan is no agent's, not {claimed.agent}'s as claimed"
    why = no_plan_problem(PlanningProblem.initial(mission), mission.planner.seed, claimed.what)
    return None if why is None else f"the claimed violation: {why}"


def _rejudge_recoverability(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], claimed: Violation
) -> str | None:
    """``recoverability``: the run's one disturbance (the undisturbed run disturbed once, as
    :func:`~syncguard.verifier.recoverability.survey` does), of the property's agent if it
    names one, is not recoverable within its bound, and the claim says so in the survey's
    words: its step, agent, event, ``n*`` and bound."""
    k, agent = claimed.step, claimed.agent
    if not isinstance(k, int) or not isinstance(agent, str) or not 0 < k < len(records):
        return "the claimed violation names no step or agent of the run"
    applied = [d.event for r in records for d in r.disturbances]
    if len(applied) != 1:
        return f"the run has {len(applied)} disturbance(s); a recoverability trace has one"
    event = applied[0]
    if (event.step, event.agent) != (k, agent):
        return (
            f"the run's disturbance is {event.agent}'s at step {event.step}, "
            f"not {agent}'s at step {k} as claimed"
        )
    if spec.agent is not None and agent != spec.agent:
        return f"the property is about {spec.agent}'s disturbances, not {agent}'s"
    n_star = recovery_of(records[k], agent)
    bound = recovery_bound(mission, spec, records, k, agent)
    if n_star is not None and (bound is None or n_star <= bound):
        return f"the replay recovers {agent} at step {k} within the bound"
    what = (
        f"{agent}'s disturbance at step {k} ({event_text(event)}) is "
        + ("unrecoverable" if n_star is None else f"recovered in n* = {n_star}")
        + ("" if bound is None else f", bound {bound}")
    )
    if what != claimed.what:
        return f"the replayed violation reads {what!r}, not as claimed"
    return None


__all__ = ["Replay", "ReplayPlanner", "no_plan_problem", "rejudge", "replay"]
