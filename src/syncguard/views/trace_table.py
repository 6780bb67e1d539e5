"""``trace show`` as text: the header lines and the step-by-agent table of a counterexample.

Rows are steps, columns agents: each cell holds the realized state (``*`` in sync), what the
agent's own (eigen) plan, the planner's belief of it and the planner's plan said for that step
(as held before it), and what happened to the agent; the last column holds the planner's
working set, the confirmed sites and the team's events. The violation is marked.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from rich.table import Table
from rich.text import Text

from syncguard.executor import StepRecord
from syncguard.model import AgentPlan, AgentState, JointPlan
from syncguard.verifier.coverage import Violation
from syncguard.verifier.trace import Trace


def state_text(state: AgentState | None) -> str:
    return "-" if state is None else str(state)


def plan_state(plan: AgentPlan | None, k: int) -> AgentState | None:
    """An agent plan's state at step ``k`` (``None``: no plan, or outside it)."""
    return None if plan is None or not plan.covers(k) else plan.at(k)


def joint_state(plan: JointPlan | None, agent: str, k: int) -> AgentState | None:
    """A joint plan's state of ``agent`` at step ``k`` (``None``: no plan, or outside it)."""
    return None if plan is None else plan_state(plan.project(agent), k)


def violation_place(violation: Violation) -> str:
    """``at step 4, agent U``; a violation of no single step (the plan property) is ``at the
    start``, so that no ``None`` reaches the reader."""
    step = violation.step
    where = "at the start" if step is None else f"at step {step}"
    return where + (f", agent {violation.agent}" if violation.agent else "")


def header_lines(trace: Trace, trace_file: str) -> list[str]:
    """The lines above the table: scenario, property and verdict, violation, disturbances,
    outcome and the legend."""
    sc = trace.scenario
    v = trace.violation
    planner = trace.planner
    lines = [
        f"trace {trace_file}: scenario {sc.path} ({sc.name}, sha256 {sc.sha256[:12]}…)",
        f"property: {trace.spec.label()}; verdict: {trace.status} "
        f"(planner {planner.algorithm}, {planner.objective}, seed {trace.seed}, "
        f"horizon {trace.horizon})",
        f"violation {violation_place(v)}: {v.what}",
    ]
    if trace.events:
        parts = []
        for e in trace.events:
            change = [f"to {e.to}"] if e.to else []
            if e.energy_loss:
                change.append(f"energy -{e.energy_loss}")
            parts.append(f"step {e.step} {e.agent} {' '.join(change)}")
        lines.append("disturbances: " + "; ".join(parts))
    else:
        lines.append("disturbances: none")
    out = trace.outcome
    task = "task time " + str(out.task_time) if out.task_time is not None else "task not done"
    aborts = "; ".join(f"step {a.step}: {a.reason}" for a in out.aborts)
    lines.append(f"outcome: {task}" + (f"; aborts: {aborts}" if aborts else ""))
    lines.append(
        "legend: node/e<energy>; * in sync; e: b: p: the agent's eigen plan, the planner's "
        "belief of it and the planner's plan for that step (as held before it)"
    )
    return lines


@dataclass(frozen=True)
class TraceSteps:
    """A trace's step records, read per agent by name."""

    agents: tuple[str, ...]
    records: Sequence[StepRecord]

    def held(self, i: int) -> StepRecord:
        """The record whose plans were held for record ``i``: the one before (0: itself)."""
        return self.records[i - 1] if i > 0 else self.records[0]

    def eigen(self, i: int, agent: str) -> AgentPlan | None:
        return self.records[i].eigen[self.agents.index(agent)]

    def agent_events(self, i: int, agent: str) -> list[str]:
        """What happened to ``agent`` at record ``i``, in words."""
        rec = self.records[i]
        events = []
        for d in rec.disturbances:
            if d.event.agent == agent:
                events.append(f"disturbed {state_text(d.intended)} → {state_text(d.actual)}")
        for r in rec.recoveries:
            if r.agent == agent:
                path = " ".join(state_text(s) for s in r.path)
                events.append(f"recovers n*={r.n_star}: {path}")
        if agent in rec.unrecoverable:
            events.append("unrecoverable")
        for lost in rec.lost:
            if lost.agent == agent:
                events.append(f"LOST: {lost.reason}")
        for u in rec.uploads:
            if u.agent == agent and (u.sites or rec.step == 0 or self.sync_event(i, agent)):
                events.append(f"uploads ({', '.join(u.sites) or 'no sites'})")
        for site, by in rec.satisfied:
            if by == agent:
                events.append(f"visits {site}")
        if agent in rec.delivered and self.plan_changed(i, agent):
            events.append("receives a new plan")
        return events

    def sync_event(self, i: int, agent: str) -> bool:
        """``agent`` syncs at record ``i`` and was not in sync at the record before."""
        if agent not in self.records[i].synced:
            return False
        return i == 0 or agent not in self.records[i - 1].synced

    def plan_changed(self, i: int, agent: str) -> bool:
        """The agent's eigen plan from this step on differs from the one it held before."""
        if i == 0:
            return self.eigen(0, agent) is not None
        k = self.records[i].step
        new, old = self.eigen(i, agent), self.eigen(i - 1, agent)
        if new is None or old is None:
            return new is not old
        ahead = range(k, k + len(new.states))
        return [plan_state(new, t) for t in ahead] != [plan_state(old, t) for t in ahead]

    def team_events(self, i: int) -> list[str]:
        rec = self.records[i]
        events = []
        before = set(self.records[i - 1].confirmed) if i > 0 else set()
        new = [s for s in rec.confirmed if s not in before]
        if new:
            events.append(f"confirmed +{', '.join(new)}")
        if rec.planner_called and not rec.plan_found:
            events.append(f"no plan: {rec.explanation or 'the planner gave no explanation'}")
        return events

    def changed(self, i: int, agents: Sequence[str], violation_step: int | None) -> bool:
        """Whether anything happened at record ``i`` (for ``--changes``)."""
        if i == 0 or self.records[i].step == violation_step or self.team_events(i):
            return True
        return any(self.agent_events(i, a) or self.sync_event(i, a) for a in agents)

    def agent_cell(self, i: int, agent: str, violation: Violation) -> Text:
        rec = self.records[i]
        k = rec.step
        held = self.held(i)
        index = self.agents.index(agent)
        realized = rec.realized[index]
        eigen = plan_state(held.eigen[index], k)
        belief = plan_state(held.beliefs[index], k)
        plan = joint_state(held.plan, agent, k)
        text = Text()
        off = eigen is not None and eigen != realized
        text.append(state_text(realized), style="bold red" if off else "bold")
        if agent in rec.synced:
            text.append(" *", style="green")
        text.append("\n")
        for tag, value in (("e", eigen), ("b", belief), ("p", plan)):
            if tag != "e":
                text.append(" ")
            style = "dim" if value == realized else "yellow"
            text.append(f"{tag}:{state_text(value)}", style=style)
        for event in self.agent_events(i, agent):
            text.append("\n" + event, style="cyan")
        if violation.step == k and violation.agent == agent:
            text.append("\n✗ VIOLATION", style="bold red")
        return text

    def sites_cell(self, i: int, violation: Violation) -> Text:
        rec = self.records[i]
        text = Text()
        text.append("open: " + (", ".join(rec.working_set) or "-"))
        text.append("\nconfirmed: " + (", ".join(rec.confirmed) or "-"))
        if not rec.planner_called:
            text.append("\nplanner: not called", style="dim")
        for event in self.team_events(i):
            text.append("\n" + event, style="cyan")
        if violation.step == rec.step and violation.agent is None:
            text.append("\n✗ VIOLATION", style="bold red")
        return text


def trace_table(
    trace: Trace, agents: Sequence[str], first: int, last: int, *, changes: bool = False
) -> tuple[Table, int]:
    """The table of ``trace`` for ``agents`` over steps ``first..last`` (with ``changes``,
    only the steps where something happened).

    Returns
    -------
    tuple
        The table and how many steps it shows.
    """
    steps = TraceSteps(trace.agents, trace.records)
    violation = trace.violation
    table = Table(show_lines=True)
    table.add_column("step", justify="right")
    for name in agents:
        table.add_column(Text(name))  # names are data: never read as rich markup
    table.add_column("sites / planner")
    shown = 0
    for i, rec in enumerate(trace.records):
        k = rec.step
        if not first <= k <= last:
            continue
        if changes and not steps.changed(i, agents, violation.step):
            continue
        mark = Text(str(k))
        if violation.step == k:
            mark.append(" ✗", style="bold red")
        cells = [steps.agent_cell(i, a, violation) for a in agents]
        table.add_row(mark, *cells, steps.sites_cell(i, violation))
        shown += 1
    return table, shown


__all__ = [
    "TraceSteps",
    "header_lines",
    "joint_state",
    "plan_state",
    "state_text",
    "trace_table",
    "violation_place",
]
