"""Pictures made with graphviz: plan versions over time, and the map of a scenario.

:func:`render_plan_versions` draws, for a ``syncguard-trace/1`` trace (or a run record of
``simulate --out``), which plan every agent held at every step and the planner's plan versions,
with sync deliveries as edges. :func:`render_scenario` draws the abstraction: nodes at their
coordinates, edges, regions, starts, sync locations and task sites.

The output format follows the file's suffix: ``.svg``, ``.png`` (both laid out by graphviz's
programs) or ``.dot`` (the source only). Every file is written atomically. Without the graphviz
programs the ``.dot`` source is still written next to the requested file and
:class:`GraphvizNotFound` says how to install them.
"""

from __future__ import annotations

import html
import subprocess
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import graphviz
import typer

from syncguard.cli import output
from syncguard.cli.exit_codes import BAD_INPUT
from syncguard.cli.files import write_atomic
from syncguard.model import Mission
from syncguard.model.exceptions import SyncguardError
from syncguard.model.sync import AtRegion

FORMATS = (".svg", ".png", ".dot")
"""Output suffixes understood by the renderers."""

INSTALL_HINT = (
    "install graphviz to draw it: 'apt-get install graphviz' (Debian, Ubuntu), "
    "'brew install graphviz' (macOS), or see https://graphviz.org/download/"
)


class RenderError(SyncguardError, ValueError):
    """The picture cannot be written: unknown suffix, missing directory, bad input data."""


class GraphvizNotFound(SyncguardError, RuntimeError):
    """The graphviz program (``dot``/``neato``) is not installed.

    ``written`` lists the files written anyway (the ``.dot`` source).
    """

    def __init__(self, message: str, written: Sequence[str]) -> None:
        super().__init__(message)
        self.written: tuple[str, ...] = tuple(written)


# -- writing ------------------------------------------------------------------------------


def _check_target(out_path: str) -> tuple[Path, str]:
    target = Path(out_path)
    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise RenderError(
            f"{out_path}: unknown picture format {target.suffix or '(no suffix)'!r}; "
            "use .svg, .png or .dot"
        )
    parent = target.parent
    if not parent.is_dir():
        raise RenderError(f"{out_path}: directory {parent} does not exist")
    return target, suffix


def write_graph(source: str, out_path: str, engine: str = "dot") -> list[str]:
    """Write the graphviz ``source`` to ``out_path`` as SVG, PNG or DOT (by suffix).

    Parameters
    ----------
    source
        DOT source.
    out_path
        Target file; its suffix picks the format.
    engine
        The graphviz layout program (``dot``, ``neato``).

    Returns
    -------
    list[str]
        The files written.

    Raises
    ------
    RenderError
        Unknown suffix, missing directory, or graphviz failed on the source.
    GraphvizNotFound
        The layout program is missing; the ``.dot`` source was written next to ``out_path``.
    typer.Exit
        The file cannot be written (:func:`syncguard.cli.files.write_atomic` printed why;
        exit code 2).
    """
    target, suffix = _check_target(out_path)
    if suffix == ".dot":
        write_atomic(target, source, what="picture")
        return [str(target)]
    try:
        data = graphviz.Source(source, engine=engine).pipe(format=suffix[1:], quiet=True)
    except graphviz.ExecutableNotFound:
        dot_path = target.with_suffix(".dot")
        write_atomic(dot_path, source, what="graphviz source")
        raise GraphvizNotFound(
            f"{out_path}: the graphviz program {engine!r} was not found; wrote the source "
            f"{dot_path} instead; {INSTALL_HINT}",
            [str(dot_path)],
        ) from None
    except (graphviz.CalledProcessError, subprocess.CalledProcessError) as exc:
        detail = exc.stderr.decode("utf-8", "replace").strip() if exc.stderr else str(exc)
        raise RenderError(f"{out_path}: graphviz failed: {detail}") from None
    write_atomic(target, data, what="picture")
    return [str(target)]


T = TypeVar("T")


def render_or_exit(render: Callable[[T, str], list[str]], subject: T, out_path: str) -> list[str]:
    """Run ``render(subject, out_path)`` for a command: print what was written; on a
    :class:`RenderError` or :class:`GraphvizNotFound` print the message and exit 2."""
    err = output.stderr()
    try:
        written = render(subject, out_path)
    except GraphvizNotFound as exc:
        err.print(f"syncguard: {exc}", markup=False)
        raise typer.Exit(BAD_INPUT) from None
    except RenderError as exc:
        err.print(f"syncguard: {exc}", markup=False)
        raise typer.Exit(BAD_INPUT) from None
    for path in written:
        output.stdout().print(f"wrote {path}", markup=False)
    return written


# -- small DOT helpers ---------------------------------------------------------------------


def _q(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _attrs(**attrs: str | float | int | None) -> str:
    parts = []
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, str) and value.startswith("<") and value.endswith(">"):
            parts.append(f"{key}={value}")  # an HTML-like label
        else:
            parts.append(f"{key}={_q(str(value))}")
    return "[" + ", ".join(parts) + "]" if parts else ""


def _e(text: object) -> str:
    """Escape text for an HTML-like label."""
    return html.escape(str(text), quote=True)


PASTELS = (
    "#cfe2f3",
    "#d9ead3",
    "#fff2cc",
    "#ead1dc",
    "#d0e0e3",
    "#fce5cd",
    "#d9d2e9",
    "#f4cccc",
)
"""Fill colours of successive plan versions (cycled)."""

REGION_COLOURS = (
    "#9ecae1",
    "#fdae6b",
    "#a1d99b",
    "#bcbddc",
    "#fdd0a2",
    "#c7e9c0",
    "#fcbba1",
    "#dadaeb",
    "#c6dbef",
    "#e7cb94",
)
"""Fill colours of regions, in the order the scenario lists them (cycled)."""

DELIVERY = "#1f5fbf"
RECOVERY = "#e6550d"
VIOLATION = "#cb181d"
SITE = "#a50f15"
SITE_COLOURS = ("#a50f15", "#54278f", "#08519c", "#8c510a")
"""Outline colours of task sites, cycled so that neighbouring sites differ."""
SYNC = "#006d2c"


# -- plan versions ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    """One lane at one step: which plan version it holds and what happened."""

    version: int
    new: bool
    node: str | None = None
    origin: str = ""
    """``delivered``, ``recovery``, ``changed`` or ``none`` for a new version; else ``""``."""
    n_star: int | None = None
    plan_start: int | None = None
    source: int | None = None
    """The planner version this cell's plan came from (``None`` after a recovery)."""
    disturbed: bool = False
    violation: bool = False
    note: str = ""


@dataclass(frozen=True)
class PlanVersions:
    """The version table of a run: ``lanes[name][k]`` for the planner and every agent."""

    agents: tuple[str, ...]
    steps: tuple[int, ...]
    planner: tuple[Cell, ...]
    lanes: dict[str, tuple[Cell, ...]]
    deliveries: tuple[tuple[int, str], ...]
    """``(step, agent)``: the planner's plan of ``step`` delivered to ``agent``."""
    violation_step: int | None = None
    violation_agent: str | None = None
    violation_text: str = ""
    title: str = ""
    aborts: tuple[tuple[int, str], ...] = field(default=())


def _plan_key(plan: Any) -> str:
    return repr(plan)


def plan_versions(trace: dict[str, Any]) -> PlanVersions:
    """Work out the plan versions of a trace or run record (see :func:`render_plan_versions`).

    Raises
    ------
    RenderError
        The data has no ``steps`` or lacks the fields of a step record.
    """
    steps = trace.get("steps")
    if not isinstance(steps, list) or not steps:
        raise RenderError("not a trace or run record: no steps")
    try:
        agents = tuple(trace.get("agents") or steps[0]["realized"].keys())
        violation = trace.get("violation") or {}
        v_step = violation.get("step")
        v_agent = violation.get("agent")
        planner: list[Cell] = []
        lanes: dict[str, list[Cell]] = {a: [] for a in agents}
        deliveries: list[tuple[int, str]] = []
        p_version = -1
        p_key: str | None = None
        last_eigen: dict[str, str | None] = {a: None for a in agents}
        versions = dict.fromkeys(agents, -1)
        sources: dict[str, int | None] = dict.fromkeys(agents)
        for rec in steps:
            k = int(rec["step"])
            info = rec.get("planner") or {}
            plan = rec.get("plan")
            key = _plan_key(plan)
            called = bool(info.get("called"))
            found = bool(info.get("plan_found"))
            new = plan is not None and (key != p_key or (called and found))
            if new:
                p_version += 1
            note = "no plan" if called and not found else ""
            start = plan.get("start") if isinstance(plan, dict) else None
            planner.append(
                Cell(
                    max(p_version, 0),
                    new,
                    origin="planned" if new else "",
                    plan_start=start,
                    violation=v_step == k and v_agent is None,
                    note=note,
                )
            )
            p_key = key
            delivered = set(info.get("delivered") or ())
            recoveries = {r["agent"]: r for r in rec.get("recoveries") or ()}
            disturbed = {d["agent"] for d in rec.get("disturbances") or ()}
            for a in agents:
                eigen = (rec.get("eigen") or {}).get(a)
                e_key = _plan_key(eigen)
                origin = ""
                if a in delivered and plan is not None:
                    origin = "delivered"
                    deliveries.append((k, a))
                elif a in recoveries:
                    origin = "recovery"
                elif e_key != last_eigen[a]:
                    origin = "changed" if eigen is not None else "none"
                if origin:
                    versions[a] += 1
                    sources[a] = p_version if origin == "delivered" else None
                last_eigen[a] = e_key
                realized = (rec.get("realized") or {}).get(a) or {}
                r = recoveries.get(a)
                lanes[a].append(
                    Cell(
                        max(versions[a], 0),
                        bool(origin),
                        node=realized.get("node"),
                        origin=origin,
                        n_star=None if r is None else r.get("n_star"),
                        plan_start=start if origin == "delivered" else None,
                        source=sources[a],
                        disturbed=a in disturbed,
                        violation=v_step == k and v_agent == a,
                    )
                )
    except (KeyError, TypeError, AttributeError, ValueError) as exc:
        raise RenderError(f"not a trace or run record: bad step record ({exc})") from None
    scenario = trace.get("scenario") or {}
    name = scenario.get("name") or trace.get("mission") or ""
    prop = trace.get("property") or {}
    title = str(name)
    if prop:
        subject = f" {prop['agent']}" if prop.get("agent") else ""
        title += f" · property {prop.get('name')}{subject}"
    outcome = trace.get("outcome") or {}
    aborts = tuple((int(a["step"]), str(a["agent"])) for a in outcome.get("aborts") or ())
    return PlanVersions(
        agents=agents,
        steps=tuple(int(r["step"]) for r in steps),
        planner=tuple(planner),
        lanes={a: tuple(c) for a, c in lanes.items()},
        deliveries=tuple(deliveries),
        violation_step=None if v_step is None else int(v_step),
        violation_agent=v_agent,
        violation_text=str(violation.get("what") or ""),
        title=title,
        aborts=aborts,
    )


def _tau(start: int | None) -> str:
    return "τ" if start is None else f"τ<SUP>{_e(start)}</SUP>"


def plan_versions_dot(trace: dict[str, Any]) -> str:
    """The DOT source of :func:`render_plan_versions`."""
    pv = plan_versions(trace)
    lines = [
        "digraph plan_versions {",
        '  graph [rankdir=LR, newrank=true, nodesep=0.12, ranksep=0.22, fontname="Helvetica",'
        " fontsize=12, labelloc=t, labeljust=l, splines=true, bgcolor=white];",
        '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=9,'
        ' height=0.32, width=0.55, margin="0.04,0.02", color="#888888", penwidth=1];',
        '  edge [arrowsize=0.6, color="#bbbbbb"];',
    ]
    title = f"<B>plan versions</B> · {_e(pv.title)}" if pv.title else "<B>plan versions</B>"
    if pv.violation_step is not None:
        what = pv.violation_text or f"{pv.violation_agent or 'the property'} fails"
        title += (
            f'<BR ALIGN="LEFT"/><FONT COLOR="{VIOLATION}">violation at step '
            f"{_e(pv.violation_step)}: {_e(what)}</FONT>"
        )
    if pv.aborts:
        listed = ", ".join(f"{a} at step {k}" for k, a in pv.aborts)
        title += f'<BR ALIGN="LEFT"/><FONT COLOR="{VIOLATION}">aborted: {_e(listed)}</FONT>'
    title += (
        '<BR ALIGN="LEFT"/><FONT POINT-SIZE="9">planner row: the plan τ<SUP>k</SUP> it holds'
        " (planned at step k); agent rows: the eigen plan version v0, v1, ... and the node"
        ' stood at, coloured like the plan it came from</FONT><BR ALIGN="LEFT"/>'
        '<FONT POINT-SIZE="9">bold: a new version; blue arrow: a sync delivery; orange, white:'
        " a recovery (n*); dashed: disturbed; red: the violation</FONT>"
        '<BR ALIGN="LEFT"/>'
    )
    lines.append(f"  label=<{title}>;")
    rows = ["planner", *pv.agents]
    ids = {"planner": "P", **{a: f"A{i}" for i, a in enumerate(pv.agents)}}
    # the lane names: the first column
    lines.append('  node [shape=plaintext, style="", fontsize=10];')
    lines.append(f"  step_h {_attrs(label='step')};")
    for row in rows:
        lines.append(f"  {ids[row]}_h {_attrs(label=row)};")
    lines.append('  node [shape=box, style="rounded,filled", fontsize=9];')
    for j, k in enumerate(pv.steps):
        bad = k == pv.violation_step
        lines.append(
            f"  step_{j} "
            + _attrs(
                label=f"{k} ✗" if bad else str(k),
                shape="plaintext",
                style="",
                fontcolor=VIOLATION if bad else "#444444",
                fontsize=10,
            )
            + ";"
        )
        cell = pv.planner[j]
        if cell.note:
            label = f"<{_e(cell.note)}>"
        elif cell.new:
            label = f"<<B>{_tau(cell.plan_start)}</B>>"
        else:
            label = f'<<FONT COLOR="#777777">{_tau(cell.plan_start)}</FONT>>'
        lines.append(
            f"  P_{j} "
            + _attrs(
                label=label,
                fillcolor=PASTELS[cell.version % len(PASTELS)] if not cell.note else "#eeeeee",
                penwidth=2 if cell.new else 1,
                color=VIOLATION if cell.violation else ("#333333" if cell.new else "#999999"),
                tooltip=f"planner, step {k}",
            )
            + ";"
        )
        for a in pv.agents:
            c = pv.lanes[a][j]
            node = _e(c.node if c.node is not None else "?")
            if c.new:
                head = f"<B>v{c.version}</B>"
                if c.n_star is not None:
                    head += f' <FONT COLOR="{RECOVERY}">n*={_e(c.n_star)}</FONT>'
                label = f"<{head}<BR/>{node}>"
            else:
                label = f'<<FONT COLOR="#555555">{node}</FONT>>'
            style = "rounded,filled,dashed" if c.disturbed and not c.violation else None
            colour = "#333333" if c.new else "#999999"
            if c.origin == "recovery":
                colour = RECOVERY
            if c.violation:
                colour = VIOLATION
            if (k, a) in pv.aborts:
                colour = VIOLATION
            fill = "#ffffff" if c.source is None else PASTELS[c.source % len(PASTELS)]
            lines.append(
                f"  {ids[a]}_{j} "
                + _attrs(
                    label=label,
                    style=style,
                    fillcolor="#ffd6d6" if c.violation else fill,
                    color=colour,
                    penwidth=3 if c.violation else (2 if c.new else 1),
                    tooltip=f"{a}, step {k}: eigen plan v{c.version}",
                )
                + ";"
            )
    # columns: one rank per step, the rows kept in order by invisible edges
    columns = [("h", "step_h")] + [(str(j), f"step_{j}") for j in range(len(pv.steps))]
    for suffix, top in columns:
        members = [top] + [f"{ids[r]}_{suffix}" for r in rows]
        lines.append("  { rank=same; " + "; ".join(members) + "; }")
        lines.append("  " + " -> ".join(members) + " [style=invis];")
    # rows: each lane left to right
    for row in ["step", *(ids[r] for r in rows)]:
        chain = [f"{row}_h"] + [f"{row}_{j}" for j in range(len(pv.steps))]
        lines.append("  " + " -> ".join(chain) + " [weight=50, style=invis];")
    for row in rows:
        cells = pv.planner if row == "planner" else pv.lanes[row]
        for j in range(1, len(cells)):
            same = not cells[j].new
            lines.append(
                f"  {ids[row]}_{j - 1} -> {ids[row]}_{j} "
                + _attrs(
                    arrowhead="none",
                    penwidth=2.5 if same else 0.8,
                    color="#aaaaaa" if same else "#dddddd",
                    constraint="false",
                )
                + ";"
            )
    index = {k: j for j, k in enumerate(pv.steps)}
    for k, a in pv.deliveries:
        j = index[k]
        lines.append(
            f"  P_{j} -> {ids[a]}_{j} "
            + _attrs(color=DELIVERY, penwidth=1.2, constraint="false", tooltip=f"sync of {a}")
            + ";"
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def render_plan_versions(trace: dict[str, Any], out_path: str) -> list[str]:
    """Draw the plan versions of a trace (or a ``simulate --out`` run record) over time.

    One row per agent and one for the planner, steps left to right. A planner cell shows the
    plan the planner held (τ^k: planned at step k); an agent cell shows the agent's eigen
    plan version (a new version starts when a plan is delivered to it, a recovery changes it,
    or the recorded eigen plan changes otherwise) and the node it stood at. Sync deliveries
    are arrows from the planner's plan to the agent's new version; recoveries are marked
    with n*; the violation step and cell are red.

    Parameters
    ----------
    trace
        A ``syncguard-trace/1`` document or a run record (same ``steps``).
    out_path
        ``.svg``, ``.png`` or ``.dot``.

    Returns
    -------
    list[str]
        The files written.

    Raises
    ------
    RenderError
        Unknown suffix, missing directory, not a trace.
    GraphvizNotFound
        ``dot`` is missing; the ``.dot`` source was written next to ``out_path``.
    """
    _check_target(out_path)
    return write_graph(plan_versions_dot(trace), out_path, engine="dot")


# -- the map of a scenario ------------------------------------------------------------------

LARGE_MAP = 60
"""Above this many nodes a map gets small unlabelled nodes (labels only where they matter)."""


def _sync_locations(mission: Mission) -> dict[str, list[str]]:
    """Node → the agents for which it is an ``at:`` sync location."""
    where: dict[str, list[str]] = {}
    for agent, rule in mission.sync.items():
        for clause in rule:
            if isinstance(clause, AtRegion):
                for node in clause.nodes:
                    where.setdefault(node, [])
                    if agent not in where[node]:
                        where[node].append(agent)
    return where


def _sync_regions(mission: Mission) -> list[tuple[str, list[str]]]:
    regions: dict[str, list[str]] = {}
    for agent, rule in mission.sync.items():
        for clause in rule:
            if isinstance(clause, AtRegion):
                regions.setdefault(clause.region, []).append(agent)
    return list(regions.items())


def _middle(nodes: Iterable[str], order: dict[str, int]) -> str:
    ordered = sorted(nodes, key=order.__getitem__)
    return ordered[(len(ordered) - 1) // 2]


def _kinds(kinds: frozenset[str] | None) -> str:
    return "any" if kinds is None else ", ".join(sorted(kinds))


def scenario_dot(mission: Mission) -> tuple[str, str]:
    """The DOT source of :func:`render_scenario` and the engine to lay it out with."""
    graph = mission.graph
    order = {v: i for i, v in enumerate(graph.nodes)}
    large = len(graph.nodes) > LARGE_MAP
    placed = bool(graph.nodes) and all(v in graph.coords for v in graph.nodes)
    region_names = list(graph.regions)
    colours = {r: REGION_COLOURS[i % len(REGION_COLOURS)] for i, r in enumerate(region_names)}
    sync_at = _sync_locations(mission)
    starts: dict[str, list[str]] = {}
    for agent in mission.agents:
        starts.setdefault(agent.start, []).append(agent.name)
    site_of: dict[str, list[str]] = {}
    site_label: dict[str, list[str]] = {}
    site_colour: dict[str, str] = {}
    for i, site in enumerate(mission.all_sites):
        site_colour[site.id] = SITE_COLOURS[i % len(SITE_COLOURS)]
        for node in site.nodes:
            site_of.setdefault(node, []).append(site.id)
        added = mission.site_added_at(site.id)
        text = f"{site.id} [{_kinds(site.kinds)}]" + (f" from step {added}" if added else "")
        site_label.setdefault(_middle(site.nodes, order), []).append(text)

    engine = "neato" if placed else "dot"
    layout = "splines=false" if placed else "rankdir=LR"
    lines = [
        "graph scenario {",
        '  graph [fontname="Helvetica", fontsize=12, labelloc=t, labeljust=l,'
        f" outputorder=edgesfirst, bgcolor=white, pad=0.3, {layout}];",
        f'  node [fontname="Helvetica", fontsize={7 if large else 9}, shape=circle, style=filled,'
        f' fixedsize=true, width={0.16 if large else 0.42}, fillcolor="#f4f4f4",'
        ' color="#666666", penwidth=0.8];',
        f'  edge [color="#b0b0b0", penwidth={0.6 if large else 1.0}];',
    ]
    n_edges = len(graph.edges)
    lines.append(
        f"  label=<<B>{_e(mission.name)}</B> · {len(graph.nodes)} nodes, {n_edges} edges, "
        f"{len(mission.agents)} agents, horizon {mission.horizon}>;"
    )
    scale = 1.0
    xs: list[float] = []
    ys: list[float] = []
    if placed:
        xs = [graph.coords[v][0] for v in graph.nodes]
        ys = [graph.coords[v][1] for v in graph.nodes]
        span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
        step = _min_gap(graph)
        # inches per coordinate unit: neighbours about 0.45 in apart (0.9 on small maps),
        # and the whole map at most ~12 in wide
        scale = min((0.42 if large else 0.9) / step, 12.0 / span)
    for v in graph.nodes:
        members = [r for r in region_names if v in graph.regions[r]]
        attrs: dict[str, str | float | int | None] = {}
        if members:
            fills = [colours[r] for r in members]
            attrs["fillcolor"] = ":".join(fills)
            if len(fills) > 1:
                attrs["style"] = "wedged"
        plain = not members and v not in starts and v not in sync_at and v not in site_of
        if large and plain:
            attrs["width"] = 0.09
            attrs["color"] = "#999999"
        tips = [v]
        if members:
            tips.append("regions: " + ", ".join(members))
        xlabel: list[str] = []
        if v in starts:
            xlabel.append("start " + ", ".join(starts[v]))
            tips.append("start of " + ", ".join(starts[v]))
        if v in sync_at:
            attrs["shape"] = "square"
            if attrs.get("style") == "wedged":
                attrs["style"] = "striped"  # wedges are for ellipses only
            attrs["peripheries"] = 2
            attrs["color"] = SYNC
            tips.append("sync location of " + ", ".join(sync_at[v]))
        if v in site_of:
            attrs["color"] = site_colour[site_of[v][0]]
            attrs["penwidth"] = 2.2 if large else 2.5
            tips.append("task site " + ", ".join(site_of[v]))
            xlabel.extend(site_label.get(v, []))
        if v in starts:
            attrs["fontcolor"] = "black"
        if large:
            attrs["label"] = ""
        else:
            attrs["label"] = v
        if xlabel:
            attrs["xlabel"] = "\n".join(xlabel)
        attrs["tooltip"] = "; ".join(tips)
        if placed:
            x, y = graph.coords[v]
            attrs["pos"] = f"{(x - min(xs)) * scale:.3f},{(y - min(ys)) * scale:.3f}!"
        lines.append(f"  {_q(v)} {_attrs(**attrs)};")
    for a, b in graph.edges:
        lines.append(f"  {_q(a)} -- {_q(b)};")
    legend = _legend(mission, region_names, colours, starts)
    if placed:
        x = (max(xs) - min(xs)) * scale + 1.9
        y = (max(ys) - min(ys)) * scale
        lines.append(
            f'  legend [shape=plaintext, style="", fixedsize=false, pos="{x:.3f},{y:.3f}!",'
        )
    else:
        lines.append('  legend [shape=plaintext, style="", fixedsize=false,')
    lines.append(f"    label=<{legend}>];")
    lines.append("}")
    return "\n".join(lines) + "\n", engine


def _min_gap(graph: Any) -> float:
    """The shortest edge length (in coordinate units), or 1 without edges."""
    best = None
    for a, b in graph.edges:
        (x1, y1), (x2, y2) = graph.coords[a], graph.coords[b]
        d = float(((x1 - x2) ** 2 + (y1 - y2) ** 2) ** 0.5)
        if d > 0 and (best is None or d < best):
            best = d
    return best if best is not None else 1.0


def _legend(
    mission: Mission,
    region_names: list[str],
    colours: dict[str, str],
    starts: dict[str, list[str]],
) -> str:
    rows = ['<TR><TD COLSPAN="2" ALIGN="LEFT"><B>legend</B></TD></TR>']
    for r in region_names:
        rows.append(
            f'<TR><TD BGCOLOR="{colours[r]}" WIDTH="14"> </TD>'
            f'<TD ALIGN="LEFT">region {_e(r)} ({len(mission.graph.regions[r])} nodes)</TD></TR>'
        )
    for region, agents in _sync_regions(mission):
        rows.append(
            f'<TR><TD><FONT COLOR="{SYNC}">◘</FONT></TD><TD ALIGN="LEFT">sync location (square): '
            f"{_e(region)} (for {_e(', '.join(agents))})</TD></TR>"
        )
    pairs = [
        f"{agent} with {', '.join(c.agent for c in rule if not isinstance(c, AtRegion))}"
        for agent, rule in mission.sync.items()
        if any(not isinstance(c, AtRegion) for c in rule)
    ]
    if pairs:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">in sync when together: {_e("; ".join(pairs))}'
            "</TD></TR>"
        )
    linked = [a for a in mission.agent_names if mission.always_in_sync(a)]
    if linked:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">always in sync: {_e(", ".join(linked))}</TD></TR>'
        )
    if mission.all_sites:
        rows.append(
            f'<TR><TD><FONT COLOR="{SITE}">○</FONT></TD>'
            f'<TD ALIGN="LEFT">task site (coloured outline), labelled id [kinds]</TD></TR>'
        )
    for node, agents in starts.items():
        names = ", ".join(f"{a} ({mission.agent(a).kind})" for a in agents)
        rows.append(f'<TR><TD>▶</TD><TD ALIGN="LEFT">{_e(names)} start at {_e(node)}</TD></TR>')
    return '<TABLE BORDER="0" CELLBORDER="0" CELLSPACING="2">' + "".join(rows) + "</TABLE>"


def render_scenario(mission: Mission, out_path: str) -> list[str]:
    """Draw the abstraction of ``mission``: nodes at their coordinates (graphviz ``neato``
    with pinned positions; ``dot`` when the scenario has none), edges, regions (a colour per
    region, with a legend), agents' start nodes, sync locations (double ring) and task
    sites (red outline, labelled with id and kinds). Maps above :data:`LARGE_MAP` nodes get
    small unlabelled nodes; only starts and sites are labelled.

    Parameters
    ----------
    mission
        The scenario's mission.
    out_path
        ``.svg``, ``.png`` or ``.dot``.

    Returns
    -------
    list[str]
        The files written.

    Raises
    ------
    RenderError
        Unknown suffix or missing directory.
    GraphvizNotFound
        The layout program is missing; the ``.dot`` source was written next to ``out_path``.
    """
    _check_target(out_path)
    source, engine = scenario_dot(mission)
    return write_graph(source, out_path, engine=engine)


__all__ = [
    "FORMATS",
    "INSTALL_HINT",
    "GraphvizNotFound",
    "PlanVersions",
    "RenderError",
    "plan_versions",
    "plan_versions_dot",
    "render_or_exit",
    "render_plan_versions",
    "render_scenario",
    "scenario_dot",
    "write_graph",
]
