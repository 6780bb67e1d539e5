"""``syncguard trace show | replay | render``: read counterexample traces (``syncguard-trace/1``).

``show`` prints a trace step by step (rows) and agent by agent (columns): the realized state,
what the agent's own (eigen) plan, the planner's belief of it and the planner's plan said for
that step, sync marks, disturbances, recoveries, uploads, site visits, plan deliveries, the
planner's working set and confirmed sites, and the violation. ``replay`` re-runs a trace
through the reference executor and exits 0 only when it is confirmed.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import check_directory, load_or_exit, render_or_exit, write_file
from syncguard.cli.exit_codes import BAD_INPUT, OK, VIOLATED
from syncguard.model import ScenarioError, TraceError
from syncguard.model.properties import PROPERTIES, PropertySpec
from syncguard.scenario import Scenario
from syncguard.scenario.loader import read_scenario_bytes, scenario_from_bytes
from syncguard.verifier import replay
from syncguard.verifier.trace import Trace, load_trace, load_trace_or_run
from syncguard.views.trace_table import header_lines, trace_table, violation_place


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
    first, last = parse_steps(steps_opt, trace.records[-1].step)
    out = output.stdout()
    if not out.is_terminal:
        out = output.console(width=100_000)
    for line in header_lines(trace, trace_file):
        out.print(line, markup=False)
    table, shown = trace_table(trace, names, first, last, changes=changes)
    out.print(table)
    out.print(f"{shown} of {len(trace.records)} step(s) shown", markup=False)
    raise typer.Exit(OK)


# -- replay -----------------------------------------------------------------------------------


def scenario_bases(recorded: str, trace_file: str) -> list[Path]:
    """The directories a relative recorded scenario path is tried against, in order: the
    trace's directory and each of its ancestors (a checked-in trace records a path relative to
    the repository root, ``verify``'s default ``syncguard-traces/`` one relative to its parent),
    then the current directory. Empty for an absolute path."""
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
    """The SHA-256 of a candidate scenario file, read as a scenario is (a regular file within
    the size limit); ``None`` when it cannot be read so."""
    import hashlib

    try:
        return hashlib.sha256(read_scenario_bytes(path)).hexdigest()
    except ScenarioError:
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


def load_named_scenario(path: str, trace_file: str, given: bool) -> Scenario:
    """Load the scenario of a trace. One the user ``given`` (``--scenario``) has its problems
    printed as usual; one the trace named is not echoed — a tampered trace may point at any
    file, whose content must not reach the terminal — and only its being invalid is said.
    Either is read as every scenario file is (:func:`~syncguard.scenario.loader.
    read_scenario_bytes`): a regular file within the size limit, opened without blocking, so
    a device, a named pipe or a huge file named by a trace is refused unread; that refusal,
    which holds nothing of the file, is printed."""
    if given:
        return load_or_exit(path)
    try:
        raw = read_scenario_bytes(path)
    except ScenarioError as exc:
        why = "; ".join(p.message for p in exc.problems)
        raise _bad(f"{trace_file}: scenario {path} (named by the trace): {why}") from None
    try:
        return scenario_from_bytes(raw, path)
    except ScenarioError as exc:
        raise _bad(
            f"{trace_file}: scenario {path} (named by the trace) is not a valid scenario file "
            f"({len(exc.problems)} problem(s); see them with: syncguard validate {path})"
        ) from None


def scenario_not_found(recorded: str, trace_file: str) -> str:
    """Why a trace's scenario was not found: what was tried, and the way out."""
    bases = scenario_bases(recorded, trace_file)
    if not bases:
        if os.path.exists(recorded):  # found, but not a regular file: never opened
            return f"{trace_file}: scenario {recorded}: not a regular file; give --scenario FILE"
        return f"{trace_file}: scenario {recorded}: no such file; give --scenario FILE"
    cwd = Path.cwd()
    tried = ", ".join(f"{b} (the current directory)" if b == cwd else str(b) for b in bases)
    return (
        f"{trace_file}: scenario {recorded}: not found relative to the trace's directory, its "
        f"parents or the current directory (tried {tried}); give --scenario FILE"
    )


def verify_specs(scenario: Scenario) -> list[PropertySpec]:
    """The properties ``syncguard verify`` checks on ``scenario``: its ``check:`` entries, and
    what ``--property NAME [--agent AGENT]`` gives (the property's defaults, as
    ``cli/verify_cmd.py`` builds them: ``until_sync`` for ``recoverability``). The plan
    quantifier is left as it is: ``--plans`` sets any on every one of them."""
    specs = [entry.spec for entry in scenario.checks]
    for name in PROPERTIES:
        for agent in (None, *scenario.mission.agent_names):
            spec = PropertySpec(name=name, agent=agent, until_sync=name == "recoverability")
            if not spec.problems():
                specs.append(spec)
    return specs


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
    the scenario's SHA-256, every header field (the property must be one verify checks on the
    scenario; agents, horizon, seed, planner, bound, disturbances and outcome as the executor
    derives them) and the claimed violation, judged again on the replayed run.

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
    sc = load_named_scenario(path, trace_file, given=scenario is not None)
    out = output.stdout()
    result = replay(trace, sc.mission, sc.sha256, specs=verify_specs(sc))
    problems = list(result.problems)
    if result.confirmed:
        out.print(
            f"{trace_file}: confirmed ({len(trace.records)} steps replayed against {path}; "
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

    Exit status: 0, or 2 for bad input (an invalid trace, an unknown suffix, an output file
    that cannot be written, or graphviz missing for .svg or .png: nothing is written then, and
    -o FILE.dot writes the source without graphviz).
    """
    from syncguard.views import viewer

    suffix = Path(out_file).suffix.lower()
    if suffix not in RENDER_SUFFIXES:
        raise _bad(
            f"-o {out_file}: unknown output type {suffix or '(none)'!r}; use one of "
            f"{', '.join(RENDER_SUFFIXES)}"
        )
    check_directory(out_file)  # before the trace is read; never an OSError (a name too long)
    try:
        source = load_trace_or_run(trace_file)
    except TraceError as exc:
        raise _bad_trace(exc) from None
    if suffix != ".html":
        from syncguard.views.plan_versions import render_plan_versions

        render_or_exit(render_plan_versions, source, out_file, engine="dot")
        raise typer.Exit(OK)
    trace = source if isinstance(source, Trace) else None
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
        sc = load_named_scenario(path, trace_file, given=scenario is not None)
        mission = sc.mission
        if trace is not None and sc.sha256 != trace.scenario.sha256:
            warnings.append(f"scenario {path} changed since the trace was written (SHA-256)")
        unknown = [a for a in source.agents if a not in mission.agent_names]
        if unknown:
            raise _bad(f"{path}: has no agent {unknown[0]!r} of {trace_file}; wrong --scenario?")
    elif trace is None:
        warnings.append("a run record does not name its scenario: give --scenario FILE for the map")
    view = viewer.view_data(
        source,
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
