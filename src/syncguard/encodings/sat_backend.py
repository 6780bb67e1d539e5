"""The CaDiCaL back end (python-sat): the one module of syncguard that imports pysat.

A :class:`SatSession` answers the same queries as :class:`~syncguard.encodings.z3_backend.
Z3Session`, with the same :class:`~syncguard.encodings.session.Answer` values, on the same
SMT-LIB text. The text is translated straight to CNF: the unrolling's subset is tiny and
produced by this project only, one assertion a line —

- ``(declare-const x Bool)``;
- ``(assert l)``, ``(assert (or l ...))`` with ``l`` a name, ``(not name)``, ``true`` or
  ``false``;
- ``(assert ((_ pbeq k 1 ... 1) x ...))`` (an agent's one-hot position): CardEnc;
- ``(assert (=> g ((_ pble b c ...) l ...)))`` (an energy bound): a generalized totalizer
  over the weighted terms, built once per list of terms and shared by every bound on it, so a
  bisection over the bound adds one or a few clauses a step.

Those lines are read by string operations (no tokenizer: the text of a large mission has
millions of tokens); any other line goes through a small s-expression parser with Tseitin
variables for nested ``and``/``or``/``not``/``=>``/``=``/``xor``/``ite`` and reified
pseudo-Boolean terms, so every formula of the grammar has an equisatisfiable CNF.

CaDiCaL (python-sat's ``cadical195``) has no interrupt in python-sat and no seed: a time
limit is kept by solving in conflict-budget slices and checking the clock between them
(``unknown``, reason ``timeout``), and the seed only changes z3's cost, never an answer of 𝒪.
A Ctrl-C (SIGINT) during a check, which python-sat takes for itself while CaDiCaL solves and
reports as its own error, is raised as ``KeyboardInterrupt`` (z3 answers ``unknown`` instead,
which the planner raises as one), so an interrupt is never an internal error.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Mapping, Sequence
from typing import Any

from syncguard.encodings.session import Answer, Reader

__all__ = ["SOLVER", "SatReader", "SatSession", "pysat_version"]

SOLVER = "cadical195"
"""python-sat's name of the CaDiCaL release used (1.9.5)."""

_PAIRWISE = 6  # exactly-one over at most this many literals: pairwise clauses, else CardEnc
_FIRST_SLICE = 2000  # conflicts of the first slice of a time-limited check
_SLICE_SECONDS = 0.05  # aim of a later slice (sized from the conflict rate seen so far)

_INTERRUPTED = "Caught keyboard interrupt"
"""The message of the ``pysolvers.error`` python-sat raises when a SIGINT arrives while its
CaDiCaL solves (it installs its own handler for the call, so Python never sees the signal)."""

Lit = int
"""A DIMACS literal: ``v`` or ``-v``."""


def pysat_version() -> str:
    """python-sat's version string (for provenance)."""
    import pysat  # type: ignore[import-untyped]

    return str(pysat.__version__)


class SatReader(Reader):
    """A compiled read-out for :meth:`SatSession.read`: per digit, ``(literal, weight)``."""

    __slots__ = ("digits",)

    def __init__(self, digits: tuple[tuple[tuple[Lit, int], ...], ...]) -> None:
        self.digits = digits


class _Counter:
    """A generalized totalizer over weighted literals, capped at ``cap``: ``outputs[s]`` is
    forced true when the true literals weigh ``s`` (sums above ``cap`` count as ``cap``).

    Only the upward direction is encoded (inputs force outputs), which constrains nothing
    until a clause forbids an output: "sum ≤ b" under a guard is ``¬g ∨ ¬outputs[s]`` for
    every ``s > b``. One counter therefore serves every bound up to ``cap - 1``."""

    def __init__(self, session: SatSession, terms: Sequence[tuple[int, Lit]], cap: int) -> None:
        self.cap = cap
        nodes: list[dict[int, Lit]] = [{min(w, cap): lit} for w, lit in terms if w > 0]
        clauses = session._pending
        while len(nodes) > 1:
            merged = []
            for n in range(0, len(nodes) - 1, 2):
                merged.append(self._merge(session, clauses, nodes[n], nodes[n + 1]))
            if len(nodes) % 2:
                merged.append(nodes[-1])
            nodes = merged
        self.outputs: dict[int, Lit] = nodes[0] if nodes else {}

    def _merge(
        self, session: SatSession, clauses: list[list[Lit]], a: dict[int, Lit], b: dict[int, Lit]
    ) -> dict[int, Lit]:
        out: dict[int, Lit] = {}

        def lit(s: int) -> Lit:
            v = out.get(s)
            if v is None:
                v = out[s] = session._fresh()
            return v

        cap = self.cap
        for s, x in a.items():
            clauses.append([-x, lit(s)])
        for s, y in b.items():
            clauses.append([-y, lit(s)])
        for s, x in a.items():
            for r, y in b.items():
                clauses.append([-x, -y, lit(min(s + r, cap))])
        return out

    def above(self, bound: int) -> list[Lit]:
        """The outputs of the sums greater than ``bound`` (``bound < cap``)."""
        return [lit for s, lit in self.outputs.items() if s > bound]


class SatSession:
    """A CaDiCaL solver loaded with one formula (the interface of ``Z3Session``).

    Parameters
    ----------
    text
        SMT-LIB declarations and assertions of the unrolling's subset (module docstring).
    seed
        Accepted for the common interface; CaDiCaL in python-sat takes none (it changes the
        cost of a call only, never an answer of 𝒪).
    timeout_ms
        Per-query time limit: a check still running then answers ``unknown`` (``timeout``).
        Kept between conflict-budget slices, so a check may overrun it by one slice.
    options
        ``{"solver": NAME}``: another python-sat solver name (default :data:`SOLVER`).

    Raises
    ------
    ValueError
        If the text is outside the grammar (an undeclared name, an unknown operator) or an
        option is unknown.
    """

    def __init__(
        self,
        text: str,
        *,
        seed: int = 0,
        timeout_ms: int | None = None,
        options: Mapping[str, object] | None = None,
    ) -> None:
        from pysat.solvers import Solver  # type: ignore[import-untyped]

        opts = dict(options or {})
        name = str(opts.pop("solver", SOLVER))
        if opts:
            raise ValueError(f"unknown SatSession option(s): {', '.join(sorted(opts))}")
        del seed  # see the docstring
        self._solver: Any = Solver(name=name)
        self._timeout = None if timeout_ms is None else timeout_ms / 1000
        self._ids: dict[str, int] = {}
        self._names: list[str | None] = [None]  # index: variable; None: an auxiliary
        self._pending: list[list[Lit]] = []
        self._counters: dict[tuple[tuple[int, Lit], ...], _Counter] = {}
        self._model: list[int] | None = None
        self._core: tuple[str, ...] = ()
        self._rate = 0.0  # conflicts per second seen in time-limited checks
        self.last_reason = ""
        # the constant true as a variable: terms of the general path may contain constants
        self._t = self._fresh()
        self._pending.append([self._t])
        self.add(text)

    # -- variables ------------------------------------------------------------------------
    def _fresh(self) -> int:
        self._names.append(None)
        return len(self._names) - 1

    def _declare(self, name: str) -> int:
        v = self._ids.get(name)
        if v is None:
            self._names.append(name)
            v = self._ids[name] = len(self._names) - 1
        return v

    def _var(self, name: str) -> int:
        v = self._ids.get(name)
        if v is None:
            raise ValueError(f"unknown constant {name!r}")
        return v

    # -- text -----------------------------------------------------------------------------
    def add(self, text: str) -> None:
        """Add declarations and assertions."""
        ids = self._ids
        pending = self._pending
        for line in text.split("\n"):
            if not line:
                continue
            if line.startswith("(assert (or ") and line.endswith("))"):
                body = line[12:-2]
                flat = body.replace("(not ", "-")
                if body.count(")") == body.count("(not ") and "(" not in flat:
                    clause = _clause(ids, flat.replace(")", "").split(" "))
                    if clause is not None:
                        pending.append(clause)
                    continue
            elif line.startswith("(declare-const ") and line.endswith(" Bool)"):
                name = line[15:-6]
                if " " not in name and "(" not in name:
                    self._declare(name)
                    continue
            elif self._pb_line(line):
                continue
            elif line.startswith("(assert ") and "(" not in line[8:-1]:
                atom = line[8:-1]
                if atom == "false":
                    pending.append([])
                elif atom != "true":
                    pending.append([self._var(atom)])
                continue
            self._general(line)
        self._flush()

    def _pb_line(self, line: str) -> bool:
        """A one-hot or guarded-bound line of the unrolling, asserted; false (nothing added)
        for another line."""
        if line.startswith("(assert ((_ pb"):
            return self._pb_term(line[8:-1], None)
        if line.startswith("(assert (=> "):
            guard, sep, term = line[12:-2].partition(" ")
            if sep and "(" not in guard and guard not in ("true", "false"):
                return self._pb_term(term, self._var(guard))
        return False

    def _pb_term(self, term: str, guard: Lit | None) -> bool:
        """``((_ pbXX k c ...) l ...)`` with flat literals, asserted (under ``guard``);
        false (nothing added) if the term is not of that shape."""
        if not term.startswith("((_ pb") or not term.endswith(")"):
            return False
        head, sep, tail = term[4:-1].partition(") ")
        if not sep or "(" in head:
            return False
        flat = tail.replace("(not ", "-")
        if tail.count(")") != tail.count("(not ") or "(" in flat:
            return False
        op, *numbers = head.split(" ")
        lits = _clause(self._ids, flat.replace(")", "").split(" "), self._t)
        if lits is None or op not in ("pbeq", "pble", "pbge") or len(numbers) != len(lits) + 1:
            return False
        bound, *weights = (int(n) for n in numbers)
        self._assert_pb(op, bound, list(zip(weights, lits, strict=True)), guard)
        return True

    def _flush(self) -> None:
        if self._pending:
            self._solver.append_formula(self._pending)
            self._pending = []

    # -- pseudo-Boolean -------------------------------------------------------------------
    def _assert_pb(
        self, op: str, bound: int, terms: list[tuple[int, Lit]], guard: Lit | None
    ) -> None:
        """Assert (under ``guard``) ``Σ w·l  op  bound`` (a literal may be the constant
        ``self._t`` or its negation)."""
        if op in ("pble", "pbeq"):
            self._at_most(bound, terms, guard)
        if op in ("pbge", "pbeq"):
            # Σ w·l ≥ b  ⇔  Σ w·¬l ≤ Σ w − b
            total = sum(w for w, _ in terms)
            self._at_most(total - bound, [(w, -lit) for w, lit in terms], guard)

    def _at_most(self, bound: int, terms: list[tuple[int, Lit]], guard: Lit | None) -> None:
        """Assert (under ``guard``) ``Σ w·l ≤ bound``."""
        pending = self._pending
        kept: list[tuple[int, Lit]] = []
        for w, lit in terms:
            if w < 0:  # w·l = w − w·¬l
                bound -= w
                w, lit = -w, -lit
            if w == 0 or lit == -self._t:
                continue
            if lit == self._t:
                bound -= w
                continue
            kept.append((w, lit))
        off = [] if guard is None else [-guard]
        if bound < 0:
            pending.append(off)
            return
        total = sum(w for w, _ in kept)
        if total <= bound:
            return
        if total - bound <= min(w for w, _ in kept):
            pending.append([*off, *(-lit for _, lit in kept)])  # "not all of them": a clause
            return
        if guard is None and all(w == 1 for w, _ in kept):
            self._cardinality([lit for _, lit in kept], bound)
            return
        key = tuple(kept)
        counter = self._counters.get(key)
        if counter is None or counter.cap <= bound:
            counter = self._counters[key] = _Counter(self, kept, bound + 1)
        pending += [[*off, -o] for o in counter.above(bound)]

    def _cardinality(self, lits: list[Lit], bound: int) -> None:
        """Assert "at most ``bound`` of ``lits``" (unguarded)."""
        if bound == 0:
            self._pending += [[-x] for x in lits]
        elif bound == 1 and len(lits) <= _PAIRWISE:
            self._pending += [[-x, -y] for n, x in enumerate(lits) for y in lits[n + 1 :]]
        else:
            from pysat.card import CardEnc, EncType  # type: ignore[import-untyped]

            kind = EncType.seqcounter if bound == 1 else EncType.totalizer
            cnf = CardEnc.atmost(lits, bound, top_id=len(self._names) - 1, encoding=kind)
            self._names += [None] * (cnf.nv - (len(self._names) - 1))
            self._pending += cnf.clauses

    # -- the general path -----------------------------------------------------------------
    def _general(self, text: str) -> None:
        """Any text of the grammar: parsed, nested terms named by Tseitin variables."""
        for form in _parse(text):
            if isinstance(form, list) and len(form) == 2 and form[0] == "assert":
                self._assert(form[1])
            elif _declared(form) is not None:
                self._declare(str(_declared(form)))
            else:
                raise ValueError(f"unsupported command: {_show(form)}")

    def _assert(self, term: _Term) -> None:
        if isinstance(term, list) and term:
            head = term[0]
            if head == "and":
                for sub in term[1:]:
                    self._assert(sub)
                return
            if head == "or":
                lits = [self._lit(sub) for sub in term[1:]]
                if self._t not in lits:
                    self._pending.append([x for x in lits if x != -self._t])
                return
            if head == "=>" and len(term) == 3 and _pb_head(term[2]) is not None:
                guard = self._lit(term[1])
                if guard != -self._t:
                    self._reified_pb(term[2], None if guard == self._t else guard, positive=True)
                return
            if _pb_head(term) is not None:
                self._reified_pb(term, None, positive=True)
                return
        lit = self._lit(term)
        if lit != self._t:
            self._pending.append([] if lit == -self._t else [lit])

    def _lit(self, term: _Term) -> Lit:
        """A literal equivalent to ``term`` (``±self._t`` for constants)."""
        if isinstance(term, str):
            if term == "true":
                return self._t
            if term == "false":
                return -self._t
            return self._var(term)
        if not term:
            raise ValueError("empty term")
        head, args = term[0], term[1:]
        if _pb_head(term) is not None:
            r = self._fresh()
            self._reified_pb(term, r, positive=True)
            self._reified_pb(term, -r, positive=False)
            return r
        if not isinstance(head, str):
            raise ValueError(f"unsupported term: {_show(term)}")
        lits = [self._lit(a) for a in args]
        if head == "not" and len(lits) == 1:
            return -lits[0]
        if head == "and":
            return -self._or([-x for x in lits])
        if head == "or":
            return self._or(lits)
        if head == "=>" and lits:
            *first, last = lits
            return self._or([*(-x for x in first), last])
        if head in ("=", "xor") and len(lits) >= 2:
            if head == "xor" and len(lits) == 2:
                return -self._iff(lits[0], lits[1])
            if head == "=":
                return -self._or([-self._iff(x, y) for x, y in itertools.pairwise(lits)])
        if head == "ite" and len(lits) == 3:
            c, a, b = lits
            return self._or([-self._or([-c, -a]), -self._or([c, -b])])
        raise ValueError(f"unsupported term: {_show(term)}")

    def _or(self, lits: list[Lit]) -> Lit:
        kept = [x for x in lits if x != -self._t]
        if self._t in kept:
            return self._t
        if not kept:
            return -self._t
        if len(kept) == 1:
            return kept[0]
        r = self._fresh()
        self._pending.append([-r, *kept])
        self._pending += [[r, -x] for x in kept]
        return r

    def _iff(self, a: Lit, b: Lit) -> Lit:
        t = self._t
        if t in (a, -a, b, -b):
            if a in (t, -t):
                a, b = b, a
            return a if b == t else -a
        r = self._fresh()
        self._pending += [[-r, -a, b], [-r, a, -b], [r, a, b], [r, -a, -b]]
        return r

    def _reified_pb(self, term: _Term, guard: Lit | None, *, positive: bool) -> None:
        """Assert ``guard → term`` (``positive``) or ``guard → ¬term``."""
        parsed = _pb_head(term)
        assert parsed is not None and isinstance(term, list)
        op, bound, weights = parsed
        lits = [self._lit(a) for a in term[1:]]
        if len(lits) != len(weights):
            raise ValueError(f"pseudo-Boolean arity: {_show(term)}")
        terms = list(zip(weights, lits, strict=True))
        if positive:
            self._assert_pb(op, bound, terms, guard)
        elif op == "pble":
            self._assert_pb("pbge", bound + 1, terms, guard)
        elif op == "pbge":
            self._assert_pb("pble", bound - 1, terms, guard)
        else:  # ¬(Σ = b): Σ ≤ b − 1 or Σ ≥ b + 1, the choice a fresh literal
            d = self._fresh()
            g = [] if guard is None else [guard]
            self._assert_pb("pble", bound - 1, terms, self._and([*g, d]))
            self._assert_pb("pbge", bound + 1, terms, self._and([*g, -d]))

    def _and(self, lits: list[Lit]) -> Lit:
        return -self._or([-x for x in lits])

    # -- queries --------------------------------------------------------------------------
    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        """Check under the given (positive) guard literals."""
        self._flush()
        lits = [self._ids.get(name) or self._declare(name) for name in assumptions]
        self._model = None
        self._core = ()
        result = self._solve(lits)
        if result is True:
            self._model = self._solver.get_model() or []
            return Answer("sat")
        if result is False:
            core = self._solver.get_core() or []
            names = self._names
            self._core = tuple(sorted({str(names[abs(x)]) for x in core if x > 0}))
            return Answer("unsat")
        self.last_reason = "timeout"
        return Answer("unknown", self.last_reason)

    def _solve(self, lits: list[Lit]) -> bool | None:
        """CaDiCaL's answer, ``None`` when the time limit ran out first.

        Raises
        ------
        KeyboardInterrupt
            On a Ctrl-C (SIGINT) during the call, which python-sat turns into its own error
            (:data:`_INTERRUPTED`).
        """
        try:
            return self._solve_sliced(lits)
        except Exception as exc:
            if _is_interrupt(exc):
                raise KeyboardInterrupt from None
            raise

    def _solve_sliced(self, lits: list[Lit]) -> bool | None:
        solver = self._solver
        if self._timeout is None:
            return bool(solver.solve(assumptions=lits))
        # python-sat's CaDiCaL cannot be interrupted: solve in conflict-budget slices and look
        # at the clock between them (the learnt clauses stay, so slicing costs little)
        deadline = time.perf_counter() + self._timeout
        budget = _FIRST_SLICE
        while True:
            started = time.perf_counter()
            solver.conf_budget(budget)
            result = solver.solve_limited(assumptions=lits)
            now = time.perf_counter()
            if result is not None:
                return bool(result)
            if now >= deadline:
                return None
            self._rate = max(self._rate, budget / max(now - started, 1e-6))
            budget = max(100, int(self._rate * min(_SLICE_SECONDS, deadline - now)))

    def true_variables(self) -> frozenset[str]:
        """Names of the Boolean variables true in the last model."""
        if self._model is None:
            raise RuntimeError("no model: the last check was not sat")
        names = self._names
        return frozenset(str(names[x]) for x in self._model if x > 0 and names[x] is not None)

    def reader(self, digits: Sequence[Sequence[tuple[str, int]]]) -> Reader:
        """A compiled read-out of the models: digit ``n`` is the sum of the weights (non-negative)
        of its true literals, e.g. the node of an agent at a step or its energy level."""
        out = []
        for digit in digits:
            compiled = []
            for lit, w in digit:
                if lit.startswith("(not "):
                    compiled.append((-self._declare(lit[5:-1]), w))
                else:
                    compiled.append((self._declare(lit), w))
            out.append(tuple(compiled))
        return SatReader(tuple(out))

    def read(self, reader: Reader) -> list[int]:
        """The reader's digits in the last model."""
        assert isinstance(reader, SatReader), "a reader of another session"
        model = self._model
        if model is None:
            raise RuntimeError("no model: the last check was not sat")
        n = len(model)
        # model[v - 1] is v or -v; a variable the solver never saw is false
        return [
            sum(w for x, w in digit if (model[abs(x) - 1] == x if abs(x) <= n else x < 0))
            for digit in reader.digits
        ]

    def core(self) -> tuple[str, ...]:
        """Guard names in the last unsatisfiable core."""
        return self._core


# -- helpers ----------------------------------------------------------------------------------


def _is_interrupt(exc: Exception) -> bool:
    """Whether ``exc`` is python-sat's report of a SIGINT during a solve (:data:`_INTERRUPTED`)."""
    from pysolvers import error  # type: ignore[import-not-found]  # python-sat's C extension

    return isinstance(exc, error) and str(exc) == _INTERRUPTED


def _clause(ids: dict[str, int], tokens: list[str], true: Lit | None = None) -> list[Lit] | None:
    """The literals of flat tokens (``name``, ``-name`` for ``(not name)``, ``true``,
    ``false``) read as a clause: ``false`` dropped, ``None`` if ``true`` occurs. With a
    ``true`` literal given, the constants become it and its negation instead (a term's
    literals, not a clause).

    Raises
    ------
    ValueError
        For an undeclared name.
    """
    try:  # the usual line: names only
        return [-ids[tok[1:]] if tok[0] == "-" else ids[tok] for tok in tokens]
    except (KeyError, IndexError):
        pass
    out: list[Lit] = []
    for tok in tokens:
        if not tok:
            continue
        negated = tok[0] == "-"
        name = tok[1:] if negated else tok
        if name in ("true", "false"):
            if (name == "true") != negated:
                if true is None:
                    return None
                out.append(true)
            elif true is not None:
                out.append(-true)
        elif name in ids:
            out.append(-ids[name] if negated else ids[name])
        else:
            raise ValueError(f"unknown constant {name!r}")
    return out


_Term = str | list["_Term"]


def _parse(text: str) -> list[_Term]:
    """The s-expressions of ``text``."""
    stack: list[list[_Term]] = [[]]
    for tok in text.replace("(", " ( ").replace(")", " ) ").split():
        if tok == "(":
            stack.append([])
        elif tok == ")":
            if len(stack) == 1:
                raise ValueError("unbalanced ')'")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    if len(stack) != 1:
        raise ValueError("unbalanced '('")
    return stack[0]


def _pb_head(term: _Term) -> tuple[str, int, list[int]] | None:
    """``(op, bound, weights)`` of ``((_ pbeq|pble|pbge k w ...) ...)``, else ``None``."""
    if not isinstance(term, list) or not term or not isinstance(term[0], list):
        return None
    head = term[0]
    if len(head) < 3 or head[0] != "_" or head[1] not in ("pbeq", "pble", "pbge"):
        return None
    try:
        numbers = [int(str(n)) for n in head[2:]]
    except ValueError:
        raise ValueError(f"pseudo-Boolean parameters: {_show(term)}") from None
    return str(head[1]), numbers[0], numbers[1:]


def _declared(form: _Term) -> str | None:
    """The name a ``(declare-const x Bool)`` or ``(declare-fun x () Bool)`` declares."""
    if not isinstance(form, list) or len(form) < 3:
        return None
    const = form[0] == "declare-const" and len(form) == 3 and form[2] == "Bool"
    fun = form[0] == "declare-fun" and len(form) == 4 and form[2] == [] and form[3] == "Bool"
    name = form[1]
    return name if (const or fun) and isinstance(name, str) else None


def _show(term: _Term) -> str:
    if isinstance(term, str):
        return term
    return "(" + " ".join(_show(t) for t in term) + ")"
