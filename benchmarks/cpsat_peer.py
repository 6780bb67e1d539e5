"""The same planning instances solved by OR-Tools CP-SAT (one worker): the peer a user would
pick instead of z3. Benchmark-only (``pip install ortools``).

The model is syncguard's own unrolling (same pruned one-hot positions, order-encoded energy,
site chains), read from the SMT-LIB text the encodings emit, so both solvers get the same
formula; CP-SAT then minimizes the makespan natively instead of by assumption bounds.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

from syncguard.encodings import Unrolling

_TOKEN = re.compile(r"\(|\)|[^\s()]+")


@dataclass(frozen=True)
class PeerResult:
    status: str
    makespan: int | None
    build_seconds: float
    solve_seconds: float


def _parse(text: str) -> list[object]:
    """S-expressions of the SMT-LIB subset the encodings emit."""
    out: list[object] = []
    stack: list[list[object]] = []
    for tok in _TOKEN.findall(text):
        if tok == "(":
            stack.append([])
        elif tok == ")":
            done = stack.pop()
            if stack:
                stack[-1].append(done)
            else:
                out.append(done)
        elif stack:
            stack[-1].append(tok)
    return out


def solve_makespan(unrolling: Unrolling, *, time_limit: float = 600.0) -> PeerResult:
    """Minimize the makespan of ``unrolling``'s problem with CP-SAT (sites all required)."""
    from ortools.sat.python import cp_model

    t0 = time.perf_counter()
    model = cp_model.CpModel()
    var: dict[str, cp_model.IntVar] = {}

    def lit(x: object) -> object:
        if isinstance(x, list):
            assert x[0] == "not"
            return ~lit(x[1])  # type: ignore[operator]
        assert isinstance(x, str)
        if x == "true":
            return model.new_constant(1)
        if x == "false":
            return model.new_constant(0)
        return var[x]

    guards = set(unrolling.groups)
    for sexpr in _parse(unrolling.text):
        assert isinstance(sexpr, list)
        if sexpr[0] == "declare-const":
            name = sexpr[1]
            assert isinstance(name, str)
            var[name] = model.new_bool_var(name)
            continue
        body = sexpr[1]
        if isinstance(body, list) and body and body[0] == "or":
            model.add_bool_or([lit(x) for x in body[1:]])  # type: ignore[misc]
        elif isinstance(body, list) and isinstance(body[0], list):  # ((_ pbeq 1 ...) lits)
            model.add_exactly_one([lit(x) for x in body[1:]])  # type: ignore[misc]
        elif body == "false":
            model.add_bool_or([])
        else:
            model.add_bool_or([lit(body)])  # type: ignore[list-item]
    for g in guards:  # every group is required, as in the planner's first query
        if g in var:
            model.add(var[g] == 1)
    p = unrolling.problem
    horizon = p.mission.horizon
    makespan = model.new_int_var(p.step, horizon, "makespan")
    for t in range(p.step, horizon):
        by_t = model.new_bool_var(f"by{t}")
        model.add(makespan <= t).only_enforce_if(by_t)
        model.add(makespan > t).only_enforce_if(~by_t)
        for n in range(len(p.sites)):
            d = var.get(f"d{n}_{t}")
            if d is None:
                model.add_bool_or([~by_t])
            else:
                model.add_implication(by_t, d)
    model.minimize(makespan)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    solver.parameters.max_time_in_seconds = time_limit
    t1 = time.perf_counter()
    status = solver.solve(model)
    t2 = time.perf_counter()
    name = solver.status_name(status)
    value = int(solver.value(makespan)) if status in (cp_model.OPTIMAL, cp_model.FEASIBLE) else None
    return PeerResult(name, value, t1 - t0, t2 - t1)
