"""The self-contained HTML trace viewer of ``syncguard trace render TRACE -o view.html``.

One HTML file with inline CSS, JS and SVG (no network access; it works from ``file://``) that
embeds the trace (or a ``simulate --out`` run record) together with the scenario's map: the
graph's nodes at their coordinates, its edges and regions, the sync locations and the task
sites. The page draws the map with every agent's position at the current step, a step slider
(play/pause, left/right arrows), the selected agent's realized path, eigen plan, the
planner's belief of it and the planner's plan, disturbances, recoveries with n*, a swim-lane
timeline, the violation with a button to its step, and a state table for the current step.
When the scenario has range links or relays, the data also holds each step's communication
links (:func:`step_links`) and the page draws them as thin lines between the agents; the
script's ``/*__LINKS_...__*/`` places are then filled from viewer_links.js (else emptied: the
page of a scenario without them is the same as before links, byte for byte).

:func:`view_data` gathers what the page shows and :func:`render_html` makes the page; the
command writes it with :func:`syncguard.views.files.write_atomic`.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping
from importlib import resources
from typing import Any

from syncguard.model import Mission
from syncguard.model.sync import AtRegion, InRange, Relay, WithAgent
from syncguard.verifier.trace import RunRecord, Trace
from syncguard.verifier.verdict import Violation

ASSETS = "views/viewer_assets"
_COORD_NAME = re.compile(r"^\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*$")


def _asset(name: str) -> str:
    return resources.files("syncguard").joinpath(f"{ASSETS}/{name}").read_text("utf-8")


def _visited_nodes(steps: list[dict[str, Any]]) -> list[str]:
    seen: dict[str, None] = {}

    def add(state: dict[str, Any] | None) -> None:
        if state is not None:
            seen.setdefault(str(state["node"]), None)

    for rec in steps:
        for s in rec["realized"].values():
            add(s)
        for d in rec["disturbances"]:
            add(d["intended"])
            add(d["actual"])
        for r in rec["recoveries"]:
            for s in r["path"]:
                add(s)
        for plans in (rec["eigen"], rec["beliefs"]):
            for p in plans.values():
                for s in (p or {}).get("states", []):
                    add(s)
        for states in ((rec.get("plan") or {}).get("agents") or {}).values():
            for s in states:
                add(s)
    return list(seen)


def _schematic(nodes: list[str], edges: list[tuple[str, str]]) -> dict[str, list[float]]:
    """Positions for nodes without coordinates: ``x,y`` names, else a circle."""
    parsed = {n: _COORD_NAME.match(n) for n in nodes}
    if nodes and all(parsed.values()):
        return {n: [float(m.group(1)), float(m.group(2))] for n, m in parsed.items() if m}
    radius = max(2.0, len(nodes) / (2 * math.pi))
    return {
        n: [
            round(radius * math.cos(2 * math.pi * i / len(nodes)), 4),
            round(radius * math.sin(2 * math.pi * i / len(nodes)), 4),
        ]
        for i, n in enumerate(nodes)
    }


def map_data(mission: Mission | None, steps: list[dict[str, Any]]) -> dict[str, Any]:
    """Nodes with positions, edges, regions, sync locations and task sites for the page."""
    if mission is None:
        nodes = _visited_nodes(steps)
        return {
            "layout": "schematic",
            "note": "no scenario: only the nodes the trace mentions, without edges",
            "nodes": _schematic(nodes, []),
            "edges": [],
            "regions": {},
            "sync": {},
            "sites": [],
            "kinds": {},
        }
    graph = mission.graph
    edges = [(str(a), str(b)) for a, b in graph.edges]
    coords = dict(graph.coords)
    if coords and all(n in coords for n in graph.nodes):
        pos = {n: [float(coords[n][0]), float(coords[n][1])] for n in graph.nodes}
        layout = "coords"
    else:
        pos = _schematic(list(graph.nodes), edges)
        layout = "schematic"
    sync: dict[str, dict[str, Any]] = {}
    for agent, rules in mission.sync.items():
        nodes_at: set[str] = set()
        regions: list[str] = []
        with_agents: list[str] = []
        ranges: list[dict[str, Any]] = []
        relays: list[dict[str, Any]] = []
        for rule in rules:
            if isinstance(rule, AtRegion):
                nodes_at |= set(rule.nodes)
                regions.append(rule.region)
            elif isinstance(rule, WithAgent):
                with_agents.append(rule.agent)
            elif isinstance(rule, InRange):
                ranges.append(
                    {
                        "of": rule.agent,
                        "metres": rule.metres,
                        "hops": rule.hops,
                        "text": rule.describe(),
                    }
                )
            elif isinstance(rule, Relay):
                relays.append(
                    {
                        "metres": rule.metres,
                        "hops": rule.hops,
                        "ground": rule.ground_name,
                        "max_relays": rule.max_relays,
                        "text": rule.describe(),
                    }
                )
        sync[agent] = {"nodes": sorted(nodes_at), "regions": regions, "with": with_agents}
        if ranges:  # range links (within / within_hops): only where the scenario has some
            sync[agent]["range"] = ranges
        if relays:  # relay clauses: likewise
            sync[agent]["relay"] = relays
    sites: list[dict[str, Any]] = [
        {
            "id": s.id,
            "nodes": sorted(s.nodes),
            "kinds": sorted(s.kinds) if s.kinds is not None else None,
        }
        for s in mission.all_sites
    ]
    for entry, s in zip(sites, mission.all_sites, strict=True):
        if s.count > 1:  # a collaborative site (the key only then: older data stays the same)
            entry["count"] = s.count
    return {
        "layout": layout,
        "note": None if layout == "coords" else "the scenario has no coordinates: layout drawn",
        "nodes": pos,
        "edges": edges,
        "regions": {name: sorted(nodes) for name, nodes in graph.regions.items()},
        "sync": sync,
        "sites": sites,
        "kinds": {a.name: a.kind for a in mission.agents},
    }


def step_links(mission: Mission, steps: list[dict[str, Any]]) -> list[list[dict[str, Any]]] | None:
    """Per step, the pairs of agents in range of each other on the step's realized nodes
    under a range link (the agent and its partner) or a relay (any two agents: the relay's
    communication graph) of the scenario: ``{"agents": [a, b], "by": [clause texts]}`` in
    agent order; ``None`` when the scenario has no range link or relay."""
    clauses = [
        (agent, clause)
        for agent in mission.agent_names
        for clause in mission.sync_rule(agent)
        if isinstance(clause, InRange | Relay)
    ]
    if not clauses:
        return None
    names = list(mission.agent_names)
    out: list[list[dict[str, Any]]] = []
    for record in steps:
        nodes = {a: record["realized"][a]["node"] for a in names}
        found: dict[tuple[int, int], list[str]] = {}
        for agent, clause in clauses:
            if isinstance(clause, InRange):
                pairs = [(agent, clause.agent)]
                text = f"{agent}: {clause.describe()}"
            else:
                pairs = [(a, b) for a, b in itertools.combinations(names, 2)]
                text = f"{agent}: {clause.describe()}"
            for a, b in pairs:
                if mission.in_range(clause, nodes[a], nodes[b]):
                    key = tuple(sorted((names.index(a), names.index(b))))
                    by = found.setdefault((key[0], key[1]), [])
                    if text not in by:
                        by.append(text)
        out.append(
            [{"agents": [names[i], names[j]], "by": by} for (i, j), by in sorted(found.items())]
        )
    return out


def _violation_text(violation: Violation) -> str:
    """``Violation at step 3, agent A1: ...``; the step or the agent left out when the trace
    has none (``null``)."""
    where = "" if violation.step is None else f" at step {violation.step}"
    if violation.agent:
        where += f", agent {violation.agent}"
    return f"Violation{where}: {violation.what}"


def view_data(
    source_data: Trace | RunRecord,
    mission: Mission | None,
    *,
    source: str,
    scenario_path: str | None,
    warnings: list[str] | None = None,
) -> dict[str, Any]:
    """Everything the page shows, as JSON-ready data, for a trace or a run record of
    :func:`~syncguard.verifier.trace.load_trace_or_run` (the page's script reads the step
    records as the file holds them: :meth:`~syncguard.verifier.trace.Trace.to_data`)."""
    trace = source_data if isinstance(source_data, Trace) else None
    data: Mapping[str, Any] = source_data.to_data()
    run = trace is None
    steps: list[dict[str, Any]] = data["steps"]
    agents: list[str] = list(data["agents"])
    out: dict[str, Any] = {
        "viewer": "syncguard-viewer/1",
        "kind": "run" if run else "trace",
        "source": source,
        "scenario": {
            "path": scenario_path,
            "name": data["mission"] if trace is None else trace.scenario.name,
        },
        "agents": agents,
        "horizon": data["horizon"],
        "steps": steps,
        "outcome": data["outcome"],
        "map": map_data(mission, steps),
        "warnings": list(warnings or []),
    }
    links = None if mission is None else step_links(mission, steps)
    if links is not None:  # only for range links and relays: other pages stay the same
        out["links"] = links
    if trace is None:
        out.update(
            violation=None,
            headline="No violation: a run record (from simulate --out), not a counterexample",
            property=None,
            verdict=None,
            disturbances=[],
            planner=None,
            seed=None,
        )
    else:
        out.update(
            violation=data["violation"],
            headline=_violation_text(trace.violation),
            property=trace.spec.label(),
            verdict=trace.status,
            disturbances=data["disturbances"],
            planner=data["planner"],
            seed=data["seed"],
        )
    return out


def script_json(data: Any) -> str:
    """JSON that is safe inside ``<script>``: no ``</script>``, ``<!--`` or line separators."""
    text = json.dumps(data, separators=(",", ":"), ensure_ascii=False)
    return (
        text.replace("<", "\\u003c")
        .replace(">", "\\u003e")
        .replace("&", "\\u0026")
        .replace("\u2028", "\\u2028")
        .replace("\u2029", "\\u2029")
    )


def _html_escape(text: str) -> str:
    return (
        text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")
    )


def _script(with_links: bool) -> str:
    """viewer.js with its ``/*__LINKS_...__*/`` places filled from viewer_links.js when the
    page draws communication links, else emptied (the page of before links, byte for byte)."""
    sections: dict[str, str] = {}
    if with_links:
        name = None
        for line in _asset("viewer_links.js").split("\n"):
            if line.startswith("// @@"):
                name = line[len("// @@") :].strip()
                sections[name] = ""
            elif name is not None:
                sections[name] += line + "\n"
        sections = {k: v[:-1] for k, v in sections.items()}  # the newline before the next
        sections["CODE"] = "\n" + sections["CODE"]
        sections["LEGEND"] = "\n" + sections["LEGEND"]
    script = _asset("viewer.js")
    for place in ("CODE", "DRAW", "LEGEND"):
        script = script.replace(f"/*__LINKS_{place}__*/", sections.get(place, ""))
    return script


def render_html(view: dict[str, Any]) -> str:
    """The page: the template with the CSS, the JS and the data inlined."""
    title = f"syncguard trace: {view['scenario']['name']} — {view['headline']}"
    page = _asset("viewer.html")
    parts = {
        "__TITLE__": _html_escape(title),
        "/*__CSS__*/": _asset("viewer.css"),
        "/*__JS__*/": _script("links" in view).replace("</", "<\\/"),
        "__DATA__": script_json(view),
    }
    # one pass over the template only: a value that holds a placeholder's text (a mission
    # named "__DATA__") is never filled in again
    pattern = re.compile("|".join(re.escape(key) for key in parts))
    return pattern.sub(lambda match: parts[match.group()], page)


__all__ = [
    "map_data",
    "render_html",
    "script_json",
    "step_links",
    "view_data",
]
