"""``syncguard trace show | replay | render``: read counterexample traces (``syncguard-trace/1``).

``show`` prints a trace step by step (rows) and agent by agent (columns): the realized state,
what the agent's own (eigen) plan, the planner's belief of it and the planner's plan said for
that step, sync marks, disturbances, recoveries, uploads, site visits, plan deliveries, the
planner's working set and confirmed sites, and the violation. ``replay`` re-runs a trace
through the reference executor and exits 0 only when it is confirmed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from syncguard.cli import helptext, output
from syncguard.cli.common import load_or_exit, render_or_exit, write_file
from syncguard.cli.exit_codes import BAD_INPUT, OK, VIOLATED
from syncguard.model import AgentState, TraceError
from syncguard.verifier import replay, trace_schema
from syncguard.verifier.trace import (
    Trace,
    TraceJointPlan,
    TracePlan,
    TraceStep,
    check_schema,
    load_trace,
    parse_trace,
    read_json,
)
from syncguard.verifier.verdict import Violation


def _bad_trace(exc: TraceError) -> typer.Exit:
    err = output.stderr()
    for message in exc.messages:
        err.print(message, markup=False)
    return typer.Exit(BAD_INPUT)


def read_trace(path: str) -> Trace:
    """Read and validate a trace file, or print located problems and exit 2."""
    try:
        return load_trace(path)
    except TraceError as exc:
        raise _bad_trace(exc) from None


# -- show -------------------------------------------------------------------------------------


def state_text(state: AgentState | None) -> str:
    return "-" if state is None else str(state)


def plan_state(plan: TracePlan | None, k: int) -> AgentState | None:
    """An agent plan's state at step ``k`` (``None``: no plan, or outside it)."""
    return None if plan is None else plan.at(k)


def joint_state(plan: TraceJointPlan | None, agent: str, k: int) -> AgentState | None:
    """A joint plan's state of ``agent`` at step ``k``."""
    return None if plan is None else plan.project(agent).at(k)


def _held(steps: Sequence[TraceStep], i: int) -> TraceStep:
    """The record whose plans were held for step ``i``: the one before (step 0: itself)."""
    return steps[i - 1] if i > 0 else steps[0]


def agent_events(steps: Sequence[TraceStep], i: int, agent: str) -> list[str]:
    """What happened to ``agent`` at step record ``i``, in words."""
    rec = steps[i]
    k = rec.step
    events = []
    for d in rec.disturbances:
        if d.agent == agent:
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
        if u.agent == agent and (u.sites or k == 0 or _sync_event(steps, i, agent)):
            sites = ", ".join(u.sites) or "no sites"
            events.append(f"uploads ({sites})")
    for s in rec.satisfied:
        if s.agent == agent:
            events.append(f"visits {s.site}")
    if agent in rec.delivered and _plan_changed(steps, i, agent):
        events.append("receives a new plan")
    return events


def _sync_event(steps: Sequence[TraceStep], i: int, agent: str) -> bool:
    """``agent`` syncs at record ``i`` and was not in sync at the record before."""
    if agent not in steps[i].synced:
        return False
    return i == 0 or agent not in steps[i - 1].synced


def _plan_changed(steps: Sequence[TraceStep], i: int, agent: str) -> bool:
    """The agent's eigen plan from this step on differs from the one it held before."""
    if i == 0:
        return steps[0].eigen.get(agent) is not None
    k = steps[i].step
    new, old = steps[i].eigen.get(agent), steps[i - 1].eigen.get(agent)
    if new is None or old is None:
        return new is not old
    horizon = k + len(new.states)
    return [new.at(t) for t in range(k, horizon)] != [old.at(t) for t in range(k, horizon)]


def team_events(steps: Sequence[TraceStep], i: int) -> list[str]:
    rec = steps[i]
    events = []
    confirmed_before = set(steps[i - 1].confirmed) if i > 0 else set()
    new = [s for s in rec.confirmed if s not in confirmed_before]
    if new:
        events.append(f"confirmed +{', '.join(new)}")
    if rec.planner_called and not rec.plan_found:
        events.append(f"no plan: {rec.explanation or 'the planner gave no explanation'}")
    return events


def changed(
    steps: Sequence[TraceStep], i: int, agents: list[str], violation_step: int | None
) -> bool:
    """Whether anything happened at record ``i`` (for ``--changes``)."""
    rec = steps[i]
    if i == 0 or rec.step == violation_step or team_events(steps, i):
        return True
    return any(agent_events(steps, i, a) or _sync_event(steps, i, a) for a in agents)


def agent_cell(steps: Sequence[TraceStep], i: int, agent: str, violation: Violation) -> Text:
    rec = steps[i]
    k = rec.step
    held = _held(steps, i)
    realized = rec.realized[agent]
    eigen = plan_state(held.eigen.get(agent), k)
    belief = plan_state(held.beliefs.get(agent), k)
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
    for event in agent_events(steps, i, agent):
        text.append("\n" + event, style="cyan")
    if violation.step == k and violation.agent == agent:
        text.append("\n✗ VIOLATION", style="bold red")
    return text


def sites_cell(steps: Sequence[TraceStep], i: int, violation: Violation) -> Text:
    rec = steps[i]
    text = Text()
    text.append("open: " + (", ".join(rec.working_set) or "-"))
    text.append("\nconfirmed: " + (", ".join(rec.confirmed) or "-"))
    if not rec.planner_called:
        text.append("\nplanner: not called", style="dim")
    for event in team_events(steps, i):
        text.append("\n" + event, style="cyan")
    if violation.step == rec.step and violation.agent is None:
        text.append("\n✗ VIOLATION", style="bold red")
    return text


def parse_steps(value: str | None, last: int) -> tuple[int, int]:
    """``A:B`` (inclusive; either end may be left out) or ``A``, or exit 2."""
    if value is None:
        return 0, last
    text = value.strip()
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            first = int(a) if a.strip() else 0
            end = int(b) if b.strip() else last
        else:
            first = end = int(text)
    except ValueError:
        raise _bad(f"--steps: expected A:B, A: , :B or A (step numbers), not {value!r}") from None
    if first < 0 or end < first:
        raise _bad(f"--steps: {value!r} is an empty range")
    return first, end


def _bad(message: str) -> typer.Exit:
    output.stderr().print(message, markup=False)
    return typer.Exit(BAD_INPUT)


def violation_place(violation: Violation) -> str:
    """``at step 4, agent U``; a violation of no single step (the plan property) is ``at the
    start``, so that no ``None`` reaches the reader."""
    step = violation.step
    where = "at the start" if step is None else f"at step {step}"
    return where + (f", agent {violation.agent}" if violation.agent else "")


def header_lines(trace: Trace, trace_file: str) -> list[str]:
    sc = trace.scenario
    v = trace.violation
    planner = trace.planner
    where = violation_place(v)
    lines = [
        f"trace {trace_file}: scenario {sc.path} ({sc.name}, sha256 {sc.sha256[:12]}…)",
        f"property: {trace.spec.label()}; verdict: {trace.status} "
        f"(planner {planner.algorithm}, {planner.objective}, seed {trace.seed}, "
        f"horizon {trace.horizon})",
        f"violation {where}: {v.what}",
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


SHOW_EXAMPLE = """\b
Example:
  syncguard trace show trace.json --changes --steps 2:6
"""


def show(
    trace_file: Annotated[
        str,
        typer.Argument(
            metavar="TRACE", help="Trace file (JSON), as verify writes them.", show_default=False
        ),
    ],
    agents: Annotated[
        list[str] | None,
        typer.Option(
            "--agent",
            metavar="AGENT",
            help="Show only this agent; repeat for more.",
            show_default=False,
        ),
    ] = None,
    steps_opt: Annotated[
        str | None,
        typer.Option(
            "--steps",
            metavar="A:B",
            help="Show only steps A to B (inclusive); A: and :B leave one end open, a single "
            "number shows one step.",
            show_default=False,
        ),
    ] = None,
    changes: Annotated[
        bool,
        typer.Option(
            "--changes",
            help="Show only the steps where something happened: a disturbance, recovery, sync, "
            "new plan, site visit, planner failure or the violation.",
        ),
    ] = False,
) -> None:
    """Print a counterexample trace step by step, agent by agent, with the violation marked.

    Each cell holds the agent's realized state (node/e<energy>; * in sync), then e:, b: and
    p:, the agent's own (eigen) plan, the planner's belief of it and the planner's plan for
    that step, and what happened to the agent: disturbances, recoveries, uploads, site visits,
    new plans.

    Exit status: 0, or 2 for a file that is not a valid trace (the message locates the
    problem).
    """
    trace = read_trace(trace_file)
    names: list[str] = list(trace.agents)
    if agents:
        unknown = [a for a in agents if a not in names]
        if unknown:
            raise _bad(f"--agent: unknown agent {unknown[0]!r} (agents: {', '.join(names)})")
        names = [a for a in names if a in agents]
    steps = trace.steps
    first, last = parse_steps(steps_opt, steps[-1].step)
    violation = trace.violation
    out = output.stdout()
    if not out.is_terminal:
        out = Console(soft_wrap=True, highlight=False, width=100_000)
    for line in header_lines(trace, trace_file):
        out.print(line, markup=False)
    table = Table(show_lines=True)
    table.add_column("step", justify="right")
    for name in names:
        table.add_column(name)
    table.add_column("sites / planner")
    shown = 0
    for i, rec in enumerate(steps):
        k = rec.step
        if not first <= k <= last:
            continue
        if changes and not changed(steps, i, names, violation.step):
            continue
        mark = Text(str(k))
        if violation.step == k:
            mark.append(" ✗", style="bold red")
        cells = [agent_cell(steps, i, a, violation) for a in names]
        table.add_row(mark, *cells, sites_cell(steps, i, violation))
        shown += 1
    out.print(table)
    out.print(f"{shown} of {len(steps)} step(s) shown", markup=False)
    raise typer.Exit(OK)


# -- replay -----------------------------------------------------------------------------------


def scenario_bases(recorded: str, trace_file: str) -> list[Path]:
    """The directories a relative recorded scenario path is tried against, in order: the
    trace's directory and each of its ancestors (a checked-in trace records a path relative to
    the repository root, ``verify``'s default ``syncguard-traces/`` one relative to its parent),
    then the current directory. Empty for an absolute path."""
    import os

    if Path(recorded).is_absolute():
        return []
    here = Path(os.path.abspath(trace_file)).parent
    bases: list[Path] = []
    for base in (here, *here.parents, Path.cwd()):
        if base not in bases:
            bases.append(base)
    return bases


def _shown(path: Path) -> str:
    """``path`` relative to the current directory when it lies below it, else absolute."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _file_sha256(path: Path) -> str | None:
    import hashlib

    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def find_scenario(recorded: str, sha256: str | None, trace_file: str) -> str | None:
    """The scenario file a trace names, or ``None`` when none of :func:`scenario_bases` holds
    it. An absolute path is taken as it is. When several candidates exist, the first whose
    SHA-256 is the trace's wins (if none is, the first: replay then reports the difference)."""
    if Path(recorded).is_absolute():
        return recorded if Path(recorded).is_file() else None
    found = [base / recorded for base in scenario_bases(recorded, trace_file)]
    found = [c for c in found if c.is_file()]
    if len(found) > 1 and sha256 is not None:
        for candidate in found:
            if _file_sha256(candidate) == sha256:
                return _shown(candidate)
    return _shown(found[0]) if found else None


def scenario_not_found(recorded: str, trace_file: str) -> str:
    """Why a trace's scenario was not found: what was tried, and the way out."""
    bases = scenario_bases(recorded, trace_file)
    if not bases:
        return f"{trace_file}: scenario {recorded}: no such file; give --scenario FILE"
    cwd = Path.cwd()
    tried = ", ".join(f"{b} (the current directory)" if b == cwd else str(b) for b in bases)
    return (
        f"{trace_file}: scenario {recorded}: not found relative to the trace's directory, its "
        f"parents or the current directory (tried {tried}); give --scenario FILE"
    )


REPLAY_EXAMPLE = """\b
Example:
  syncguard trace replay trace.json
"""


def replay_command(
    trace_file: Annotated[
        str, typer.Argument(metavar="TRACE", help="Trace file (JSON).", show_default=False)
    ],
    scenario: Annotated[
        str | None,
        typer.Option(
            "--scenario",
            metavar="FILE",
            help="The scenario file (default: the one the trace names, looked up relative to "
            "the trace's directory, its parents and the current directory).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Replay a trace through the reference executor and check it step by step.

    Checks every step against the executor, every recorded plan against its planning problem,
    the scenario's SHA-256 and the claimed violation.

    Exit status: 0 (and "confirmed") only if all agree; 1 otherwise, with every problem
    printed; 2 for bad input.
    """
    trace = read_trace(trace_file)
    path = scenario
    if path is None:
        recorded = trace.scenario.path
        path = find_scenario(recorded, trace.scenario.sha256, trace_file)
        if path is None:
            raise _bad(scenario_not_found(recorded, trace_file))
    sc = load_or_exit(path)
    out = output.stdout()
    result = replay(trace, sc.mission, sc.sha256)
    problems = list(result.problems)
    if result.confirmed:
        out.print(
            f"{trace_file}: confirmed ({len(trace.steps)} steps replayed against {path}; "
            f"violation {violation_place(trace.violation)}: {trace.violation.what})",
            markup=False,
        )
        raise typer.Exit(OK)
    out.print(f"{trace_file}: not confirmed ({len(problems)} problem(s)):", markup=False)
    for problem in problems:
        out.print(f"  {problem}", markup=False)
    raise typer.Exit(VIOLATED)


# -- render -----------------------------------------------------------------------------------

RENDER_SUFFIXES = (".html", ".svg", ".png", ".dot")


RENDER_EXAMPLES = """\b
Examples:
  syncguard trace render trace.json -o view.html
  syncguard trace render trace.json -o plans.svg
"""


def render_command(
    trace_file: Annotated[
        str,
        typer.Argument(
            metavar="TRACE",
            help="Trace file, or a run record of simulate --out.",
            show_default=False,
        ),
    ],
    out_file: Annotated[
        str,
        typer.Option(
            "-o",
            "--out",
            metavar="FILE",
            help="Output file: .html (the viewer page), or .svg, .png or .dot (the plan "
            "versions, drawn by graphviz).",
            show_default=False,
        ),
    ],
    scenario: Annotated[
        str | None,
        typer.Option(
            "--scenario",
            metavar="FILE",
            help="The scenario file, for the map (default: the one the trace names).",
            show_default=False,
        ),
    ] = None,
) -> None:
    """Render a trace as an HTML viewer page, or draw its plan versions with graphviz.

    The suffix of -o picks the output. The .html page is self-contained (no network access,
    it works from file://): the map with every agent at the current step, a step slider, the
    selected agent's realized path, eigen plan, the planner's belief and plan, disturbances,
    recoveries, a timeline and the violation. .svg, .png and .dot draw which plan every agent
    held at every step, with the planner's plan versions.

    Exit status: 0, or 2 for bad input (an invalid trace, an unknown suffix, a missing output
    directory).
    """
    from syncguard.views import viewer

    suffix = Path(out_file).suffix.lower()
    if suffix not in RENDER_SUFFIXES:
        raise _bad(
            f"-o {out_file}: unknown output type {suffix or '(none)'!r}; use one of "
            f"{', '.join(RENDER_SUFFIXES)}"
        )
    parent = Path(out_file).parent
    if not parent.is_dir():
        raise _bad(f"-o {out_file}: directory {parent} does not exist")
    trace: Trace | None = None
    try:
        data = read_json(trace_file)
        if isinstance(data, dict) and viewer.is_run_record(data):
            check_schema(trace_file, data, viewer.run_record_schema(trace_schema()))
        else:
            trace = parse_trace(data, trace_file)
            data = trace.document
    except TraceError as exc:
        raise _bad_trace(exc) from None
    if suffix != ".html":
        from syncguard.views.plan_versions import render_plan_versions

        render_or_exit(render_plan_versions, data, out_file)
        raise typer.Exit(OK)
    warnings: list[str] = []
    mission = None
    path: str | None = scenario
    if path is None and trace is not None:
        recorded = trace.scenario.path
        path = find_scenario(recorded, trace.scenario.sha256, trace_file)
        if path is None:
            why = scenario_not_found(recorded, trace_file).removeprefix(f"{trace_file}: ")
            warnings.append(f"{why} for the map (it shows only the trace's nodes)")
    if path is not None:
        sc = load_or_exit(path)
        mission = sc.mission
        if trace is not None and sc.sha256 != trace.scenario.sha256:
            warnings.append(f"scenario {path} changed since the trace was written (SHA-256)")
        unknown = [a for a in data["agents"] if a not in mission.agent_names]
        if unknown:
            raise _bad(f"{path}: has no agent {unknown[0]!r} of {trace_file}; wrong --scenario?")
    elif trace is None:
        warnings.append("a run record does not name its scenario: give --scenario FILE for the map")
    view = viewer.view_data(
        trace if trace is not None else data,
        mission,
        source=Path(trace_file).name,
        scenario_path=path,
        warnings=warnings,
    )
    try:
        page = viewer.render_html(view)
    except OSError as exc:  # the page's assets cannot be read
        raise _bad(f"-o {out_file}: cannot write: {exc.strerror or exc}") from None
    write_file(out_file, page, what="viewer page")
    err = output.stderr()
    for w in warnings:
        err.print(f"warning: {w}", markup=False)
    output.stdout().print(f"wrote {out_file}", markup=False)
    raise typer.Exit(OK)


def register(app: typer.Typer) -> None:
    """Add the ``trace`` sub-app to ``app``."""
    sub = typer.Typer(
        cls=helptext.Group,
        help="Show, replay and render counterexample traces (format syncguard-trace/1).",
        short_help="Show, replay and render counterexample traces.",
        epilog="Run 'syncguard trace COMMAND -h' for the options of a command.",
        no_args_is_help=True,
        rich_markup_mode=None,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    sub.command(
        "show",
        cls=helptext.Command,
        short_help="Print a trace step by step, per agent.",
        epilog=SHOW_EXAMPLE,
    )(show)
    sub.command(
        "replay",
        cls=helptext.Command,
        short_help="Re-run a trace through the reference executor.",
        epilog=REPLAY_EXAMPLE,
    )(replay_command)
    sub.command(
        "render",
        cls=helptext.Command,
        short_help="Draw a trace: HTML viewer or plan versions.",
        epilog=RENDER_EXAMPLES,
    )(render_command)
    app.add_typer(sub, name="trace")
