// Communication links of each step (D.links, only for scenarios with range links or relays):
// the sections below are put into viewer.js at its /*__LINKS_...__*/ places by render_html.
// @@CODE
  const LINK = { color: "#0288d1", width: 0.035 };
  const gLinks = el("g", { id: "map-links" }); map.insertBefore(gLinks, gAgents);
  function drawLinks(i) {
    clear(gLinks);
    (D.links[i] || []).forEach((x) => {
      const p = P(steps[i].realized[x.agents[0]].node), q = P(steps[i].realized[x.agents[1]].node);
      if (!p || !q) return;
      const line = el("line", { x1: p[0], y1: p[1], x2: q[0], y2: q[1], stroke: LINK.color,
        "stroke-width": LINK.width * U, "stroke-opacity": 0.8, class: "link",
        "data-agents": x.agents.join(" ") }, gLinks);
      title(line, x.agents[0] + " – " + x.agents[1] + " in range (" + x.by.join("; ") + ")");
    });
  }
// @@DRAW
drawLinks(cur); 
// @@LEGEND
    legendItem(L, '<line x1="1" y1="6" x2="25" y2="6" stroke="#0288d1" stroke-width="1.5"/>', "communication link (in range)");
