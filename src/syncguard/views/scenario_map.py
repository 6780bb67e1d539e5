"""The map of a scenario, drawn with graphviz (``syncguard render SCENARIO -o map.svg``).

:func:`render_scenario` draws the abstraction: nodes at their coordinates, edges, regions,
starts, sync locations and task sites; :func:`scenario_dot` is its DOT source and layout
engine; the file is written by :func:`syncguard.views.dot.write_graph`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from syncguard.model import Mission
from syncguard.model.sync import AtRegion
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
        f"  label=<<B>{html_text(mission.name)}</B> · {len(graph.nodes)} nodes, {n_edges} edges, "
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
        lines.append(f"  {quote(v)} {attr_list(**attrs)};")
    for a, b in graph.edges:
        lines.append(f"  {quote(a)} -- {quote(b)};")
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
            f'<TD ALIGN="LEFT">region {html_text(r)} ({len(mission.graph.regions[r])} nodes)'
            "</TD></TR>"
        )
    for region, agents in _sync_regions(mission):
        rows.append(
            f'<TR><TD><FONT COLOR="{SYNC}">◘</FONT></TD><TD ALIGN="LEFT">sync location (square): '
            f"{html_text(region)} (for {html_text(', '.join(agents))})</TD></TR>"
        )
    pairs = [
        f"{agent} with {', '.join(c.agent for c in rule if not isinstance(c, AtRegion))}"
        for agent, rule in mission.sync.items()
        if any(not isinstance(c, AtRegion) for c in rule)
    ]
    if pairs:
        rows.append(
            f'<TR><TD> </TD><TD ALIGN="LEFT">in sync when together: {html_text("; ".join(pairs))}'
            "</TD></TR>"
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
