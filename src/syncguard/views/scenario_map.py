"""The map of a scenario, drawn with graphviz (``syncguard render SCENARIO -o map.svg``).

:func:`render_scenario` draws the abstraction: nodes at their coordinates, edges, regions,
starts, sync locations and task sites; :func:`scenario_dot` is its DOT source and layout
engine; the file is written by :func:`syncguard.views.dot.write_graph`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from syncguard.model import Mission
from syncguard.model.sync import AtRegion, InRange, Relay, WithAgent
from syncguard.views.dot import attr_list, check_target, html_text, quote, write_graph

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

SITE = "#a50f15"
SITE_COLOURS = ("#a50f15", "#54278f", "#08519c", "#8c510a")
"""Outline colours of task sites, cycled so that neighbouring sites differ."""
SYNC = "#006d2c"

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


@dataclass(frozen=True)
class _Marks:
    """What the map marks on its nodes, by node."""

    regions: dict[str, frozenset[str]]
    """Region → its nodes, in the scenario's order."""
    colours: dict[str, str]
    """Region → its fill colour."""
    sync_at: dict[str, list[str]]
    starts: dict[str, list[str]]
    """Node → the agents starting there."""
    site_of: dict[str, list[str]]
    """Node → the task sites it belongs to."""
    site_label: dict[str, list[str]]
    """Node → the labels of the sites written next to it (one node per site)."""
    site_colour: dict[str, str]

    @classmethod
    def of(cls, mission: Mission) -> _Marks:
        graph = mission.graph
        order = {v: i for i, v in enumerate(graph.nodes)}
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
            together = f"; {site.count} together" if site.count > 1 else ""
            text = f"{site.id} [{_kinds(site.kinds)}{together}]" + (
                f" from step {added}" if added else ""
            )
            site_label.setdefault(_middle(site.nodes, order), []).append(text)
        return cls(
            regions=dict(graph.regions),
            colours={
                r: REGION_COLOURS[i % len(REGION_COLOURS)] for i, r in enumerate(graph.regions)
            },
            sync_at=_sync_locations(mission),
            starts=starts,
            site_of=site_of,
            site_label=site_label,
            site_colour=site_colour,
        )


@dataclass(frozen=True)
class _Placement:
    """Pinned positions (inches) for ``neato``: coordinates shifted to 0 and scaled."""

    coords: Mapping[str, tuple[float, float]]
    scale: float
    min_x: float
    min_y: float
    max_x: float
    max_y: float

    @classmethod
    def of(cls, graph: Any, large: bool) -> _Placement:
        xs = [graph.coords[v][0] for v in graph.nodes]
        ys = [graph.coords[v][1] for v in graph.nodes]
        span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
        step = _min_gap(graph)
        # inches per coordinate unit: neighbours about 0.45 in apart (0.9 on small maps),
        # and the whole map at most ~12 in wide
        scale = min((0.42 if large else 0.9) / step, 12.0 / span)
        return cls(graph.coords, scale, min(xs), min(ys), max(xs), max(ys))

    def pos(self, v: str) -> str:
        x, y = self.coords[v]
        return f"{(x - self.min_x) * self.scale:.3f},{(y - self.min_y) * self.scale:.3f}!"

    def legend_pos(self) -> str:
        """Right of the map, level with its top."""
        x = (self.max_x - self.min_x) * self.scale + 1.9
        y = (self.max_y - self.min_y) * self.scale
        return f"{x:.3f},{y:.3f}!"


def scenario_dot(mission: Mission) -> tuple[str, str]:
    """The DOT source of :func:`render_scenario` and the engine to lay it out with."""
    graph = mission.graph
    large = len(graph.nodes) > LARGE_MAP
    placed = bool(graph.nodes) and all(v in graph.coords for v in graph.nodes)
    marks = _Marks.of(mission)
    place = _Placement.of(graph, large) if placed else None
    lines = _header(mission, large, placed)
    for v in graph.nodes:
        lines.append(f"  {quote(v)} {attr_list(**_node_attrs(v, marks, large, place))};")
    for a, b in graph.edges:
        lines.append(f"  {quote(a)} -- {quote(b)};")
    for agent, rule in mission.sync.items():  # range links: dashed, between the two starts
        for c in rule:
            if not isinstance(c, InRange):
                continue
            here, there = mission.agent(agent).start, mission.agent(c.agent).start
            if here != there:
                tip = f"range link: {agent} {c.describe()}"
                attrs = attr_list(style="dashed", color=SYNC, penwidth=1.2, tooltip=tip)
                lines.append(f"  {quote(here)} -- {quote(there)} {attrs};")
    legend = _legend(mission, list(marks.regions), marks.colours, marks.starts)
    if place is not None:
        pos = place.legend_pos()
        lines.append(f'  legend [shape=plaintext, style="", fixedsize=false, pos="{pos}",')
    else:
        lines.append('  legend [shape=plaintext, style="", fixedsize=false,')
    lines.append(f"    label=<{legend}>];")
    lines.append("}")
    return "\n".join(lines) + "\n", "neato" if placed else "dot"


def _header(mission: Mission, large: bool, placed: bool) -> list[str]:
    """The graph's defaults (smaller nodes on a large map) and its title."""
    graph = mission.graph
    layout = "splines=false" if placed else "rankdir=LR"
    return [
        "graph scenario {",
        '  graph [fontname="Helvetica", fontsize=12, labelloc=t, labeljust=l,'
        f" outputorder=edgesfirst, bgcolor=white, pad=0.3, {layout}];",
        f'  node [fontname="Helvetica", fontsize={7 if large else 9}, shape=circle, style=filled,'
        f' fixedsize=true, width={0.16 if large else 0.42}, fillcolor="#f4f4f4",'
        ' color="#666666", penwidth=0.8];',
        f'  edge [color="#b0b0b0", penwidth={0.6 if large else 1.0}];',
        f"  label=<<B>{html_text(mission.name)}</B> · {len(graph.nodes)} nodes, "
        f"{len(graph.edges)} edges, {len(mission.agents)} agents, horizon {mission.horizon}>;",
    ]


def _node_attrs(
    v: str, m: _Marks, large: bool, place: _Placement | None
) -> dict[str, str | float | int | None]:
    """The attributes of node ``v``: region fill, sync square, site outline, labels, tooltip
    and pinned position (in this order in the DOT source)."""
    members = [r for r, nodes in m.regions.items() if v in nodes]
    attrs: dict[str, str | float | int | None] = {}
    if members:
        fills = [m.colours[r] for r in members]
        attrs["fillcolor"] = ":".join(fills)
        if len(fills) > 1:
            attrs["style"] = "wedged"
    plain = not members and v not in m.starts and v not in m.sync_at and v not in m.site_of
    if large and plain:
        attrs["width"] = 0.09
        attrs["color"] = "#999999"
    if v in m.sync_at:
        attrs["shape"] = "square"
        if attrs.get("style") == "wedged":
            attrs["style"] = "striped"  # wedges are for ellipses only
        attrs["peripheries"] = 2
        attrs["color"] = SYNC
    if v in m.site_of:
        attrs["color"] = m.site_colour[m.site_of[v][0]]
        attrs["penwidth"] = 2.2 if large else 2.5
    if v in m.starts:
        attrs["fontcolor"] = "black"
    attrs["label"] = "" if large else v
    xlabel = _xlabel(v, m)
    if xlabel:
        attrs["xlabel"] = "\n".join(xlabel)
    attrs["tooltip"] = "; ".join(_tips(v, members, m))
    if place is not None:
        attrs["pos"] = place.pos(v)
    return attrs


def _xlabel(v: str, m: _Marks) -> list[str]:
    """The lines written next to node ``v``: agents starting there, site labels."""
    lines = []
    if v in m.starts:
        lines.append("start " + ", ".join(m.starts[v]))
    if v in m.site_of:
        lines.extend(m.site_label.get(v, []))
    return lines


def _tips(v: str, members: list[str], m: _Marks) -> list[str]:
    """The parts of node ``v``'s tooltip."""
    tips = [v]
    if members:
        tips.append("regions: " + ", ".join(members))
    if v in m.starts:
        tips.append("start of " + ", ".join(m.starts[v]))
    if v in m.sync_at:
        tips.append("sync location of " + ", ".join(m.sync_at[v]))
    if v in m.site_of:
        tips.append("task site " + ", ".join(m.site_of[v]))
    return tips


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
            f'<TD ALIGN="LEFT">region {html_text(r)} ({len(mission.graph.regions[r])} nodes)'
            "</TD></TR>"
        )
    for region, agents in _sync_regions(mission):
        rows.append(
            f'<TR><TD><FONT COLOR="{SYNC}">◘</FONT></TD><TD ALIGN="LEFT">sync location (square): '
            f"{html_text(region)} (for {html_text(', '.join(agents))})</TD></TR>"
        )
    pairs = [
        f"{agent} with {', '.join(c.agent for c in rule if isinstance(c, WithAgent))}"
        for agent, rule in mission.sync.items()
        if any(isinstance(c, WithAgent) for c in rule)
    ]
    if pairs:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">in sync when together: {html_text("; ".join(pairs))}'
            "</TD></TR>"
        )
    links = [
        f"{agent} {c.describe()}"
        for agent, rule in mission.sync.items()
        for c in rule
        if isinstance(c, InRange)
    ]
    if links:
        rows.append(
            f'<TR><TD><FONT COLOR="{SYNC}">- - -</FONT></TD><TD ALIGN="LEFT">range link (dashed): '
            f"{html_text('; '.join(links))}</TD></TR>"
        )
    relays = [
        f"{agent} {c.describe()}"
        for agent, rule in mission.sync.items()
        for c in rule
        if isinstance(c, Relay)
    ]
    if relays:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">in sync through relays: '
            f"{html_text('; '.join(relays))}</TD></TR>"
        )
    linked = [a for a in mission.agent_names if mission.always_in_sync(a)]
    if linked:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">always in sync: {html_text(", ".join(linked))}'
            "</TD></TR>"
        )
    if mission.all_sites:
        rows.append(
            f'<TR><TD><FONT COLOR="{SITE}">○</FONT></TD>'
            f'<TD ALIGN="LEFT">task site (coloured outline), labelled id [kinds]</TD></TR>'
        )
    for node, agents in starts.items():
        names = ", ".join(f"{a} ({mission.agent(a).kind})" for a in agents)
        rows.append(
            f'<TR><TD>▶</TD><TD ALIGN="LEFT">{html_text(names)} start at {html_text(node)}'
            "</TD></TR>"
        )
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
    check_target(out_path)
    source, engine = scenario_dot(mission)
    return write_graph(source, out_path, engine=engine)


__all__ = ["LARGE_MAP", "render_scenario", "scenario_dot"]
