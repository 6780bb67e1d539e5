"""The plan versions of a run, drawn with graphviz (``syncguard trace render TRACE -o x.svg``).

:func:`render_plan_versions` draws, for a ``syncguard-trace/1`` trace (or a run record of
``simulate --out``), which plan every agent held at every step and the planner's plan versions,
with sync deliveries as edges. :func:`plan_versions` is the table drawn, :func:`plan_versions_dot`
its DOT source; the file is written by :func:`syncguard.views.dot.write_graph`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from syncguard.executor import StepRecord
from syncguard.model import AgentPlan, JointPlan
from syncguard.verifier.trace import RunRecord, Trace
from syncguard.views.dot import Html, attr_list, check_target, html_text, write_graph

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


def _plan_key(plan: object) -> str:
    return repr(plan)


def plan_versions(source: Trace | RunRecord) -> PlanVersions:
    """Work out the plan versions of a trace or run record (see :func:`render_plan_versions`)."""
    agents = source.agents
    violation = source.violation if isinstance(source, Trace) else None
    v_step = None if violation is None else violation.step
    v_agent = None if violation is None else violation.agent
    walk = _Walk(agents, v_step, v_agent)
    for rec in source.records:
        walk.add(_Step.of(agents, rec))
    return PlanVersions(
        agents=agents,
        steps=tuple(r.step for r in source.records),
        planner=tuple(walk.planner),
        lanes={a: tuple(c) for a, c in walk.lanes.items()},
        deliveries=tuple(walk.deliveries),
        violation_step=v_step,
        violation_agent=v_agent,
        violation_text="" if violation is None else violation.what,
        title=_title(source),
        aborts=tuple((a.step, str(a.agent)) for a in source.outcome.aborts),
    )


def _title(source: Trace | RunRecord) -> str:
    """The mission's name, and the property a counterexample trace is of."""
    if isinstance(source, RunRecord):
        return source.mission
    spec = source.spec
    subject = f" {spec.agent}" if spec.agent else ""
    return f"{source.scenario.name} · property {spec.name}{subject}"


@dataclass(frozen=True)
class _Step:
    """What :class:`_Walk` reads of one step record."""

    k: int
    plan: JointPlan | None
    start: int | None
    called: bool
    found: bool
    delivered: set[str]
    recoveries: dict[str, int]
    """``n*`` of each agent that recovers at this step."""
    disturbed: set[str]
    eigen: dict[str, AgentPlan | None]
    realized: dict[str, str]
    """Each agent's node."""

    @classmethod
    def of(cls, agents: tuple[str, ...], rec: StepRecord) -> _Step:
        plan = rec.plan
        return cls(
            k=rec.step,
            plan=plan,
            start=None if plan is None else plan.start,
            called=rec.planner_called,
            found=rec.plan_found,
            delivered=set(rec.delivered),
            recoveries={r.agent: r.n_star for r in rec.recoveries},
            disturbed={d.event.agent for d in rec.disturbances},
            eigen=dict(zip(agents, rec.eigen, strict=True)),
            realized={a: x.node for a, x in zip(agents, rec.realized, strict=True)},
        )


class _Walk:
    """Goes through the steps in order, numbering the planner's plan versions and each agent's
    eigen plan versions, and noting the deliveries."""

    def __init__(self, agents: tuple[str, ...], v_step: int | None, v_agent: str | None) -> None:
        self.agents = agents
        self.v_step = v_step
        self.v_agent = v_agent
        self.planner: list[Cell] = []
        self.lanes: dict[str, list[Cell]] = {a: [] for a in agents}
        self.deliveries: list[tuple[int, str]] = []
        self._p_version = -1
        self._p_key: str | None = None
        self._last_eigen: dict[str, str | None] = {a: None for a in agents}
        self._versions = dict.fromkeys(agents, -1)
        self._sources: dict[str, int | None] = dict.fromkeys(agents)

    def add(self, step: _Step) -> None:
        """The cells of ``step``: the planner's, then each agent's."""
        self.planner.append(self._planner_cell(step))
        for a in self.agents:
            self.lanes[a].append(self._agent_cell(step, a))

    def _planner_cell(self, step: _Step) -> Cell:
        # a new version: another plan, or the same plan found again by a call
        key = _plan_key(step.plan)
        new = step.plan is not None and (key != self._p_key or (step.called and step.found))
        if new:
            self._p_version += 1
        self._p_key = key
        return Cell(
            max(self._p_version, 0),
            new,
            origin="planned" if new else "",
            plan_start=step.start,
            violation=self.v_step == step.k and self.v_agent is None,
            note="no plan" if step.called and not step.found else "",
        )

    def _origin(self, step: _Step, a: str, eigen: AgentPlan | None) -> str:
        """Why ``a`` holds a new eigen plan version at ``step`` (``""``: it does not)."""
        if a in step.delivered and step.plan is not None:
            return "delivered"
        if a in step.recoveries:
            return "recovery"
        if _plan_key(eigen) != self._last_eigen[a]:
            return "changed" if eigen is not None else "none"
        return ""

    def _agent_cell(self, step: _Step, a: str) -> Cell:
        eigen = step.eigen.get(a)
        origin = self._origin(step, a, eigen)
        if origin == "delivered":
            self.deliveries.append((step.k, a))
        if origin:
            self._versions[a] += 1
            self._sources[a] = self._p_version if origin == "delivered" else None
        self._last_eigen[a] = _plan_key(eigen)
        return Cell(
            max(self._versions[a], 0),
            bool(origin),
            node=step.realized.get(a),
            origin=origin,
            n_star=step.recoveries.get(a),
            plan_start=step.start if origin == "delivered" else None,
            source=self._sources[a],
            disturbed=a in step.disturbed,
            violation=self.v_step == step.k and self.v_agent == a,
        )


# -- the DOT source ------------------------------------------------------------------------

GRAPH_HEADER = (
    "digraph plan_versions {",
    '  graph [rankdir=LR, newrank=true, nodesep=0.12, ranksep=0.22, fontname="Helvetica",'
    " fontsize=12, labelloc=t, labeljust=l, splines=true, bgcolor=white];",
    '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=9,'
    ' height=0.32, width=0.55, margin="0.04,0.02", color="#888888", penwidth=1];',
    '  edge [arrowsize=0.6, color="#bbbbbb"];',
)

KEY = (
    '<BR ALIGN="LEFT"/><FONT POINT-SIZE="9">planner row: the plan τ<SUP>k</SUP> it holds'
    " (planned at step k); agent rows: the eigen plan version v0, v1, ... and the node"
    ' stood at, coloured like the plan it came from</FONT><BR ALIGN="LEFT"/>'
    '<FONT POINT-SIZE="9">bold: a new version; blue arrow: a sync delivery; orange, white:'
    " a recovery (n*); dashed: disturbed; red: the violation</FONT>"
    '<BR ALIGN="LEFT"/>'
)
"""How to read the picture, under its title."""


def _tau(start: int | None) -> str:
    return "τ" if start is None else f"τ<SUP>{html_text(start)}</SUP>"


def plan_versions_dot(trace: Trace | RunRecord) -> str:
    """The DOT source of :func:`render_plan_versions`."""
    pv = plan_versions(trace)
    rows = ["planner", *pv.agents]
    ids = {"planner": "P", **{a: f"A{i}" for i, a in enumerate(pv.agents)}}
    lines = [*GRAPH_HEADER, f"  label=<{_title_label(pv)}>;", *_name_column(rows, ids)]
    for j, k in enumerate(pv.steps):
        lines.append(_step_node(pv, j, k))
        lines.append(_planner_node(pv.planner[j], j, k))
        lines.extend(_agent_node(pv, a, ids[a], j, k) for a in pv.agents)
    lines.extend(_layout_edges(len(pv.steps), rows, ids))
    lines.extend(_lane_edges(pv, rows, ids))
    lines.extend(_delivery_edges(pv, ids))
    lines.append("}")
    return "\n".join(lines) + "\n"


def _title_label(pv: PlanVersions) -> str:
    """The picture's title: what it shows, the violation and aborts in red, the key."""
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
    return title + KEY


def _name_column(rows: list[str], ids: dict[str, str]) -> list[str]:
    """The lane names: the first column."""
    return [
        '  node [shape=plaintext, style="", fontsize=10];',
        f"  step_h {attr_list(label='step')};",
        *(f"  {ids[row]}_h {attr_list(label=row)};" for row in rows),
        '  node [shape=box, style="rounded,filled", fontsize=9];',
    ]


def _step_node(pv: PlanVersions, j: int, k: int) -> str:
    """The step number atop column ``j``; ``✗`` and red at the violation."""
    bad = k == pv.violation_step
    attrs = attr_list(
        label=f"{k} ✗" if bad else str(k),
        shape="plaintext",
        style="",
        fontcolor=VIOLATION if bad else "#444444",
        fontsize=10,
    )
    return f"  step_{j} {attrs};"


def _planner_node(cell: Cell, j: int, k: int) -> str:
    """The planner's plan at step ``k``: τ^start, bold when new; ``no plan`` in grey."""
    if cell.note:
        label = Html(html_text(cell.note))
    elif cell.new:
        label = Html(f"<B>{_tau(cell.plan_start)}</B>")
    else:
        label = Html(f'<FONT COLOR="#777777">{_tau(cell.plan_start)}</FONT>')
    attrs = attr_list(
        label=label,
        fillcolor=PASTELS[cell.version % len(PASTELS)] if not cell.note else "#eeeeee",
        penwidth=2 if cell.new else 1,
        color=VIOLATION if cell.violation else ("#333333" if cell.new else "#999999"),
        tooltip=f"planner, step {k}",
    )
    return f"  P_{j} {attrs};"


def _agent_node(pv: PlanVersions, a: str, node_id: str, j: int, k: int) -> str:
    """Agent ``a`` at step ``k``: its eigen plan version (bold when new, with n* after a
    recovery) and node, filled like the planner's plan it came from."""
    c = pv.lanes[a][j]
    node = html_text(c.node if c.node is not None else "?")
    if c.new:
        head = f"<B>v{c.version}</B>"
        if c.n_star is not None:
            head += f' <FONT COLOR="{RECOVERY}">n*={html_text(c.n_star)}</FONT>'
        label = Html(f"{head}<BR/>{node}")
    else:
        label = Html(f'<FONT COLOR="#555555">{node}</FONT>')
    colour = "#333333" if c.new else "#999999"
    if c.origin == "recovery":
        colour = RECOVERY
    if c.violation or (k, a) in pv.aborts:
        colour = VIOLATION
    fill = "#ffffff" if c.source is None else PASTELS[c.source % len(PASTELS)]
    attrs = attr_list(
        label=label,
        style="rounded,filled,dashed" if c.disturbed and not c.violation else None,
        fillcolor="#ffd6d6" if c.violation else fill,
        color=colour,
        penwidth=3 if c.violation else (2 if c.new else 1),
        tooltip=f"{a}, step {k}: eigen plan v{c.version}",
    )
    return f"  {node_id}_{j} {attrs};"


def _layout_edges(n_steps: int, rows: list[str], ids: dict[str, str]) -> list[str]:
    """Invisible edges that keep the grid: one rank per column, the rows in order, and
    each lane left to right."""
    lines = []
    columns = [("h", "step_h")] + [(str(j), f"step_{j}") for j in range(n_steps)]
    for suffix, top in columns:
        members = [top] + [f"{ids[r]}_{suffix}" for r in rows]
        lines.append("  { rank=same; " + "; ".join(members) + "; }")
        lines.append("  " + " -> ".join(members) + " [style=invis];")
    for row in ["step", *(ids[r] for r in rows)]:
        chain = [f"{row}_h"] + [f"{row}_{j}" for j in range(n_steps)]
        lines.append("  " + " -> ".join(chain) + " [weight=50, style=invis];")
    return lines


def _lane_edges(pv: PlanVersions, rows: list[str], ids: dict[str, str]) -> list[str]:
    """The visible line along each lane: thick while a version lasts, thin where a new one
    starts."""
    lines = []
    for row in rows:
        cells = pv.planner if row == "planner" else pv.lanes[row]
        for j in range(1, len(cells)):
            same = not cells[j].new
            attrs = attr_list(
                arrowhead="none",
                penwidth=2.5 if same else 0.8,
                color="#aaaaaa" if same else "#dddddd",
                constraint="false",
            )
            lines.append(f"  {ids[row]}_{j - 1} -> {ids[row]}_{j} {attrs};")
    return lines


def _delivery_edges(pv: PlanVersions, ids: dict[str, str]) -> list[str]:
    """A blue arrow from the planner's plan to each agent it was delivered to."""
    index = {k: j for j, k in enumerate(pv.steps)}
    lines = []
    for k, a in pv.deliveries:
        j = index[k]
        attrs = attr_list(color=DELIVERY, penwidth=1.2, constraint="false", tooltip=f"sync of {a}")
        lines.append(f"  P_{j} -> {ids[a]}_{j} {attrs};")
    return lines


def render_plan_versions(trace: Trace | RunRecord, out_path: str) -> list[str]:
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
        A trace or a run record, as :func:`~syncguard.verifier.trace.load_trace_or_run`
        decodes them.
    out_path
        ``.svg``, ``.png`` or ``.dot``.

    Returns
    -------
    list[str]
        The files written.

    Raises
    ------
    RenderError
        Unknown suffix, missing directory.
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
