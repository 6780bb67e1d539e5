"use strict";
(function () {
  const D = JSON.parse(document.getElementById("trace-data").textContent);
  const SVGNS = "http://www.w3.org/2000/svg";
  const steps = D.steps, agents = D.agents, M = D.map;
  const last = steps.length - 1;
  const PALETTE = ["#1565c0", "#d81b60", "#00897b", "#6d4c41", "#5e35b1", "#f4511e",
    "#3949ab", "#7cb342", "#8d6e63", "#00acc1", "#c0ca33", "#546e7a"];
  const COLOR = {}; agents.forEach((a, i) => { COLOR[a] = PALETTE[i % PALETTE.length]; });
  const PATH = {
    realized: { color: "#111827", dash: "", width: 0.10, label: "realized path" },
    eigen: { color: "#1e88e5", dash: "0.34 0.16", width: 0.075, label: "eigen plan" },
    belief: { color: "#fb8c00", dash: "0.06 0.14", width: 0.09, label: "planner's belief" },
    plan: { color: "#8e24aa", dash: "0.4 0.12 0.08 0.12", width: 0.065, label: "planner's plan" },
  };
  const OFFSET = { realized: [0, 0], eigen: [0.11, -0.11], belief: [-0.11, 0.11], plan: [0.11, 0.11] };
  const SITE = { open: "#ef6c00", confirmed: "#2e7d32", inactive: "#aab2bf" };
  const REGION_COLORS = ["#80cbc4", "#ce93d8", "#90caf9", "#ffcc80", "#a5d6a7", "#f48fb1"];
  let cur = 0, selected = null, timer = null;

  // -- helpers ------------------------------------------------------------------------------
  function el(tag, attrs, parent) {
    const e = document.createElementNS(SVGNS, tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  }
  function h(tag, attrs, text, parent) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined && text !== null) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function title(e, text) { el("title", {}, e).textContent = text; return e; }
  function stateText(s) {
    if (!s) return "-";
    return s.energy === null || s.energy === undefined ? String(s.node) : s.node + "/e" + s.energy;
  }
  function same(a, b) {
    if (!a || !b) return a === b;
    return a.node === b.node && (a.energy ?? null) === (b.energy ?? null);
  }
  function planState(plan, k) {
    if (!plan) return null;
    const j = k - plan.start;
    return j >= 0 && j < plan.states.length ? plan.states[j] : null;
  }
  function agentPlan(joint, a) {
    if (!joint || !joint.agents[a]) return null;
    return { start: joint.start, states: joint.agents[a] };
  }
  function held(i) { return steps[i > 0 ? i - 1 : 0]; }
  function syncEvent(i, a) {
    return steps[i].synced.includes(a) && (i === 0 || !steps[i - 1].synced.includes(a));
  }
  function planChanged(i, a) {
    if (!steps[i].planner.delivered.includes(a)) return false;
    if (i === 0) return !!steps[0].eigen[a];
    const k = steps[i].step, nw = steps[i].eigen[a], old = steps[i - 1].eigen[a];
    if (!nw || !old) return nw !== old;
    for (let t = k; t < k + nw.states.length; t++) {
      if (!same(planState(nw, t), planState(old, t))) return true;
    }
    return false;
  }
  function lostSince(i, a) {
    for (let j = i; j >= 0; j--) {
      const l = steps[j].lost.find((x) => x.agent === a);
      if (l) return { step: steps[j].step, reason: l.reason };
      if (j < i && steps[j].synced.includes(a)) return null;
    }
    return null;
  }
  function events(i, a) {
    const r = steps[i], out = [];
    r.disturbances.filter((d) => d.agent === a).forEach((d) =>
      out.push("disturbed " + stateText(d.intended) + " → " + stateText(d.actual)));
    r.recoveries.filter((x) => x.agent === a).forEach((x) =>
      out.push("recovers, n* = " + x.n_star + ": " + x.path.map(stateText).join(" ")));
    if (r.unrecoverable.includes(a)) out.push("unrecoverable");
    r.lost.filter((x) => x.agent === a).forEach((x) => out.push("LOST: " + x.reason));
    if (syncEvent(i, a) && i > 0) out.push("syncs");
    r.satisfied.filter((s) => s.agent === a).forEach((s) => out.push("visits " + s.site));
    if (planChanged(i, a)) out.push("receives a new plan");
    const v = D.violation;
    if (v && v.step === r.step && v.agent === a) out.push("✗ VIOLATION");
    return out;
  }

  // -- header -------------------------------------------------------------------------------
  const kindWord = D.kind === "run" ? "run record" : "counterexample trace";
  document.getElementById("title").textContent =
    D.scenario.name + " — " + kindWord + " (" + D.source + ")";
  const vbar = document.getElementById("violation-bar");
  document.getElementById("violation-text").textContent = D.headline;
  const jump = document.getElementById("jump-to-violation");
  if (!D.violation) { vbar.classList.add("none"); jump.disabled = true; jump.title = "no violation"; }
  else jump.textContent = "Go to the violation (step " + D.violation.step + ")";
  (function meta() {
    const m = document.getElementById("meta"), parts = [];
    if (D.property) parts.push("property: " + D.property + "; verdict: " + D.verdict);
    if (D.planner) parts.push("planner " + D.planner.algorithm + ", " + D.planner.objective + ", seed " + D.seed);
    parts.push(agents.length + " agents, " + steps.length + " steps (horizon " + D.horizon + ")");
    const o = D.outcome;
    parts.push(o.task_time !== null && o.task_time !== undefined ? "task time " + o.task_time : "task not done");
    if (o.aborts && o.aborts.length) parts.push("aborts: " + o.aborts.map((a) => "step " + a.step + ": " + a.reason).join("; "));
    if (D.scenario.path) parts.push("scenario " + D.scenario.path);
    m.textContent = parts.join(" · ");
    const notes = (D.warnings || []).concat(M.note ? [M.note] : []);
    notes.forEach((w) => { h("div", { class: "warn" }, "⚠ " + w, m); });
  })();

  // -- map geometry -------------------------------------------------------------------------
  const names = Object.keys(M.nodes);
  let unit = 1;
  (function () {
    const ls = M.edges.map(([a, b]) => {
      const p = M.nodes[a], q = M.nodes[b];
      return p && q ? Math.hypot(p[0] - q[0], p[1] - q[1]) : 0;
    }).filter((x) => x > 0).sort((x, y) => x - y);
    if (ls.length) unit = ls[Math.floor(ls.length / 2)];
  })();
  const S = 40 / unit;
  const xs = names.map((n) => M.nodes[n][0]), ys = names.map((n) => M.nodes[n][1]);
  const minX = Math.min(...xs), maxX = Math.max(...xs), minY = Math.min(...ys), maxY = Math.max(...ys);
  const U = 40; // pixels per unit distance
  function P(n, off) {
    const p = M.nodes[n];
    if (!p) return null;
    const o = off || [0, 0];
    return [(p[0] - minX) * S + U + o[0] * U, (maxY - p[1]) * S + U + o[1] * U];
  }
  const W = (maxX - minX) * S + 2 * U, H = (maxY - minY) * S + 2 * U;
  const map = document.getElementById("map");
  map.setAttribute("viewBox", "0 0 " + W + " " + H);
  map.style.maxWidth = Math.max(W * 1.5, 420) + "px"; map.style.margin = "0 auto";
  const defs = el("defs", {}, map);
  function arrowHead(id, color) {
    const m = el("marker", { id: id, viewBox: "0 0 10 10", refX: 8, refY: 5, markerWidth: 3.2,
      markerHeight: 3.2, orient: "auto-start-reverse", markerUnits: "strokeWidth" }, defs);
    el("path", { d: "M0,0 L10,5 L0,10 z", fill: color }, m);
  }
  arrowHead("arrow-dist", "#c62828"); arrowHead("arrow-rec", "#2e7d32");
  Object.keys(PATH).forEach((k) => arrowHead("arrow-" + k, PATH[k].color));

  const gStatic = el("g", { id: "map-static" }, map);
  const gSites = el("g", { id: "map-sites" }, map);
  const gPaths = el("g", { id: "map-paths" }, map);
  const gEvents = el("g", { id: "map-events" }, map);
  const gAgents = el("g", { id: "map-agents" }, map);/*__LINKS_CODE__*/

  const regionNames = Object.keys(M.regions);
  const regionStyle = {};
  regionNames.forEach((r, i) => {
    const low = r.toLowerCase();
    if (low.includes("road")) regionStyle[r] = { kind: "road", color: "#c9ced6" };
    else if (low.includes("depot") || low.includes("base")) regionStyle[r] = { kind: "depot", color: "#ffb74d" };
    else regionStyle[r] = { kind: "area", color: REGION_COLORS[i % REGION_COLORS.length] };
  });
  (function drawStatic() {
    regionNames.forEach((r) => {
      const st = regionStyle[r], set = new Set(M.regions[r]);
      const g = el("g", { class: "region", "data-region": r }, gStatic);
      if (st.kind === "road") {
        M.edges.forEach(([a, b]) => {
          if (!set.has(a) || !set.has(b)) return;
          const p = P(a), q = P(b);
          el("line", { x1: p[0], y1: p[1], x2: q[0], y2: q[1], stroke: st.color,
            "stroke-width": 0.42 * U, "stroke-linecap": "round" }, g);
        });
        M.regions[r].forEach((n) => { const p = P(n); if (p) el("circle", { cx: p[0], cy: p[1], r: 0.21 * U, fill: st.color }, g); });
      } else if (st.kind === "area") {
        M.regions[r].forEach((n) => {
          const p = P(n); if (!p) return;
          el("circle", { cx: p[0], cy: p[1], r: 0.38 * U, fill: st.color, "fill-opacity": 0.28 }, g);
        });
      }
    });
    const gE = el("g", { class: "edges" }, gStatic);
    M.edges.forEach(([a, b]) => {
      const p = P(a), q = P(b);
      if (p && q) el("line", { x1: p[0], y1: p[1], x2: q[0], y2: q[1], stroke: "#b9c0cc", "stroke-width": 0.035 * U }, gE);
    });
    regionNames.forEach((r) => {
      const st = regionStyle[r];
      if (st.kind !== "depot") return;
      const g = el("g", { class: "region depot", "data-region": r }, gStatic);
      M.regions[r].forEach((n) => {
        const p = P(n); if (!p) return;
        title(el("rect", { x: p[0] - 0.34 * U, y: p[1] - 0.34 * U, width: 0.68 * U, height: 0.68 * U,
          rx: 0.1 * U, fill: "#fff3e0", stroke: st.color, "stroke-width": 0.06 * U }, g), r + ": " + n);
      });
    });
    const showLabels = names.length <= 60;
    const gN = el("g", { class: "nodes" }, gStatic);
    names.forEach((n) => {
      const p = P(n);
      const c = el("circle", { cx: p[0], cy: p[1], r: 0.09 * U, fill: "#8a94a6", "data-map-node": n }, gN);
      const regs = regionNames.filter((r) => M.regions[r].includes(n));
      title(c, n + (regs.length ? " (" + regs.join(", ") + ")" : ""));
      if (showLabels) {
        el("text", { x: p[0], y: p[1] + 0.5 * U, "text-anchor": "middle", "font-size": 0.26 * U,
          fill: "#6b7280" }, gN).textContent = n;
      }
    });
    if (!showLabels) { // axis ticks for coordinate grids
      const gA = el("g", { class: "axes", "font-size": 0.28 * U, fill: "#9aa3b2" }, gStatic);
      const xsU = [...new Set(xs)].sort((a, b) => a - b), ysU = [...new Set(ys)].sort((a, b) => a - b);
      if (xsU.length <= 40) xsU.forEach((x) => {
        el("text", { x: (x - minX) * S + U, y: H - 0.25 * U, "text-anchor": "middle" }, gA).textContent = x;
      });
      if (ysU.length <= 40) ysU.forEach((y) => {
        el("text", { x: 0.45 * U, y: (maxY - y) * S + U + 0.1 * U, "text-anchor": "middle" }, gA).textContent = y;
      });
    }
  })();

  // -- map, per step ------------------------------------------------------------------------
  function clear(g) { while (g.firstChild) g.removeChild(g.firstChild); }
  function polyline(g, nodes, kind, extra) {
    const st = PATH[kind], pts = [];
    let prev = null;
    nodes.forEach((n) => { if (n !== prev) { const p = P(n, OFFSET[kind]); if (p) pts.push(p); } prev = n; });
    if (pts.length === 0) return null;
    if (pts.length === 1) {
      return el("circle", Object.assign({ cx: pts[0][0], cy: pts[0][1], r: 0.09 * U, fill: st.color,
        "data-path": kind }, extra || {}), g);
    }
    const a = { points: pts.map((p) => p.join(",")).join(" "), fill: "none", stroke: st.color,
      "stroke-width": st.width * U, "stroke-linejoin": "round", "stroke-linecap": "round",
      "marker-end": "url(#arrow-" + kind + ")", "data-path": kind, opacity: 0.92 };
    if (st.dash) a["stroke-dasharray"] = st.dash.split(" ").map((x) => x * U).join(" ");
    return el("polyline", Object.assign(a, extra || {}), g);
  }
  function futureNodes(plan, k) {
    if (!plan) return [];
    const out = [];
    plan.states.forEach((s, j) => { if (plan.start + j >= k) out.push(s.node); });
    return out;
  }
  function arrow(g, a, b, color, marker, width) {
    const p = P(a), q = P(b);
    if (!p || !q) return null;
    return el("line", { x1: p[0], y1: p[1], x2: q[0], y2: q[1], stroke: color, "stroke-width": width * U,
      "marker-end": "url(#" + marker + ")" }, g);
  }
  function drawSites(i) {
    clear(gSites);
    const r = steps[i], open = new Set(r.working_set), conf = new Set(r.confirmed);
    M.sites.forEach((s) => {
      const status = conf.has(s.id) ? "confirmed" : open.has(s.id) ? "open" : "inactive";
      const g = el("g", { class: "site", "data-site": s.id, "data-status": status }, gSites);
      const pts = s.nodes.map((n) => P(n)).filter((p) => p);
      pts.forEach((p) => {
        const c = el("circle", { cx: p[0], cy: p[1], r: 0.27 * U, fill: status === "confirmed" ? SITE.confirmed : "none",
          "fill-opacity": 0.16, stroke: SITE[status], "stroke-width": (status === "open" ? 0.07 : 0.045) * U }, g);
        if (status === "inactive") c.setAttribute("stroke-dasharray", 0.08 * U + " " + 0.08 * U);
        title(c, "site " + s.id + ": " + status + (s.kinds ? " (by " + s.kinds.join(", ") + ")" : "") + (s.count ? " (" + s.count + " agents together)" : ""));
      });
      if (pts.length) {
        const cx = pts.reduce((a, p) => a + p[0], 0) / pts.length;
        const top = Math.min(...pts.map((p) => p[1]));
        const t = el("text", { x: cx, y: top - 0.36 * U, "text-anchor": "middle", "font-size": 0.3 * U,
          "font-weight": 600, fill: SITE[status], stroke: "#fff", "stroke-width": 0.1 * U,
          "paint-order": "stroke" }, g);
        t.textContent = s.id + (status === "confirmed" ? " ✓" : "");
      }
    });
  }
  function drawPaths(i) {
    clear(gPaths); clear(gEvents);
    const a = selected, r = steps[i], k = r.step;
    if (a) {
      const realized = steps.slice(0, i + 1).map((x) => x.realized[a].node);
      polyline(gPaths, futureNodes(agentPlan(r.plan, a), k), "plan");
      polyline(gPaths, futureNodes(r.beliefs[a], k), "belief");
      polyline(gPaths, futureNodes(r.eigen[a], k), "eigen");
      polyline(gPaths, realized, "realized", { "marker-end": "" });
      for (let j = 0; j <= i; j++) { // sync events of the selected agent
        if (!syncEvent(j, a)) continue;
        const p = P(steps[j].realized[a].node, [0, 0]);
        title(el("rect", { x: p[0] - 0.12 * U, y: p[1] - 0.12 * U, width: 0.24 * U, height: 0.24 * U,
          transform: "rotate(45 " + p[0] + " " + p[1] + ")", fill: "#43a047", stroke: "#fff",
          "stroke-width": 0.03 * U, class: "sync-mark" }, gEvents), a + " syncs at step " + steps[j].step);
      }
    }
    for (let j = 0; j <= i; j++) {
      const rj = steps[j];
      rj.recoveries.forEach((x) => {
        if (x.agent !== a && j !== i) return;
        const nodes = [rj.realized[x.agent].node].concat(x.path.map((s) => s.node));
        const pts = []; let prev = null;
        nodes.forEach((n) => { if (n !== prev) { const p = P(n, [-0.05, -0.05]); if (p) pts.push(p); } prev = n; });
        const g = el("g", { class: "recovery", "data-agent-recovery": x.agent, "data-step": rj.step }, gEvents);
        if (pts.length > 1) {
          el("polyline", { points: pts.map((p) => p.join(",")).join(" "), fill: "none", stroke: "#2e7d32",
            "stroke-width": 0.07 * U, "stroke-dasharray": 0.12 * U + " " + 0.06 * U, "marker-end": "url(#arrow-rec)" }, g);
        }
        const p0 = pts[0] || P(rj.realized[x.agent].node);
        const t = el("text", { x: p0[0] + 0.3 * U, y: p0[1] + 0.62 * U, "font-size": 0.3 * U, "font-weight": 700,
          fill: "#2e7d32", stroke: "#fff", "stroke-width": 0.1 * U, "paint-order": "stroke" }, g);
        t.textContent = "n*=" + x.n_star;
        title(g, x.agent + " recovers at step " + rj.step + " in n* = " + x.n_star + " steps");
      });
      rj.disturbances.forEach((d) => {
        const g = el("g", { class: "disturbance", "data-step": rj.step, opacity: j === i ? 1 : 0.55 }, gEvents);
        if (d.intended.node !== d.actual.node) arrow(g, d.intended.node, d.actual.node, "#c62828", "arrow-dist", 0.07);
        const p = P(d.intended.node);
        if (p) {
          el("circle", { cx: p[0], cy: p[1], r: 0.16 * U, fill: "none", stroke: "#c62828", "stroke-width": 0.05 * U,
            "stroke-dasharray": 0.06 * U + " " + 0.05 * U }, g);
          const t = el("text", { x: p[0] - 0.3 * U, y: p[1] - 0.3 * U, "font-size": 0.28 * U, "font-weight": 700,
            fill: "#c62828", stroke: "#fff", "stroke-width": 0.1 * U, "paint-order": "stroke", "text-anchor": "end" }, g);
          t.textContent = "⚡" + rj.step + (d.energy_loss ? " −" + d.energy_loss + "e" : "");
        }
        title(g, "step " + rj.step + ": " + d.agent + " disturbed, intended " + stateText(d.intended) +
          ", actual " + stateText(d.actual));
      });
    }
  }
  function drawAgents(i) {
    clear(gAgents);
    const r = steps[i], byNode = {};
    agents.forEach((a) => { const n = r.realized[a].node; (byNode[n] = byNode[n] || []).push(a); });
    const v = D.violation;
    Object.keys(byNode).forEach((n) => {
      const here = byNode[n], base = P(n);
      if (!base) return;
      here.forEach((a, j) => {
        let dx = 0, dy = 0;
        if (here.length > 1) {
          const ang = -Math.PI / 2 + (2 * Math.PI * j) / here.length, rad = 0.3 + 0.04 * here.length;
          dx = Math.cos(ang) * rad * U; dy = Math.sin(ang) * rad * U;
        }
        const x = base[0] + dx, y = base[1] + dy, R = 0.25 * U;
        const g = el("g", { class: "agent", "data-agent": a, "data-node": n,
          "data-sync": r.synced.includes(a) ? "1" : "0" }, gAgents);
        if (r.synced.includes(a)) el("circle", { cx: x, cy: y, r: R + 0.08 * U, fill: "none", stroke: "#00c853", "stroke-width": 0.1 * U, "stroke-dasharray": 0.1 * U + " " + 0.05 * U }, g);
        if (a === selected) el("circle", { cx: x, cy: y, r: R + 0.17 * U, fill: "none", stroke: "#111827", "stroke-width": 0.04 * U }, g);
        const kind = (M.kinds || {})[a];
        if (kind === "ugv") el("rect", { x: x - R, y: y - R, width: 2 * R, height: 2 * R, rx: 0.07 * U,
          fill: COLOR[a], stroke: "#fff", "stroke-width": 0.05 * U }, g);
        else el("circle", { cx: x, cy: y, r: R, fill: COLOR[a], stroke: "#fff", "stroke-width": 0.05 * U }, g);
        el("text", { x: x, y: y + 0.1 * U, "text-anchor": "middle", "font-size": (a.length > 2 ? 0.22 : 0.27) * U,
          "font-weight": 700, fill: "#fff" }, g).textContent = a;
        if (v && v.step === r.step && v.agent === a) {
          el("text", { x: x + R, y: y - R * 0.6, "font-size": 0.45 * U, "font-weight": 900, fill: "#c62828",
            stroke: "#fff", "stroke-width": 0.08 * U, "paint-order": "stroke" }, g).textContent = "✗";
        }
        if (lostSince(i, a)) el("path", { d: `M${x - R},${y - R}L${x + R},${y + R}M${x + R},${y - R}L${x - R},${y + R}`,
          stroke: "#000", "stroke-width": 0.06 * U }, g);
        title(g, a + (kind ? " (" + kind + ")" : "") + " at " + stateText(r.realized[a]) +
          (r.synced.includes(a) ? ", in sync" : ""));
        g.addEventListener("click", () => select(a));
      });
    });
  }

  // -- legend -------------------------------------------------------------------------------
  function legendItem(parent, svgInner, text) {
    const s = h("span", { class: "lg" }, null, parent);
    s.innerHTML = '<svg width="26" height="12" viewBox="0 0 26 12">' + svgInner + "</svg>";
    h("span", {}, text, s);
  }
  (function legend() {
    const L = document.getElementById("map-legend");
    Object.keys(PATH).forEach((k) => {
      const st = PATH[k], dash = st.dash ? ' stroke-dasharray="' + st.dash.split(" ").map((x) => x * 14).join(" ") + '"' : "";
      legendItem(L, '<line x1="1" y1="6" x2="25" y2="6" stroke="' + st.color + '" stroke-width="' + Math.max(2, st.width * 30) + '"' + dash + "/>", st.label);
    });
    legendItem(L, '<line x1="1" y1="6" x2="23" y2="6" stroke="#c62828" stroke-width="2.5"/><path d="M19,2 L26,6 L19,10z" fill="#c62828"/>', "disturbance (intended → actual)");
    legendItem(L, '<line x1="1" y1="6" x2="23" y2="6" stroke="#2e7d32" stroke-width="2.5" stroke-dasharray="4 2"/>', "recovery (n*)");
    legendItem(L, '<rect x="9" y="2" width="8" height="8" transform="rotate(45 13 6)" fill="#43a047"/>', "sync event");
    legendItem(L, '<circle cx="13" cy="6" r="5" fill="none" stroke="#00c853" stroke-width="2.5" stroke-dasharray="3 1.5"/>', "agent in sync");
    legendItem(L, '<circle cx="13" cy="6" r="5" fill="none" stroke="' + SITE.open + '" stroke-width="2"/>', "open site");
    legendItem(L, '<circle cx="13" cy="6" r="5" fill="' + SITE.confirmed + '" fill-opacity=".2" stroke="' + SITE.confirmed + '" stroke-width="2"/>', "confirmed site");/*__LINKS_LEGEND__*/
    regionNames.forEach((r) => {
      const st = regionStyle[r];
      if (st.kind === "road") legendItem(L, '<line x1="2" y1="6" x2="24" y2="6" stroke="' + st.color + '" stroke-width="8" stroke-linecap="round"/>', r);
      else if (st.kind === "depot") legendItem(L, '<rect x="7" y="0" width="12" height="12" rx="2" fill="#fff3e0" stroke="' + st.color + '" stroke-width="2"/>', r);
      else legendItem(L, '<circle cx="13" cy="6" r="6" fill="' + st.color + '" fill-opacity=".4"/>', r);
    });
  })();

  // -- timeline -----------------------------------------------------------------------------
  const lanes = document.getElementById("lanes");
  const LW = 56, CW = Math.max(16, Math.min(34, Math.floor(1100 / steps.length))), LH = 24, TOP = 20;
  const laneNames = agents.concat(["team"]);
  const LWID = LW + CW * steps.length + 8, LHGT = TOP + LH * laneNames.length + 4;
  lanes.setAttribute("viewBox", "0 0 " + LWID + " " + LHGT);
  lanes.style.maxWidth = LWID * 1.4 + "px";
  const gCursor = el("g", {}, null);
  (function drawLanes() {
    laneNames.forEach((a, li) => {
      const y = TOP + li * LH;
      el("rect", { x: 0, y: y, width: LWID, height: LH, fill: li % 2 ? "#fafbfc" : "#fff" }, lanes);
      const t = el("text", { x: 6, y: y + LH / 2 + 4, "font-weight": 600 }, lanes);
      t.textContent = a;
      if (a !== "team") el("circle", { cx: LW - 10, cy: y + LH / 2, r: 4, fill: COLOR[a] }, lanes);
    });
    steps.forEach((r, i) => {
      const x = LW + i * CW;
      if (steps.length <= 30 || r.step % 5 === 0) {
        el("text", { x: x + CW / 2, y: 13, "text-anchor": "middle", fill: "#6b7280" }, lanes).textContent = r.step;
      }
      el("line", { x1: x, y1: TOP, x2: x, y2: LHGT - 4, stroke: "#eef0f4" }, lanes);
      agents.forEach((a, li) => {
        const y = TOP + li * LH, cy = y + LH / 2, cx = x + CW / 2;
        const g = el("g", { class: "mark", "data-step": r.step, "data-agent": a }, lanes);
        const tips = [];
        if (r.synced.includes(a)) {
          el("rect", { x: x + 1, y: y + LH - 6, width: CW - 2, height: 4, rx: 1, fill: syncEvent(i, a) ? "#2e7d32" : "#a5d6a7" }, g);
          if (syncEvent(i, a)) tips.push("syncs");
        }
        if (planChanged(i, a)) { el("rect", { x: cx - 1, y: y + 2, width: 2, height: 5, fill: "#1e88e5" }, g); tips.push("new plan"); }
        r.disturbances.filter((d) => d.agent === a).forEach((d) => {
          el("path", { d: `M${cx},${cy - 6}L${cx + 6},${cy + 5}L${cx - 6},${cy + 5}z`, fill: "#c62828" }, g);
          tips.push("disturbed " + stateText(d.intended) + " → " + stateText(d.actual));
        });
        r.recoveries.filter((x2) => x2.agent === a).forEach((x2) => {
          el("path", { d: `M${cx},${cy - 6}L${cx + 6},${cy}L${cx},${cy + 6}L${cx - 6},${cy}z`, fill: "none", stroke: "#2e7d32", "stroke-width": 2 }, g);
          tips.push("recovers, n* = " + x2.n_star);
        });
        r.satisfied.filter((s) => s.agent === a).forEach((s) => {
          el("circle", { cx: cx, cy: cy, r: 4.5, fill: SITE.open, stroke: "#fff" }, g);
          tips.push("visits " + s.site);
        });
        if (r.lost.some((l) => l.agent === a) || r.unrecoverable.includes(a)) {
          el("path", { d: `M${cx - 5},${cy - 5}L${cx + 5},${cy + 5}M${cx + 5},${cy - 5}L${cx - 5},${cy + 5}`, stroke: "#000", "stroke-width": 2 }, g);
          tips.push(r.unrecoverable.includes(a) ? "unrecoverable" : "lost");
        }
        const v = D.violation;
        if (v && v.step === r.step && v.agent === a) {
          el("circle", { cx: cx, cy: cy, r: 8, fill: "#c62828" }, g);
          el("text", { x: cx, y: cy + 4, "text-anchor": "middle", fill: "#fff", "font-weight": 900 }, g).textContent = "✗";
          tips.push("VIOLATION: " + v.what);
        }
        if (tips.length) title(g, "step " + r.step + ", " + a + ": " + tips.join("; "));
      });
      const ty = TOP + agents.length * LH, tcy = ty + LH / 2, tcx = x + CW / 2;
      const g = el("g", { class: "mark", "data-step": r.step, "data-agent": "team" }, lanes), tips = [];
      const before = i > 0 ? new Set(steps[i - 1].confirmed) : new Set();
      const nw = r.confirmed.filter((s) => !before.has(s));
      if (nw.length) { el("circle", { cx: tcx, cy: tcy, r: 4.5, fill: SITE.confirmed }, g); tips.push("confirmed " + nw.join(", ")); }
      if (r.planner.called && !r.planner.plan_found) {
        el("text", { x: tcx, y: tcy + 4, "text-anchor": "middle", fill: "#c62828", "font-weight": 900 }, g).textContent = "!";
        tips.push("no plan: " + r.planner.explanation);
      }
      const v = D.violation;
      if (v && v.step === r.step && !v.agent) {
        el("circle", { cx: tcx, cy: tcy, r: 8, fill: "#c62828" }, g);
        tips.push("VIOLATION: " + v.what);
      }
      if (tips.length) title(g, "step " + r.step + ": " + tips.join("; "));
    });
    lanes.appendChild(gCursor);
    steps.forEach((r, i) => { // click targets, one per step
      el("rect", { class: "col", x: LW + i * CW, y: 0, width: CW, height: LHGT, fill: "transparent", "data-step": r.step }, lanes)
        .addEventListener("click", () => go(i));
    });
    const LL = document.getElementById("lanes-legend");
    legendItem(LL, '<rect x="1" y="4" width="24" height="4" fill="#a5d6a7"/><rect x="1" y="4" width="8" height="4" fill="#2e7d32"/>', "in sync (dark: sync event)");
    legendItem(LL, '<path d="M13,1 L19,11 L7,11z" fill="#c62828"/>', "disturbance");
    legendItem(LL, '<path d="M13,0 L19,6 L13,12 L7,6z" fill="none" stroke="#2e7d32" stroke-width="2"/>', "recovery");
    legendItem(LL, '<circle cx="13" cy="6" r="4.5" fill="' + SITE.open + '"/>', "site visit");
    legendItem(LL, '<circle cx="13" cy="6" r="4.5" fill="' + SITE.confirmed + '"/>', "site confirmed");
    legendItem(LL, '<rect x="12" y="0" width="2" height="6" fill="#1e88e5"/>', "new plan received");
    legendItem(LL, '<path d="M8,1L18,11M18,1L8,11" stroke="#000" stroke-width="2"/>', "lost / unrecoverable");
    legendItem(LL, '<circle cx="13" cy="6" r="6" fill="#c62828"/>', "violation");
    legendItem(LL, "", "click a step to go there");
  })();
  function drawCursor(i) {
    clear(gCursor);
    el("rect", { x: LW + i * CW, y: TOP - 2, width: CW, height: LH * laneNames.length + 4, fill: "#3b5bdb",
      "fill-opacity": 0.08, stroke: "#3b5bdb", "stroke-width": 1.5, rx: 2, id: "lanes-cursor", "data-step": steps[i].step }, gCursor);
  }

  // -- table --------------------------------------------------------------------------------
  const tbody = document.querySelector("#state-table tbody");
  function cell(tr, a, field, text, cls) {
    const td = h("td", { "data-agent": a, "data-field": field }, text, tr);
    if (cls) td.className = cls;
    return td;
  }
  function drawTable(i) {
    clear(tbody);
    const r = steps[i], k = r.step, hd = held(i);
    document.getElementById("table-step").textContent = k;
    agents.forEach((a) => {
      const tr = h("tr", { "data-agent": a }, null, tbody);
      if (a === selected) tr.className = "selected";
      tr.addEventListener("click", () => select(a));
      const td = h("td", {}, null, tr);
      h("span", { class: "swatch", style: "background:" + COLOR[a] }, null, td);
      h("b", {}, a, td);
      const real = r.realized[a];
      cell(tr, a, "realized", stateText(real));
      const e = planState(hd.eigen[a], k), b = planState(hd.beliefs[a], k), p = planState(agentPlan(hd.plan, a), k);
      cell(tr, a, "eigen", stateText(e), e && !same(e, real) ? "off" : "");
      cell(tr, a, "belief", stateText(b), b && !same(b, real) ? "off" : "");
      cell(tr, a, "plan", stateText(p), p && !same(p, real) ? "off" : "");
      const ins = r.synced.includes(a);
      cell(tr, a, "sync", ins ? "yes" : "no", ins ? "yes" : "");
      const lost = lostSince(i, a);
      cell(tr, a, "lost", lost ? "since " + lost.step + ": " + lost.reason : "no", lost ? "bad" : "");
      const ev = events(i, a);
      cell(tr, a, "events", ev.join("; "), ev.some((x) => x.startsWith("✗")) ? "bad" : "");
    });
    const team = document.getElementById("team");
    clear(team);
    const open = new Set(r.working_set), conf = new Set(r.confirmed);
    h("b", {}, "sites: ", team);
    const siteIds = M.sites.length ? M.sites.map((s) => s.id) : [...new Set(r.working_set.concat(r.confirmed))];
    siteIds.forEach((s) => {
      const st = conf.has(s) ? "confirmed" : open.has(s) ? "open" : "inactive";
      h("span", { class: "site " + st, "data-site": s, "data-status": st, title: st }, s + (st === "confirmed" ? " ✓" : ""), team);
    });
    const pl = r.planner;
    h("div", {}, "planner: " + (!pl.called ? "not called" : pl.plan_found ? "new plan" + (pl.delivered.length ? ", delivered to " + pl.delivered.join(", ") : "") : "no plan: " + pl.explanation), team);
  }

  // -- state --------------------------------------------------------------------------------
  const slider = document.getElementById("step-slider"), label = document.getElementById("step-label");
  slider.max = String(last);
  const sel = document.getElementById("agent-select");
  agents.forEach((a) => { const o = h("option", { value: a }, a + ((M.kinds || {})[a] ? " (" + M.kinds[a] + ")" : ""), sel); });
  function render() {
    const r = steps[cur];
    slider.value = String(cur);
    label.textContent = "step " + r.step + " of " + steps[last].step;
    label.setAttribute("data-step", r.step);
    document.body.setAttribute("data-step", r.step);
    const v = D.violation;
    label.style.color = v && v.step === r.step ? "#c62828" : "";
    drawSites(cur); drawPaths(cur); /*__LINKS_DRAW__*/drawAgents(cur); drawTable(cur); drawCursor(cur);
    try { history.replaceState(null, "", "#step=" + r.step + "&agent=" + encodeURIComponent(selected || "")); } catch (e) { /* file:// may refuse */ }
  }
  function go(i) { cur = Math.max(0, Math.min(last, i)); render(); }
  function select(a) { selected = a; sel.value = a; render(); }
  function stop() { if (timer) { clearInterval(timer); timer = null; } playBtn.textContent = "▶ Play"; }
  const playBtn = document.getElementById("play");
  function play() {
    if (timer) { stop(); return; }
    if (cur >= last) go(0);
    playBtn.textContent = "❚❚ Pause";
    timer = setInterval(() => { if (cur >= last) stop(); else go(cur + 1); }, 650);
  }
  playBtn.addEventListener("click", play);
  document.getElementById("prev").addEventListener("click", () => { stop(); go(cur - 1); });
  document.getElementById("next").addEventListener("click", () => { stop(); go(cur + 1); });
  slider.addEventListener("input", () => { stop(); go(parseInt(slider.value, 10)); });
  sel.addEventListener("change", () => select(sel.value));
  jump.addEventListener("click", () => {
    if (!D.violation) return;
    stop();
    const i = steps.findIndex((r) => r.step === D.violation.step);
    if (D.violation.agent) selected = D.violation.agent, sel.value = selected;
    go(i >= 0 ? i : last);
  });
  document.addEventListener("keydown", (ev) => {
    const t = ev.target;
    if (t === slider || (t && (t.tagName === "SELECT" || t.tagName === "INPUT"))) return;
    if (ev.key === "ArrowRight") { stop(); go(cur + 1); ev.preventDefault(); }
    else if (ev.key === "ArrowLeft") { stop(); go(cur - 1); ev.preventDefault(); }
    else if (ev.key === " " && t.tagName !== "BUTTON") { play(); ev.preventDefault(); }
    else if (ev.key === "Home") { stop(); go(0); }
    else if (ev.key === "End") { stop(); go(last); }
  });

  // -- start: the URL's #step=&agent=, else step 0 and the violation's agent ------------------
  selected = (D.violation && D.violation.agent) || agents[0] || null;
  const m = /step=(\d+)/.exec(location.hash), ma = /agent=([^&]*)/.exec(location.hash);
  if (ma && agents.includes(decodeURIComponent(ma[1]))) selected = decodeURIComponent(ma[1]);
  if (selected) sel.value = selected;
  if (m) { const i = steps.findIndex((r) => r.step === parseInt(m[1], 10)); if (i >= 0) cur = i; }
  window.syncguardViewer = { go: go, select: select, data: D, current: () => steps[cur].step };
  render();
})();
