"""The bounded unrolling of a planning problem as a Boolean/pseudo-Boolean formula.

This module produces *data* — SMT-LIB text plus the maps needed to read a model back — and
never calls a solver (as python-sat's encodings). The choices are measured (docs/design.md §9,
benchmarks/RESULTS.md):

- positions are one-hot Booleans ``p{i}_{t}_{v}`` with a pseudo-Boolean exactly-one per agent
  and step, declared only for nodes the agent can reach by step ``t`` (domain pruning: a frozen
  prefix pins the domain to one node);
- energy is order-encoded: ``e{i}_{t}_{j}`` means "energy at step t is at least j", so the
  transition rules of docs/design.md §2 (move cost, wait cost, recharge capped at C, no
  transition below 0) become short clauses and the whole formula stays propositional;
- the text is built as plain strings and parsed once by the back end: building terms through
  the Python API costs more than solving them.

Constraint groups that an explanation may name — a site, a frozen prefix, a sync requirement,
a makespan or energy bound — are guarded by assumption literals ``g{n}``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from syncguard.model import Agent, AtRegion, InRange, Relay, WithAgent, next_nodes
from syncguard.model.constraints import PlanningProblem

Lit = str
"""A literal in SMT-LIB syntax: ``name``, ``(not name)``, ``true`` or ``false``."""


def _neg(lit: Lit) -> Lit:
    if lit == "true":
        return "false"
    if lit == "false":
        return "true"
    if lit.startswith("(not "):
        return lit[5:-1]
    return f"(not {lit})"


@dataclass
class Group:
    """A named, removable constraint group: its guard literal and its label for people."""

    guard: str
    label: str


@dataclass
class Unrolling:
    """The formula for one :class:`PlanningProblem`.

    Attributes
    ----------
    text
        SMT-LIB declarations and assertions (the hard part and every guarded group).
    groups
        Guard name → group, for explaining an unsatisfiable core.
    domains
        ``domains[i][t - k]``: node indices agent ``i`` may occupy at step ``t``.
    """

    problem: PlanningProblem
    pin_frozen: bool = True
    site_chain: bool = False
    text: str = ""
    groups: dict[str, Group] = field(default_factory=dict)
    domains: list[list[tuple[int, ...]]] = field(default_factory=list)
    site_guards: list[str] = field(default_factory=list)
    sync_guards: list[str] = field(default_factory=list)
    frozen_guards: list[str] = field(default_factory=list)
    _lines: list[str] = field(default_factory=list, repr=False)
    _guards: int = 0
    site_steps: list[list[tuple[int, str]]] = field(default_factory=list, repr=False)
    """Per site, ``(step, literal)``: the literal implies an allowed agent is on it."""
    _spend_terms: list[tuple[int, Lit]] = field(default_factory=list, repr=False)

    # -- public ---------------------------------------------------------------------------
    def build(self) -> Unrolling:
        """Emit the whole formula (idempotent: call once)."""
        p = self.problem
        m = p.mission
        if not self.domains:
            self._domains()
        for i, agent in enumerate(m.agents):
            self._positions(i, agent)
            if agent.energy is not None:
                self._energy(i, agent)
        for i, agent in enumerate(m.agents):
            if agent.energy is not None and agent.energy.recharge is not None:
                self._charging(i, agent)
        self._sites()
        self._frozen()
        self._sync()
        self.text = "\n".join(self._lines)
        self._lines = []
        return self

    @property
    def first(self) -> int:
        return self.problem.step

    @property
    def horizon(self) -> int:
        return self.problem.mission.horizon

    def pos(self, i: int, t: int, v: int) -> str:
        return f"p{i}_{t}_{v}"

    def energy_bit(self, i: int, t: int, j: int) -> Lit:
        """``e_i(t) >= j`` as a literal (constants outside ``1..C``)."""
        energy = self.problem.mission.agents[i].energy
        assert energy is not None
        if j <= 0:
            return "true"
        if j > energy.capacity:
            return "false"
        return f"e{i}_{t}_{j}"

    def makespan_bound(self, bound: int) -> tuple[str, str]:
        """A guard and the assertions "every site is visited by step ``bound``"."""
        guard = self._new_guard(f"makespan {bound}")
        lines = [f"(declare-const {guard} Bool)"]
        for n, steps in enumerate(self.site_steps):
            if self.site_chain and self.first <= bound <= self.horizon:
                lines.append(_clause([_neg(guard), f"d{n}_{bound}"]))
            else:
                lits = [lit for t, lit in steps if t <= bound]
                lines.append(_clause([_neg(guard), *lits]))
        return guard, "\n".join(lines)

    def energy_bound(self, bound: int) -> tuple[str, str]:
        """A guard and the assertion "total energy spent is at most ``bound``"."""
        guard = self._new_guard(f"energy {bound}")
        lines = [f"(declare-const {guard} Bool)"]
        if self._spend_terms:
            coeffs = " ".join(str(c) for c, _ in self._spend_terms)
            lits = " ".join(lit for _, lit in self._spend_terms)
            lines.append(f"(assert (=> {guard} ((_ pble {bound} {coeffs}) {lits})))")
        return guard, "\n".join(lines)

    def move(self, i: int, t: int) -> Lit:
        """``mv{i}_{t}``: agent ``i`` changes node during ``t → t+1`` (declared on first use
        with :meth:`moves`)."""
        return f"mv{i}_{t}"

    def moves(self) -> str:
        """Declare the move literals ``mv{i}_{t}`` of every agent and step (call once)."""
        out: list[str] = []
        for i in range(len(self.problem.mission.agents)):
            for t in range(self.first, self.horizon):
                mv = self.move(i, t)
                out.append(f"(declare-const {mv} Bool)")
                nxt = set(self._dom(i, t + 1))
                for v in self._dom(i, t):
                    here = f"(not p{i}_{t}_{v})"
                    if v in nxt:
                        there = f"p{i}_{t + 1}_{v}"
                        out.append(_clause([here, there, mv]))
                        out.append(_clause([here, _neg(there), _neg(mv)]))
                    else:
                        out.append(_clause([here, mv]))
        return "\n".join(line for line in out if line)

    def fix(self, lits: list[Lit]) -> tuple[str, str]:
        """A guard and the assertions "every literal of ``lits`` holds"."""
        guard = self._new_guard("fixed prefix of the tie-break")
        lines = [f"(declare-const {guard} Bool)"]
        lines += [_clause([_neg(guard), lit]) for lit in lits]
        return guard, "\n".join(lines)

    def lex_smaller(self, entries: list[tuple[Lit, list[Lit]]]) -> tuple[str, str]:
        """A guard and the assertions "the model is lexicographically smaller than a reference".

        ``entries[j] = (same, better)``: ``same`` holds when position ``j`` equals the
        reference, ``better`` lists the literals of the values ranked before it. Under the
        guard some position ``j`` has a better value while every earlier one is the same."""
        guard = self._new_guard("lexicographic tie-break")
        n = guard[1:]
        lines = [f"(declare-const {guard} Bool)"]
        options: list[str] = []
        for j, (_, better) in enumerate(entries):
            if j > 0:
                # lq{j}: positions 0 .. j-1 all equal the reference
                q = f"lq{n}_{j}"
                lines.append(f"(declare-const {q} Bool)")
                lines.append(_clause([f"(not {q})", entries[j - 1][0]]))
                if j > 1:
                    lines.append(_clause([f"(not {q})", f"lq{n}_{j - 1}"]))
            if better:
                s = f"ls{n}_{j}"
                lines.append(f"(declare-const {s} Bool)")
                lines.append(_clause([f"(not {s})", *better]))
                if j > 0:
                    lines.append(_clause([f"(not {s})", f"lq{n}_{j}"]))
                options.append(s)
        lines.append(_clause([f"(not {guard})", *options]))
        return guard, "\n".join(lines)

    # -- domains --------------------------------------------------------------------------
    def _domains(self) -> None:
        p = self.problem
        m = p.mission
        g = m.graph
        frozen = {phi.agent: phi for phi in p.frozen} if self.pin_frozen else {}
        for i, agent in enumerate(m.agents):
            layers: list[tuple[int, ...]] = []
            current = {p.start[i].node}
            phi = frozen.get(agent.name)
            for t in range(p.step, m.horizon + 1):
                if phi is not None and phi.first <= t <= phi.last:
                    current = {phi.states[t - phi.first].node}
                layers.append(tuple(sorted(g.index(v) for v in current)))
                current = {u for v in current for u in next_nodes(agent, g, v)}
            self.domains.append(layers)

    def _dom(self, i: int, t: int) -> tuple[int, ...]:
        return self.domains[i][t - self.first]

    def makespan_lower_bound(self) -> int | None:
        """A lower bound on the makespan from the domains alone (no formula needed): every
        site must wait for the first step at which an allowed agent can stand on it.
        ``None`` if some site can never be visited."""
        if not self.domains:
            self._domains()
        p = self.problem
        m = p.mission
        g = m.graph
        bound = p.step
        for site in p.sites:
            nodes = {g.index(v) for v in site.nodes}
            first = next(
                (
                    t
                    for t in range(self.first, self.horizon + 1)
                    if sum(
                        1
                        for i, agent in enumerate(m.agents)
                        if (site.kinds is None or agent.kind in site.kinds)
                        and nodes.intersection(self._dom(i, t))
                    )
                    >= site.count
                ),
                None,
            )
            if first is None:
                return None
            bound = max(bound, first)
        return bound

    # -- positions ------------------------------------------------------------------------
    def _positions(self, i: int, agent: Agent) -> None:
        m = self.problem.mission
        g = m.graph
        out = self._lines
        names = g.nodes
        for t in range(self.first, self.horizon + 1):
            dom = self._dom(i, t)
            for v in dom:
                out.append(f"(declare-const p{i}_{t}_{v} Bool)")
            if len(dom) == 1:
                out.append(f"(assert p{i}_{t}_{dom[0]})")
            else:
                ones = " ".join("1" for _ in dom)
                vs = " ".join(f"p{i}_{t}_{v}" for v in dom)
                out.append(f"(assert ((_ pbeq 1 {ones}) {vs}))")
        start = g.index(self.problem.start[i].node)
        out.append(f"(assert p{i}_{self.first}_{start})")
        for t in range(self.first, self.horizon):
            nxt = set(self._dom(i, t + 1))
            for v in self._dom(i, t):
                succ = [g.index(u) for u in next_nodes(agent, g, names[v])]
                lits = [f"p{i}_{t + 1}_{u}" for u in succ if u in nxt]
                out.append(_clause([f"(not p{i}_{t}_{v})", *lits]))

    # -- energy ---------------------------------------------------------------------------
    def _energy(self, i: int, agent: Agent) -> None:
        """Order-encoded energy with the exact transition rules of docs/design.md §2."""
        energy = agent.energy
        assert energy is not None
        out = self._lines
        cap = energy.capacity
        mc, wc = energy.move_cost, energy.wait_cost
        rate = energy.recharge.rate if energy.recharge is not None else 0
        charges = energy.recharge is not None
        for t in range(self.first, self.horizon + 1):
            for j in range(1, cap + 1):
                out.append(f"(declare-const e{i}_{t}_{j} Bool)")
            for j in range(1, cap):
                out.append(_clause([f"(not e{i}_{t}_{j + 1})", f"e{i}_{t}_{j}"]))
        level = self.problem.start[i].energy
        assert level is not None
        for j in range(1, cap + 1):
            bit = f"e{i}_{self.first}_{j}"
            out.append(f"(assert {bit})" if j <= level else f"(assert (not {bit}))")
        for t in range(self.first, self.horizon):
            w = f"w{i}_{t}"
            c = f"c{i}_{t}"
            out.append(f"(declare-const {w} Bool)")
            if charges:
                out.append(f"(declare-const {c} Bool)")
                out.append(_clause([f"(not {c})", w]))
            # w ⇔ the agent stays put during t → t+1
            nxt = set(self._dom(i, t + 1))
            for v in self._dom(i, t):
                here = f"p{i}_{t}_{v}"
                if v in nxt:
                    there = f"p{i}_{t + 1}_{v}"
                    out.append(_clause([f"(not {here})", f"(not {there})", w]))
                    out.append(_clause([f"(not {here})", there, f"(not {w})"]))
                else:
                    out.append(_clause([f"(not {here})", f"(not {w})"]))
            plain = [w, f"(not {c})"] if charges else [w]  # conjunction: a wait that pays
            for j in range(1, cap + 1):
                after = f"e{i}_{t + 1}_{j}"
                _iff_under(out, [_neg(w)], after, self.energy_bit(i, t, j + mc))
                _iff_under(out, plain, after, self.energy_bit(i, t, j + wc))
                if charges:
                    _iff_under(out, [c], after, self.energy_bit(i, t, j - rate))
            # no transition below 0
            out.append(_clause([w, self.energy_bit(i, t, mc)]))
            out.append(_clause([*(_neg(x) for x in plain), self.energy_bit(i, t, wc)]))
            if mc:
                self._spend_terms.append((mc, f"(not {w})"))
            if wc:
                if charges:
                    pw = f"x{i}_{t}"
                    out.append(f"(declare-const {pw} Bool)")
                    out.append(_clause([f"(not {w})", c, pw]))
                    self._spend_terms.append((wc, pw))
                else:
                    self._spend_terms.append((wc, w))

    def _charging(self, i: int, agent: Agent) -> None:
        """``c{i}_{t}`` ⇔ a wait at a static recharge node or with a partner at both ends."""
        m = self.problem.mission
        g = m.graph
        energy = agent.energy
        assert energy is not None and energy.recharge is not None
        out = self._lines
        static = {g.index(v) for v in energy.recharge.at}
        partners = sorted({m.index(a) for a in energy.recharge.with_agents})
        for t in range(self.first, self.horizon):
            c, w = f"c{i}_{t}", f"w{i}_{t}"
            stay = set(self._dom(i, t)) & set(self._dom(i, t + 1))
            reasons: list[str] = []
            for v in sorted(stay & static):
                here = f"p{i}_{t}_{v}"
                out.append(_clause([f"(not {here})", f"(not {w})", c]))
                reasons.append(here)
            for j in partners:
                both = stay & set(self._dom(j, t)) & set(self._dom(j, t + 1))
                for v in sorted(both - static):
                    q = f"q{i}_{j}_{t}_{v}"
                    conj = [
                        f"p{i}_{t}_{v}",
                        f"p{i}_{t + 1}_{v}",
                        f"p{j}_{t}_{v}",
                        f"p{j}_{t + 1}_{v}",
                    ]
                    out.append(f"(declare-const {q} Bool)")
                    for lit in conj:
                        out.append(_clause([f"(not {q})", lit]))
                    out.append(_clause([q, *(_neg(lit) for lit in conj)]))
                    out.append(_clause([f"(not {q})", c]))
                    reasons.append(q)
            out.append(_clause([f"(not {c})", *reasons]))

    # -- sites, Φ, Ψ ----------------------------------------------------------------------
    def _sites(self) -> None:
        p = self.problem
        m = p.mission
        g = m.graph
        out = self._lines
        for n, site in enumerate(p.sites):
            nodes = {g.index(v) for v in site.nodes}
            steps: list[tuple[int, str]] = []
            for t in range(self.first, self.horizon + 1):
                if site.count > 1:
                    a = self._collaborative(n, site.count, nodes, t)
                    if a is not None:
                        steps.append((t, a))
                    continue
                lits = [
                    f"p{i}_{t}_{v}"
                    for i, agent in enumerate(m.agents)
                    if site.kinds is None or agent.kind in site.kinds
                    for v in self._dom(i, t)
                    if v in nodes
                ]
                if not lits:
                    continue
                a = f"a{n}_{t}"
                out.append(f"(declare-const {a} Bool)")
                out.append(_clause([f"(not {a})", *lits]))
                steps.append((t, a))
            self.site_steps.append(steps)
            guard = self._new_guard(f"site {site.id}")
            out.append(f"(declare-const {guard} Bool)")
            if self.site_chain:
                # d{n}_{t}: "visited by step t", a chain the solver can learn along
                visit = dict(steps)
                prev = "false"
                for t in range(self.first, self.horizon + 1):
                    d = f"d{n}_{t}"
                    out.append(f"(declare-const {d} Bool)")
                    out.append(_clause([f"(not {d})", prev, visit.get(t, "false")]))
                    prev = d
                out.append(_clause([f"(not {guard})", prev]))
            else:
                out.append(_clause([f"(not {guard})", *(a for _, a in steps)]))
            self.site_guards.append(guard)

    def _collaborative(self, n: int, count: int, nodes: set[int], t: int) -> str | None:
        """``a{n}_{t}`` for site ``n`` of count ``count`` > 1: at step ``t`` at least
        ``count`` distinct allowed agents are on its ``nodes`` — per agent a literal
        ``b{n}_{t}_{i}`` (the agent is on one of the nodes), and ``a`` implies at least
        ``count`` of them (a guarded ``pbge``, which both back ends read). ``None`` if fewer
        than ``count`` agents can be there at ``t``."""
        m = self.problem.mission
        site = self.problem.sites[n]
        out = self._lines
        per_agent: list[tuple[int, list[str]]] = []
        for i, agent in enumerate(m.agents):
            if site.kinds is not None and agent.kind not in site.kinds:
                continue
            lits = [f"p{i}_{t}_{v}" for v in self._dom(i, t) if v in nodes]
            if lits:
                per_agent.append((i, lits))
        if len(per_agent) < count:
            return None
        a = f"a{n}_{t}"
        out.append(f"(declare-const {a} Bool)")
        bs = []
        for i, lits in per_agent:
            b = f"b{n}_{t}_{i}"
            out.append(f"(declare-const {b} Bool)")
            out.append(_clause([f"(not {b})", *lits]))
            bs.append(b)
        ones = " ".join("1" for _ in bs)
        out.append(f"(assert (=> {a} ((_ pbge {count} {ones}) {' '.join(bs)})))")
        return a

    def _frozen(self) -> None:
        p = self.problem
        m = p.mission
        g = m.graph
        out = self._lines
        for phi in p.frozen:
            i = m.index(phi.agent)
            guard = self._new_guard(phi.label())
            out.append(f"(declare-const {guard} Bool)")
            self.frozen_guards.append(guard)
            agent = m.agents[i]
            for j, state in enumerate(phi.states):
                t = phi.first + j
                v = g.index(state.node)
                if v not in self._dom(i, t):
                    out.append(f"(assert (not {guard}))")
                    continue
                out.append(_clause([f"(not {guard})", f"p{i}_{t}_{v}"]))
                if agent.energy is not None and state.energy is not None:
                    out.append(_clause([f"(not {guard})", self.energy_bit(i, t, state.energy)]))
                    out.append(
                        _clause([f"(not {guard})", _neg(self.energy_bit(i, t, state.energy + 1))])
                    )

    def _sync(self) -> None:
        p = self.problem
        m = p.mission
        g = m.graph
        out = self._lines
        declared: set[str] = set()
        relays: dict[tuple[object, ...], Lit] = {}  # the relay literals made so far, by key
        for psi in p.sync:
            i = m.index(psi.agent)
            t = psi.step
            guard = self._new_guard(psi.label())
            out.append(f"(declare-const {guard} Bool)")
            self.sync_guards.append(guard)
            if m.always_in_sync(psi.agent):
                continue  # X^i_sync is every state: nothing to require
            options: list[str] = []
            dom_i = set(self._dom(i, t))
            for clause in m.sync_rule(psi.agent):
                if isinstance(clause, AtRegion):
                    region = {g.index(v) for v in clause.nodes}
                    options += [f"p{i}_{t}_{v}" for v in sorted(dom_i & region)]
                elif isinstance(clause, WithAgent):
                    j = m.index(clause.agent)
                    for v in sorted(dom_i & set(self._dom(j, t))):
                        s = f"y{i}_{j}_{t}_{v}"
                        if s not in declared:
                            declared.add(s)
                            out.append(f"(declare-const {s} Bool)")
                            out.append(_clause([f"(not {s})", f"p{i}_{t}_{v}"]))
                            out.append(_clause([f"(not {s})", f"p{j}_{t}_{v}"]))
                        options.append(s)
                elif isinstance(clause, InRange):
                    options += self._in_range(clause, i, t, declared)
                elif isinstance(clause, Relay):
                    options.append(self._relay(clause, i, t, relays))
            line = _clause([f"(not {guard})", *sorted(set(options))])
            if line:
                out.append(line)

    def _in_range(self, clause: InRange, i: int, t: int, declared: set[str]) -> list[Lit]:
        """The options of a range link of agent ``i`` at step ``t``: per node ``u`` agent ``i``
        may hold, ``p(i,t,u) ∧ ∨_{v in range of u} p(j,t,v)`` as a fresh Boolean (``p(i,t,u)``
        itself where every node agent ``j`` may hold is in range)."""
        m = self.problem.mission
        g = m.graph
        out = self._lines
        j = m.index(clause.agent)
        dom_j = set(self._dom(j, t))
        tag = _range_tag(clause)
        options: list[Lit] = []
        for u in sorted(self._dom(i, t)):
            reach = m.reach(clause, g.nodes[u])
            if len(reach) < len(dom_j):
                near = sorted(dom_j.intersection(g.index(v) for v in reach))
            else:
                near = sorted(v for v in dom_j if g.nodes[v] in reach)
            if not near:
                continue
            if len(near) == len(dom_j):
                options.append(f"p{i}_{t}_{u}")
                continue
            s = f"r{i}_{j}_{tag}_{t}_{u}"
            if s not in declared:
                declared.add(s)
                out.append(f"(declare-const {s} Bool)")
                out.append(_clause([f"(not {s})", f"p{i}_{t}_{u}"]))
                out.append(_clause([f"(not {s})", *(f"p{j}_{t}_{v}" for v in near)]))
            options.append(s)
        return options

    def _relay(self, clause: Relay, i: int, t: int, memo: dict[tuple[object, ...], Lit]) -> Lit:
        """The literal of "agent ``i`` is relayed to a grounded agent at step ``t``"
        (docs/semantics.md, "Relays"), by layered reachability over the agents:
        ``c0_j`` = grounded(j, t); ``c(l+1)_j = c(l)_j ∨ ∨_{k≠j} (link(j,k,t) ∧ c(l)_k)``; the
        owner is relayed iff ``c(L)_i`` with ``L`` = :meth:`Relay.layers`. Every fresh literal
        only implies its definition (it occurs positively in the guard's clause), and equal
        keys (range, ground region, layer, agent, step) share their literals."""
        m = self.problem.mission
        n = len(m.agents)
        tag = _range_tag(clause)
        ground = memo.setdefault(("ground-id", clause.ground), f"{len(memo)}")
        layer = [self._grounded(clause, j, t, f"{tag}_{ground}", memo) for j in range(n)]
        for level in range(1, clause.layers(n) + 1):
            nxt: list[Lit] = []
            for j in range(n):
                key = ("c", tag, ground, level, j, t)
                found = memo.get(key)
                if found is None:
                    found = memo[key] = self._relay_layer(
                        clause, j, t, (ground, level), layer, memo
                    )
                nxt.append(found)
            if nxt == layer:
                break  # a fixpoint: later layers are the same literals
            layer = nxt
        return layer[i]

    def _relay_layer(
        self,
        clause: Relay,
        j: int,
        t: int,
        at: tuple[str, int],
        below: list[Lit],
        memo: dict[tuple[object, ...], Lit],
    ) -> Lit:
        """``c(level)_j`` from the layer below (constants folded); ``at`` is the ground
        region's id and ``level``."""
        gid, level = at
        if below[j] == "true":
            return "true"
        terms: list[Lit] = []
        for k, reached in enumerate(below):
            if k == j or reached == "false":
                continue
            link = self._link(clause, j, k, t, memo)
            if link == "false":
                continue
            if link == "true" or reached == "true":
                both = reached if link == "true" else link
                if both == "true":
                    return "true"
                terms.append(both)
                continue
            z = f"rz{_range_tag(clause)}_{gid}_{level}_{j}_{k}_{t}"
            self._lines.append(f"(declare-const {z} Bool)")
            self._lines.append(_clause([f"(not {z})", link]))
            self._lines.append(_clause([f"(not {z})", reached]))
            terms.append(z)
        if not terms:
            return below[j]
        c = f"rc{_range_tag(clause)}_{gid}_{level}_{j}_{t}"
        self._lines.append(f"(declare-const {c} Bool)")
        self._lines.append(_clause([f"(not {c})", below[j], *terms]))
        return c

    def _grounded(
        self, clause: Relay, j: int, t: int, tag: str, memo: dict[tuple[object, ...], Lit]
    ) -> Lit:
        """grounded(j, t): ``true`` for an agent always in sync; else agent ``j`` on a node
        within range of the ground region (``false`` without one)."""
        m = self.problem.mission
        if m.always_in_sync(m.agents[j].name):
            return "true"
        if clause.ground is None:
            return "false"
        key = ("g", tag, j, t)
        found = memo.get(key)
        if found is not None:
            return found
        g = m.graph
        near = m.ground_reach(clause)
        dom = self._dom(j, t)
        lits = [f"p{j}_{t}_{v}" for v in dom if g.nodes[v] in near]
        if not lits:
            found = "false"
        elif len(lits) == len(dom):
            found = "true"
        elif len(lits) == 1:
            found = lits[0]
        else:
            found = f"rg{tag}_{j}_{t}"
            self._lines.append(f"(declare-const {found} Bool)")
            self._lines.append(_clause([f"(not {found})", *lits]))
        memo[key] = found
        return found

    def _link(
        self, clause: Relay, a: int, b: int, t: int, memo: dict[tuple[object, ...], Lit]
    ) -> Lit:
        """link(a, b, t): agents ``a`` and ``b`` on nodes within range of each other
        (symmetric: one literal per pair), ``∨_u p(a,t,u) ∧ ∨_{v in range of u} p(b,t,v)``."""
        if a > b:
            a, b = b, a
        tag = _range_tag(clause)
        key = ("l", tag, a, b, t)
        found = memo.get(key)
        if found is not None:
            return found
        m = self.problem.mission
        g = m.graph
        dom_b = set(self._dom(b, t))
        dom_a = self._dom(a, t)
        options: list[Lit] = []
        full = 0
        for u in dom_a:
            reach = m.reach(clause, g.nodes[u])
            if len(reach) < len(dom_b):
                near = sorted(dom_b.intersection(g.index(v) for v in reach))
            else:
                near = sorted(v for v in dom_b if g.nodes[v] in reach)
            if not near:
                continue
            if len(near) == len(dom_b):
                options.append(f"p{a}_{t}_{u}")
                full += 1
                continue
            s = f"rq{tag}_{a}_{b}_{t}_{u}"
            self._lines.append(f"(declare-const {s} Bool)")
            self._lines.append(_clause([f"(not {s})", f"p{a}_{t}_{u}"]))
            self._lines.append(_clause([f"(not {s})", *(f"p{b}_{t}_{v}" for v in near)]))
            options.append(s)
        if not options:
            found = "false"
        elif full == len(dom_a):
            found = "true"  # every node a may hold has every node of b in range
        elif len(options) == 1:
            found = options[0]
        else:
            found = f"rl{tag}_{a}_{b}_{t}"
            self._lines.append(f"(declare-const {found} Bool)")
            self._lines.append(_clause([f"(not {found})", *options]))
        memo[key] = found
        return found

    def _new_guard(self, label: str) -> str:
        name = f"g{self._guards}"
        self._guards += 1
        self.groups[name] = Group(name, label)
        return name


def _range_tag(clause: InRange | Relay) -> str:
    """A clause's range in variable names (``m2d5`` for 2.5 metres, ``h3`` for 3 hops): equal
    ranges share their variables."""
    tag = f"m{clause.metres!r}" if clause.metres is not None else f"h{clause.hops}"
    return tag.replace(".", "d").replace("-", "n").replace("+", "p")


def _clause(lits: list[Lit]) -> str:
    """An assertion of the disjunction of ``lits`` (constants simplified)."""
    kept = []
    for lit in lits:
        if lit == "true":
            return ""
        if lit != "false":
            kept.append(lit)
    if not kept:
        return "(assert false)"
    if len(kept) == 1:
        return f"(assert {kept[0]})"
    return f"(assert (or {' '.join(kept)}))"


def _iff_under(out: list[str], condition: list[Lit], a: Lit, b: Lit) -> None:
    """Assert ``(∧ condition) → (a ⇔ b)`` as two clauses."""
    negated = [_neg(x) for x in condition]
    out.append(_clause([*negated, _neg(a), b]))
    out.append(_clause([*negated, a, _neg(b)]))
