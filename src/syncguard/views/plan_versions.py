"""The plan versions of a run, drawn with graphviz (``syncguard trace render TRACE -o x.svg``).

:func:`render_plan_versions` draws, for a ``syncguard-trace/1`` trace (or a run record of
``simulate --out``), which plan every agent held at every step and the planner's plan versions,
with sync deliveries as edges. :func:`plan_versions` is the table drawn, :func:`plan_versions_dot`
its DOT source; the file is written by :func:`syncguard.views.dot.write_graph`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from syncguard.model import TraceError
from syncguard.verifier.trace import check_steps
from syncguard.views.dot import RenderError, attr_list, check_target, html_text, write_graph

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

DELIVERY = "#1f5fbf"
RECOVERY = "#e6550d"
VIOLATION = "#cb181d"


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
        The data has no ``steps``, or they are not step records of the trace schema.
    """
    steps = trace.get("steps")
    if not isinstance(steps, list) or not steps:
        raise RenderError("not a trace or run record: no steps")
    try:
        check_steps(steps)
    except TraceError as exc:
        first = exc.messages[0].removeprefix("steps: ")
        raise RenderError(f"not a trace or run record: bad step record ({first})") from None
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
    return "τ" if start is None else f"τ<SUP>{html_text(start)}</SUP>"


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
    title = f"<B>plan versions</B> · {html_text(pv.title)}" if pv.title else "<B>plan versions</B>"
    if pv.violation_step is not None:
        what = pv.violation_text or f"{pv.violation_agent or 'the property'} fails"
        title += (
            f'<BR ALIGN="LEFT"/><FONT COLOR="{VIOLATION}">violation at step '
            f"{html_text(pv.violation_step)}: {html_text(what)}</FONT>"
        )
    if pv.aborts:
        listed = ", ".join(f"{a} at step {k}" for k, a in pv.aborts)
        title += f'<BR ALIGN="LEFT"/><FONT COLOR="{VIOLATION}">aborted: {html_text(listed)}</FONT>'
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
    lines.append(f"  step_h {attr_list(label='step')};")
    for row in rows:
        lines.append(f"  {ids[row]}_h {attr_list(label=row)};")
    lines.append('  node [shape=box, style="rounded,filled", fontsize=9];')
    for j, k in enumerate(pv.steps):
        bad = k == pv.violation_step
        lines.append(
            f"  step_{j} "
            + attr_list(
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
            label = f"<{html_text(cell.note)}>"
        elif cell.new:
            label = f"<<B>{_tau(cell.plan_start)}</B>>"
        else:
            label = f'<<FONT COLOR="#777777">{_tau(cell.plan_start)}</FONT>>'
        lines.append(
            f"  P_{j} "
            + attr_list(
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
            node = html_text(c.node if c.node is not None else "?")
            if c.new:
                head = f"<B>v{c.version}</B>"
                if c.n_star is not None:
                    head += f' <FONT COLOR="{RECOVERY}">n*={html_text(c.n_star)}</FONT>'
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
                + attr_list(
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
                + attr_list(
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
            + attr_list(color=DELIVERY, penwidth=1.2, constraint="false", tooltip=f"sync of {a}")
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
    check_target(out_path)
    return write_graph(plan_versions_dot(trace), out_path, engine="dot")


__all__ = [
    "Cell",
    "PlanVersions",
    "plan_versions",
    "plan_versions_dot",
    "render_plan_versions",
]
