"""The z3 back end: the one module of syncguard that imports z3.

A :class:`Z3Session` parses an encoding's SMT-LIB text once and answers satisfiability
queries under assumption literals. Answers are plain data (``"sat"``, ``"unsat"``,
``"unknown"`` with a reason; sets of true variable names; core guard names): nothing z3 leaves
this module, and ``unknown`` is never turned into a Boolean.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import z3

from syncguard.encodings.session import Answer, Reader, Status

__all__ = ["Answer", "Status", "Z3Reader", "Z3Session", "z3_version"]

_CHUNK = 4
"""Digits per evaluated integer of a Reader. z3's parser pays for the numerals' length (the
base is a digit's weight sum, 41 617 on the road mission's positions): 32 digits per integer
took 0.92 s to build a τ^0 reader there, 4 take 0.21 s, and a read of the model 12 ms against
11 (benchmarks/RESULTS.md, "Reading models")."""

_TRUE = re.compile(r"\(define-fun (\S+) \(\) Bool\s+true\)")


def z3_version() -> str:
    """The z3 version string (for provenance)."""
    return str(z3.get_version_string())


class Z3Reader(Reader):
    """A compiled read-out for :meth:`Z3Session.read` (opaque outside this module)."""

    __slots__ = ("base", "size", "terms")

    def __init__(self, terms: tuple[z3.ExprRef, ...], base: int, size: int) -> None:
        self.terms = terms
        self.base = base
        self.size = size


def _atom(lit: str) -> str:
    return lit[5:-1] if lit.startswith("(not ") else lit


class Z3Session:
    """A solver loaded with one formula.

    Parameters
    ----------
    text
        SMT-LIB declarations and assertions (Booleans and pseudo-Boolean constraints).
    seed
        z3's random seed (determinism: same text, same seed, same z3 ⇒ same answers).
    timeout_ms
        Per-query time limit given to z3 (a hint: callers that need a hard stop isolate the
        session in a process).
    options
        Further z3 solver parameters (e.g. ``{"phase": "random"}``); the tests use them to
        stand in for another z3 release when checking that 𝒪's canonical plan does not
        depend on the solver.
    """

    def __init__(
        self,
        text: str,
        *,
        seed: int = 0,
        timeout_ms: int | None = None,
        options: Mapping[str, object] | None = None,
    ) -> None:
        self._ctx = z3.Context()
        self._solver = z3.SolverFor("QF_FD", ctx=self._ctx)
        params: dict[str, object] = {"random_seed": seed}
        if timeout_ms is not None:
            params["timeout"] = int(timeout_ms)
        params.update(options or {})
        self._solver.set(**params)
        self._solver.from_string(text)
        self._model: z3.ModelRef | None = None
        self._bools: dict[str, z3.BoolRef] = {}
        self._model_text: str | None = None
        self._core: tuple[str, ...] = ()
        self.last_reason = ""

    def add(self, text: str) -> None:
        """Add declarations and assertions."""
        self._solver.from_string(text)

    def _bool(self, name: str) -> z3.BoolRef:
        # cached: building a z3 constant from Python costs more than looking it up
        b = self._bools.get(name)
        if b is None:
            b = self._bools[name] = z3.Bool(name, self._ctx)
        return b

    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        """Check under the given (positive) guard literals."""
        lits = [self._bool(name) for name in assumptions]
        result = self._solver.check(*lits)
        self._model = None
        self._model_text = None
        self._core = ()
        if result == z3.sat:
            # printed lazily: the text of a large model costs more than the check itself
            self._model = self._solver.model()
            return Answer("sat")
        if result == z3.unsat:
            self._core = tuple(sorted(str(c) for c in self._solver.unsat_core()))
            return Answer("unsat")
        self.last_reason = str(self._solver.reason_unknown())
        return Answer("unknown", self.last_reason)

    def true_variables(self) -> frozenset[str]:
        """Names of the Boolean variables true in the last model."""
        if self._model is None:
            raise RuntimeError("no model: the last check was not sat")
        if self._model_text is None:
            self._model_text = self._model.sexpr()
        return frozenset(_TRUE.findall(self._model_text))

    def reader(self, digits: Sequence[Sequence[tuple[str, int]]]) -> Reader:
        """A compiled read-out of the models: digit ``n`` is the sum of the weights (non-negative)
        of its true literals, e.g. the node of an agent at a step or its energy level."""
        base = 1 + max((sum(w for _, w in digit) for digit in digits), default=0)
        names = sorted({_atom(lit) for digit in digits for lit, _ in digit})
        # per chunk of digits one integer whose base-``base`` digits are the read-outs: a model
        # is read with a few evaluations instead of printing it (chunks keep numerals short)
        codes = []
        for c in range(0, len(digits), _CHUNK):
            parts = [
                f"(ite {lit} {w * base**n} 0)"
                for n, digit in enumerate(digits[c : c + _CHUNK])
                for lit, w in digit
                if w
            ]
            codes.append(f"(assert (= 0 (+ 0 0 {' '.join(parts)})))")
        text = "".join(f"(declare-const {n} Bool)" for n in names)
        parsed = z3.parse_smt2_string(text + "".join(codes), ctx=self._ctx)
        terms = tuple(parsed[n].arg(1) for n in range(len(codes)))
        return Z3Reader(terms, base, len(digits))

    def read(self, reader: Reader) -> list[int]:
        """The reader's digits in the last model."""
        assert isinstance(reader, Z3Reader), "a reader of another session"
        if self._model is None:
            raise RuntimeError("no model: the last check was not sat")
        out: list[int] = []
        for term in reader.terms:
            value = self._model.eval(term, model_completion=True)
            assert isinstance(value, z3.IntNumRef)
            code = value.as_long()
            for _ in range(min(_CHUNK, reader.size - len(out))):
                code, digit = divmod(code, reader.base)
                out.append(digit)
        return out

    def core(self) -> tuple[str, ...]:
        """Guard names in the last unsatisfiable core."""
        return self._core
