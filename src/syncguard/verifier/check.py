"""Checking one property of one scenario: the verdict, with its bound, coverage and trace."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from syncguard import __version__
from syncguard.encodings import z3_version
from syncguard.executor import ExecState, Executor, StepRecord
from syncguard.executor.serialize import outcome_data
from syncguard.model import (
    DisturbanceError,
    DisturbanceEvent,
    InternalError,
    Mission,
    next_sync_step,
)
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import Infeasible, Solution
from syncguard.scenario import Scenario
from syncguard.verifier.properties import Judgement, PropertySpec, judge
from syncguard.verifier.search import BudgetExceeded, CachingPlanner, Coverage, explore, solve_once
from syncguard.verifier.trace import build_trace, mission_for, replay

Status = Literal["holds", "violated", "vacuous", "unknown"]


@dataclass(frozen=True)
class Verdict:
    """A property's verdict as plain data (docs/design.md §5).

    ``data()`` is deterministic (no wall-clock times): the same input gives the same JSON
    byte for byte; ``seconds`` is kept apart for people.
    """

    status: Status
    spec: PropertySpec
    scenario: str
    sha256: str
    mission: str
    bound: dict[str, Any]
    coverage: dict[str, Any]
    reason: str
    violation: dict[str, Any] | None = None
    trace: dict[str, Any] | None = None
    profile: list[dict[str, Any]] | None = None
    expect: str | None = None
    line: int = 0
    column: int = 0
    seconds: float = 0.0
    provenance: dict[str, Any] = field(default_factory=dict)

    @property
    def matches(self) -> bool | None:
        """Whether the verdict is what the scenario's ``expect`` says (``None``: no expect)."""
        return None if self.expect is None else self.expect == self.status

    def data(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "mission": self.mission,
            "property": self.spec.label(),
            "status": self.status,
            "expect": self.expect,
            "reason": self.reason,
            "bound": self.bound,
            "coverage": self.coverage,
            "violation": self.violation,
            "provenance": self.provenance,
        }
        if self.profile is not None:
            out["profile"] = self.profile
        return out


def _bound(mission: Mission, spec: PropertySpec) -> dict[str, Any]:
    env = mission.envelope
    envelope = None
    if env is not None and spec.disturbed and spec.name != "plan":
        envelope = {
            "agents": list(env.agents),
            "steps": [env.first, env.last],
            "radius": env.radius,
            "energy_loss": env.energy_loss,
            "max_events": env.max_events,
        }
    return {"horizon": mission.horizon, "envelope": envelope}


def _provenance(scenario: Scenario, mission: Mission) -> dict[str, Any]:
    return {
        "tool": f"syncguard {__version__}",
        "z3": z3_version(),
        "scenario_sha256": scenario.sha256,
        "seed": mission.planner.seed,
        "planner": mission.planner.algorithm,
    }


def check(
    scenario: Scenario,
    spec: PropertySpec,
    *,
    budget_seconds: float | None = None,
    on_progress: Callable[[Coverage], None] | None = None,
    expect: str | None = None,
    line: int = 0,
    column: int = 0,
    started: float | None = None,
) -> Verdict:
    """Check ``spec`` on ``scenario``.

    Parameters
    ----------
    budget_seconds
        The time budget; it counts from ``started`` (a ``time.monotonic()`` value, default
        now), so a caller that spent part of it already (loading the scenario) passes when
        the budget began.

    Returns
    -------
    Verdict
        ``holds`` only when every run of the bound was covered; ``violated`` only with a trace
        that the executor confirmed; ``unknown`` when the budget ran out or the solver gave up.

    Raises
    ------
    InternalError
        A counterexample the executor does not confirm (a bug).
    """
    start = time.monotonic() if started is None else started
    deadline = None if budget_seconds is None else start + budget_seconds
    mission = scenario.mission
    if spec.algorithm is not None:
        mission = mission_for(mission, spec.algorithm)
    common: dict[str, Any] = {
        "spec": spec,
        "scenario": scenario.path,
        "sha256": scenario.sha256,
        "mission": mission.name,
        "bound": _bound(mission, spec),
        "expect": expect,
        "line": line,
        "column": column,
        "provenance": _provenance(scenario, mission),
    }
    timeout_ms = None if deadline is None else max(1, int((deadline - time.monotonic()) * 1000))
    planner = CachingPlanner(mission, timeout_ms=timeout_ms)
    try:
        if spec.name == "plan":
            verdict = _check_plan(scenario, mission, spec, planner, common)
        elif spec.name == "recoverability":
            verdict = _check_recoverability(scenario, mission, spec, planner, common, deadline)
        else:
            verdict = _check_search(scenario, mission, spec, planner, common, deadline, on_progress)
    except BudgetExceeded as exc:
        verdict = Verdict(
            status="unknown",
            reason=f"{exc} after {budget_seconds} s",
            coverage={"method": "explicit", "complete": False},
            **common,
        )
    if planner.unknown and verdict.status == "holds":
        verdict = Verdict(
            status="unknown",
            reason=f"the solver gave no answer on {planner.unknown} planning call(s)",
            coverage=verdict.coverage,
            **common,
        )
    return _timed(verdict, time.monotonic() - start)


def _timed(verdict: Verdict, seconds: float) -> Verdict:
    return replace(verdict, seconds=seconds)


def _coverage(coverage: Coverage, planner: CachingPlanner, complete: bool) -> dict[str, Any]:
    return {
        "method": "explicit",
        "complete": complete,
        "runs": coverage.runs,
        "runs_by_events": {str(k): v for k, v in sorted(coverage.sequences_by_events.items())},
        "runs_holding": coverage.holds,
        "runs_excluded_by_hypothesis": coverage.excluded,
        "runs_vacuous": coverage.vacuous,
        "states": coverage.states,
        "solver_calls": planner.solver_calls,
        "cache_hits": planner.hits,
    }


def _check_plan(
    scenario: Scenario,
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    common: dict[str, Any],
) -> Verdict:
    problem = PlanningProblem.initial(mission)
    result = solve_once(problem, seed=mission.planner.seed, timeout_ms=planner.inner.timeout_ms)
    cov = {"method": "symbolic", "complete": True, "solver_calls": result.stats.solver_calls}
    if isinstance(result, Solution):
        return Verdict(
            status="holds",
            reason=f"τ^0 exists: {result.objective} {result.value}",
            coverage=cov,
            **common,
        )
    if isinstance(result, Infeasible):
        executor = Executor(mission, planner)
        state = executor.init()
        violation = {"step": 0, "agent": None, "what": result.explanation(problem)}
        return _violated(scenario, mission, spec, executor, state, violation, cov, common)
    return Verdict(
        status="unknown",
        reason=f"the solver gave no answer: {result.reason}",
        coverage=cov,
        **common,
    )


def _finish(executor: Executor, state: ExecState) -> ExecState:
    """The rest of a run with no more disturbances (so a trace shows the whole run)."""
    while not state.finished:
        state = executor.step(state, ())
    return state


def _violated(
    scenario: Scenario,
    mission: Mission,
    spec: PropertySpec,
    executor: Executor,
    state: ExecState,
    violation: dict[str, Any],
    coverage: dict[str, Any],
    common: dict[str, Any],
) -> Verdict:
    state = _finish(executor, state)
    verdict_data = {"status": "violated", "bound": common["bound"], "coverage": coverage}
    trace = build_trace(
        path=scenario.path,
        sha256=scenario.sha256,
        mission=mission,
        spec=spec,
        verdict=verdict_data,
        records=state.records,
        events=state.events,
        violation=violation,
        outcome=outcome_data(executor.outcome(state)),
    )
    confirmed = replay(trace, scenario.mission, scenario.sha256)
    if not confirmed.confirmed:
        raise InternalError(
            "a counterexample was not confirmed by the executor: " + "; ".join(confirmed.problems)
        )
    return Verdict(
        status="violated",
        reason=violation["what"],
        coverage=coverage,
        violation=violation,
        trace=trace,
        **common,
    )


def _check_search(
    scenario: Scenario,
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    common: dict[str, Any],
    deadline: float | None,
    on_progress: Callable[[Coverage], None] | None,
) -> Verdict:
    found, coverage = explore(mission, spec, planner, deadline=deadline, on_progress=on_progress)
    cov = _coverage(coverage, planner, complete=True)
    if found is not None:
        j = found.judgement
        violation = {"step": j.step, "agent": j.agent, "what": j.reason}
        executor = Executor(mission, planner)
        return _violated(scenario, mission, spec, executor, found.state, violation, cov, common)
    if coverage.holds:
        return Verdict(
            status="holds",
            reason=f"no run violates it ({coverage.runs} runs covered, {coverage.excluded} "
            "excluded by the hypothesis)",
            coverage=cov,
            **common,
        )
    reason = (
        "the hypothesis admits no run" if coverage.excluded else "no run reaches the conclusion"
    )
    example = _vacuous_reason(mission, spec, planner)
    return Verdict(status="vacuous", reason=example or reason, coverage=cov, **common)


def _vacuous_reason(mission: Mission, spec: PropertySpec, planner: CachingPlanner) -> str:
    """Why the undisturbed run is vacuous or excluded (the reason to show people)."""
    executor = Executor(mission, planner)
    state = _finish(executor, executor.init())
    j = judge(mission, spec, state.records, final=True)
    return j.reason


# -- recoverability ---------------------------------------------------------------------------


def recovery_bound(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], step: int, agent: str
) -> int | None:
    """The ``n`` a disturbance of ``agent`` at ``step`` must be recoverable within: ``max_steps``,
    or the steps to the agent's next sync in the plan held before ``step`` (``None``: no bound
    of its own, it must only be recoverable before the horizon)."""
    if spec.max_steps is not None:
        return spec.max_steps
    if mission.always_in_sync(agent):
        return None
    plan = records[step - 1].plan
    if plan is None:
        return None
    nxt = next_sync_step(mission, plan, agent, step)
    return None if nxt is None else nxt - step


def recovery_of(record: StepRecord, agent: str) -> int | None:
    """``n*`` of ``agent``'s recovery at this step, or ``None`` if it was unrecoverable (or
    lost)."""
    for r in record.recoveries:
        if r.agent == agent:
            return r.n_star
    return None


def _check_recoverability(
    scenario: Scenario,
    mission: Mission,
    spec: PropertySpec,
    planner: CachingPlanner,
    common: dict[str, Any],
    deadline: float | None,
) -> Verdict:
    executor = Executor(mission, planner)
    env = mission.envelope
    states = [executor.init()]
    while not states[-1].finished:
        states.append(executor.step(states[-1], ()))
    profile: dict[tuple[str, int], dict[str, Any]] = {}
    checked = 0
    first_bad: tuple[ExecState, dict[str, Any]] | None = None
    if env is None or env.max_events == 0:
        return Verdict(
            status="vacuous",
            reason="the scenario's envelope allows no disturbance",
            coverage={"method": "explicit", "complete": True, "disturbances": 0},
            **common,
        )
    for before in states[:-1]:
        k = before.step + 1
        for agent, options in executor.disturbance_options(before).items():
            if spec.agent is not None and agent != spec.agent:
                continue
            for event in options:
                if deadline is not None and time.monotonic() > deadline:
                    raise BudgetExceeded("time budget exhausted")
                try:  # sub-steps 1-2 suffice: recovery happens before any replan
                    _, recoveries, _ = executor.recoveries_after(before, (event,))
                except DisturbanceError:
                    continue
                checked += 1
                n_star = next((r.n_star for r in recoveries if r.agent == agent), None)
                bound = recovery_bound(mission, spec, before.records, k, agent)
                row = profile.setdefault(
                    (agent, k),
                    {
                        "agent": agent,
                        "step": k,
                        "bound": bound,
                        "worst_n_star": 0,
                        "unrecoverable": [],
                    },
                )
                if n_star is None:
                    row["unrecoverable"].append(_event_text(event))
                else:
                    row["worst_n_star"] = max(row["worst_n_star"], n_star)
                bad = n_star is None or (bound is not None and n_star > bound)
                if bad and first_bad is None:
                    what = (
                        f"{agent}'s disturbance at step {k} ({_event_text(event)}) is "
                        + ("unrecoverable" if n_star is None else f"recovered in n* = {n_star}")
                        + ("" if bound is None else f", bound {bound}")
                    )
                    after = executor.step(before, (event,))
                    first_bad = (after, {"step": k, "agent": agent, "what": what})
    rows = [profile[key] for key in sorted(profile, key=lambda x: (mission.index(x[0]), x[1]))]
    cov = {
        "method": "explicit",
        "complete": True,
        "disturbances": checked,
        "solver_calls": planner.solver_calls,
        "cache_hits": planner.hits,
    }
    if first_bad is not None:
        verdict = _violated(
            scenario, mission, spec, executor, first_bad[0], first_bad[1], cov, common
        )
        return replace(verdict, profile=rows)
    if checked == 0:
        return Verdict(
            status="vacuous",
            reason="no disturbance of the envelope can happen in the undisturbed run",
            coverage=cov,
            profile=rows,
            **common,
        )
    return Verdict(
        status="holds",
        reason=f"all {checked} disturbances of the envelope are recoverable within the bound",
        coverage=cov,
        profile=rows,
        **common,
    )


def _event_text(event: DisturbanceEvent) -> str:
    parts = []
    if event.to is not None:
        parts.append(f"to {event.to}")
    if event.energy_loss:
        parts.append(f"energy -{event.energy_loss}")
    return ", ".join(parts) or "no change"


def rejudge(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], claimed: dict[str, Any]
) -> str | None:
    """Judge the replayed run again: ``None`` if it shows the claimed violation, else why not."""
    if spec.name == "plan":
        if records and records[0].plan is None and claimed.get("step") == 0:
            return None
        return "the replay made an initial plan: the claimed infeasibility is not shown"
    if spec.name == "recoverability":
        k, agent = claimed.get("step"), claimed.get("agent")
        if not isinstance(k, int) or not isinstance(agent, str) or k >= len(records):
            return "the claimed violation names no step or agent of the run"
        n_star = recovery_of(records[k], agent)
        bound = recovery_bound(mission, spec, records, k, agent)
        if n_star is None or (bound is not None and n_star > bound):
            return None
        return f"the replay recovers {agent} at step {k} within the bound"
    j: Judgement = judge(mission, spec, records, final=True)
    if j.kind != "fail":
        return f"the replayed run does not violate the property ({j.kind}: {j.reason})"
    if j.step != claimed.get("step") or j.agent != claimed.get("agent"):
        return f"the replayed violation is at step {j.step} ({j.agent}), not as claimed"
    return None
