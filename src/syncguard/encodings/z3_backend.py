"""The z3 back end: the one module of syncguard that imports z3.

A :class:`Z3Session` parses an encoding's SMT-LIB text once and answers satisfiability
queries under assumption literals. Answers are plain data (``"sat"``, ``"unsat"``,
``"unknown"`` with a reason; sets of true variable names; core guard names): nothing z3 leaves
this module, and ``unknown`` is never turned into a Boolean.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import z3

Status = Literal["sat", "unsat", "unknown"]

_TRUE = re.compile(r"\(define-fun (\S+) \(\) Bool\s+true\)")


def z3_version() -> str:
    """The z3 version string (for provenance)."""
    return str(z3.get_version_string())


@dataclass(frozen=True)
class Answer:
    """One query's answer; ``reason`` explains ``unknown``."""

    status: Status
    reason: str = ""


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
        self._model_text: str | None = None
        self._core: tuple[str, ...] = ()
        self.last_reason = ""

    def add(self, text: str) -> None:
        """Add declarations and assertions."""
        self._solver.from_string(text)

    def check(self, assumptions: tuple[str, ...] = ()) -> Answer:
        """Check under the given (positive) guard literals."""
        lits = [z3.Bool(name, self._ctx) for name in assumptions]
        result = self._solver.check(*lits)
        self._model_text = None
        self._core = ()
        if result == z3.sat:
            self._model_text = self._solver.model().sexpr()
            return Answer("sat")
        if result == z3.unsat:
            self._core = tuple(sorted(str(c) for c in self._solver.unsat_core()))
            return Answer("unsat")
        self.last_reason = str(self._solver.reason_unknown())
        return Answer("unknown", self.last_reason)

    def true_variables(self) -> frozenset[str]:
        """Names of the Boolean variables true in the last model."""
        if self._model_text is None:
            raise RuntimeError("no model: the last check was not sat")
        return frozenset(_TRUE.findall(self._model_text))

    def core(self) -> tuple[str, ...]:
        """Guard names in the last unsatisfiable core."""
        return self._core
