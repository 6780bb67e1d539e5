"""The CaDiCaL back end (:class:`syncguard.encodings.SatSession`) against z3.

- Its CNF is equisatisfiable with z3 on random formulas of the unrolling's grammar, nested
  terms included, and every model it returns satisfies the formula (checked by z3).
- 𝒪 (:func:`solve`) and :func:`optimal_plans` give the same answers on both back ends for
  random tiny problems: the same plan, value and ``optimal`` flag, the same list of plans;
  an infeasible problem's conflict on CaDiCaL is a real conflict (unsat on z3 alone).
- A shared part of the planner suite (the brute force, the canonical order, every optimal
  plan) runs again with ``SYNCGUARD_SOLVER=cadical``.
- A time limit gives ``unknown``; cores name guards; the back end is chosen in one place.
"""

from __future__ import annotations

import os
import random
import time
from collections.abc import Iterator
from contextlib import contextmanager

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import test_planner_alternatives as alt_suite
import test_planner_bruteforce as brute_suite
import test_planner_canonical as canonical_suite
from syncguard.encodings import SatSession, Unrolling, Z3Session
from syncguard.model.constraints import PlanningProblem
from syncguard.planner import Infeasible, Solution, Unknown, solve
from syncguard.planner.alternatives import OptimalPlans, optimal_plans
from syncguard.planner.oracle import SOLVER_VARIABLE, solver_backend
from test_planner_bruteforce import SEEDS, SETTINGS, random_problem


@contextmanager
def solver_env(name: str) -> Iterator[None]:
    """``$SYNCGUARD_SOLVER`` set to ``name`` inside the block (hypothesis tests cannot take
    the function-scoped ``monkeypatch``)."""
    old = os.environ.get(SOLVER_VARIABLE)
    os.environ[SOLVER_VARIABLE] = name
    try:
        yield
    finally:
        if old is None:
            del os.environ[SOLVER_VARIABLE]
        else:
            os.environ[SOLVER_VARIABLE] = old


# -- random formulas of the grammar -----------------------------------------------------------

NAMES = [f"x{n}" for n in range(6)]
GUARDS = [f"g{n}" for n in range(3)]


def _lit(draw: st.DrawFn) -> str:
    name = draw(st.sampled_from([*NAMES, "true", "false"]))
    return f"(not {name})" if draw(st.booleans()) else name


def _pb(draw: st.DrawFn, depth: int) -> str:
    op = draw(st.sampled_from(["pbeq", "pble", "pbge"]))
    n = draw(st.integers(1, 5))
    weights = [draw(st.integers(-2, 4)) for _ in range(n)]
    bound = draw(st.integers(-2, 8))
    args = [_term(draw, depth - 1) if depth else _lit(draw) for _ in range(n)]
    return f"((_ {op} {bound} {' '.join(map(str, weights))}) {' '.join(args)})"


def _term(draw: st.DrawFn, depth: int) -> str:
    if depth == 0 or draw(st.integers(0, 3)) == 0:
        return _lit(draw)
    kind = draw(st.sampled_from(["and", "or", "not", "=>", "=", "xor", "ite", "pb"]))
    if kind == "pb":
        return _pb(draw, depth - 1)
    arity = {"not": 1, "=>": 2, "xor": 2, "ite": 3}.get(kind) or draw(st.integers(1, 4))
    if kind == "=":
        arity = max(2, arity)
    return f"({kind} {' '.join(_term(draw, depth - 1) for _ in range(arity))})"


@st.composite
def formulas(draw: st.DrawFn) -> tuple[str, list[str]]:
    """A formula of the unrolling's line shapes (clauses, one-hot, guarded weighted bounds,
    block clauses) and nested terms, and the text of each assertion."""
    lines = [f"(declare-const {n} Bool)" for n in [*NAMES, *GUARDS]]
    for _ in range(draw(st.integers(1, 8))):
        shape = draw(st.sampled_from(["clause", "unit", "onehot", "bound", "block", "term"]))
        if shape == "clause":
            lits = [_lit(draw) for _ in range(draw(st.integers(2, 4)))]
            line = f"(assert (or {' '.join(lits)}))"
        elif shape == "unit":
            line = f"(assert {_lit(draw)})"
        elif shape == "onehot":
            vs = draw(st.lists(st.sampled_from(NAMES), min_size=2, max_size=5, unique=True))
            line = f"(assert ((_ pbeq 1 {' '.join('1' for _ in vs)}) {' '.join(vs)}))"
        elif shape == "bound":
            n = draw(st.integers(1, 6))
            weights = " ".join(str(draw(st.integers(0, 4))) for _ in range(n))
            lits = " ".join(_lit(draw) for _ in range(n))
            guard = draw(st.sampled_from(GUARDS))
            line = f"(assert (=> {guard} ((_ pble {draw(st.integers(-1, 9))} {weights}) {lits})))"
        elif shape == "block":
            lits = [f"(not {draw(st.sampled_from(NAMES))})" for _ in range(draw(st.integers(0, 3)))]
            line = f"(assert (or false {' '.join(lits)}))"
        else:
            line = f"(assert {_term(draw, 3)})"
        lines.append(line)
    return "\n".join(lines), lines


@settings(SETTINGS, max_examples=400)
@given(formulas(), st.lists(st.sampled_from(GUARDS), unique=True), st.booleans())
def test_cnf_is_equisatisfiable_with_z3(
    formula: tuple[str, list[str]], assumptions: list[str], split: bool
) -> None:
    text, lines = formula
    z3s = Z3Session(text)
    if split:  # the same text added a line at a time, as the planner adds its bounds
        sat = SatSession(lines[0])
        for line in lines[1:]:
            sat.add(line)
    else:
        sat = SatSession(text)
    want = z3s.check(tuple(assumptions)).status
    got = sat.check(tuple(assumptions)).status
    assert got == want, text
    if got == "sat":
        # the model is one: z3 accepts it
        true = sat.true_variables()
        units = "\n".join(
            f"(assert {n})" if n in true else f"(assert (not {n}))" for n in [*NAMES, *GUARDS]
        )
        check = Z3Session(text + "\n" + units)
        assert check.check(tuple(assumptions)).status == "sat"
    else:
        core = sat.core()
        assert set(core) <= set(assumptions)
        assert Z3Session(text).check(core).status == "unsat"


def test_reader_reads_weights_and_negations() -> None:
    sat = SatSession(
        "(declare-const a Bool)\n(declare-const b Bool)\n(declare-const c Bool)\n"
        "(assert a)\n(assert (not b))\n(assert (or c b))"
    )
    reader = sat.reader([[("a", 1), ("b", 2), ("c", 4)], [("(not b)", 3)], [], [("d", 5)]])
    assert sat.check().status == "sat"
    assert sat.read(reader) == [5, 3, 0, 0]
    assert sat.true_variables() == {"a", "c"}


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(
    st.lists(st.booleans(), min_size=len(NAMES), max_size=len(NAMES)),
    st.lists(
        st.lists(
            st.tuples(st.sampled_from(NAMES), st.booleans(), st.integers(0, 40_000)),
            max_size=5,
        ),
        max_size=14,  # several of the z3 reader's chunks of digits, and a partial last one
    ),
)
def test_both_readers_read_every_digit(
    values: list[bool], digits: list[list[tuple[str, bool, int]]]
) -> None:
    """Digit = the sum of the weights of its true literals, by hand, on a formula that fixes
    every variable; large weights make the z3 reader's base (the weight sum) large too."""
    text = "".join(f"(declare-const {n} Bool)" for n in NAMES) + "".join(
        f"(assert {n})" if v else f"(assert (not {n}))" for n, v in zip(NAMES, values, strict=True)
    )
    truth = dict(zip(NAMES, values, strict=True))
    spec = [[(n if positive else f"(not {n})", w) for n, positive, w in d] for d in digits]
    expected = [sum(w for n, positive, w in d if truth[n] == positive) for d in digits]
    for session in (Z3Session(text), SatSession(text)):
        reader = session.reader(spec)
        assert session.check().status == "sat"
        assert session.read(reader) == expected, type(session).__name__


def test_text_outside_the_grammar_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown constant"):
        SatSession("(assert (or a b))")
    with pytest.raises(ValueError, match="unsupported"):
        SatSession("(declare-const a Bool)\n(assert (bvult a a))")
    with pytest.raises(ValueError, match="option"):
        SatSession("", options={"phase": "random"})


# -- cores, time limits -----------------------------------------------------------------------


def test_unsat_core_names_the_guards_in_conflict() -> None:
    text = "\n".join(
        [
            *(f"(declare-const {n} Bool)" for n in ["a", "b", "g0", "g1", "g2", "g3"]),
            "(assert (or (not g0) a))",
            "(assert (or (not g1) (not a)))",
            "(assert (or (not g2) b))",
            "(assert (=> g3 ((_ pble 0 1) b)))",
        ]
    )
    sat = SatSession(text)
    assert sat.check(("g0", "g2")).status == "sat"
    assert sat.check(("g0", "g1", "g2")).status == "unsat"
    assert sat.core() == ("g0", "g1")
    assert sat.check(("g2", "g3")).status == "unsat"
    assert sat.core() == ("g2", "g3")
    assert sat.check(("g0",)).status == "sat"
    assert sat.core() == ()


def _pigeons(n: int) -> str:
    """``n`` pigeons in ``n - 1`` holes: unsat, and hard for resolution (so for CDCL)."""
    holes = n - 1
    lines = [f"(declare-const h{p}_{h} Bool)" for p in range(n) for h in range(holes)]
    lines += [f"(assert (or {' '.join(f'h{p}_{h}' for h in range(holes))}))" for p in range(n)]
    for h in range(holes):
        lines.append(
            f"(assert ((_ pble 1 {' '.join('1' for _ in range(n))}) "
            f"{' '.join(f'h{p}_{h}' for p in range(n))}))"
        )
    return "\n".join(lines)


def test_time_limit_gives_unknown_with_a_reason() -> None:
    sat = SatSession(_pigeons(13), timeout_ms=200)
    t0 = time.perf_counter()
    answer = sat.check()
    assert answer.status == "unknown"
    assert answer.reason == sat.last_reason == "timeout"
    assert time.perf_counter() - t0 < 5
    # the session still answers afterwards (a time limit is no broken state)
    sat.add("(declare-const z Bool)\n(assert (or z (not z)))")
    assert SatSession(_pigeons(4), timeout_ms=200).check().status == "unsat"


def test_a_time_limit_in_the_planner_gives_unknown_or_the_same_plan() -> None:
    """The limit is kept between conflict slices, so an easy check may still answer: then
    the answer is the one without a limit."""
    from benchmarks.instances import grid_mission, initial_problem

    problem = initial_problem(grid_mission(7, 3, 20, 6, energy=True, seed=0))
    result = solve(problem, timeout_ms=1, backend="cadical")
    assert isinstance(result, Unknown | Solution)
    if isinstance(result, Unknown):
        assert result.reason == "timeout"
    elif result.optimal:
        full = solve(problem, backend="cadical")
        assert isinstance(full, Solution)
        assert (full.plan, full.value) == (result.plan, result.value)


# -- the back-end choice ----------------------------------------------------------------------


def test_backend_is_chosen_by_parameter_then_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(SOLVER_VARIABLE, raising=False)
    assert solver_backend() == "z3"
    assert solver_backend("cadical") == "cadical"
    monkeypatch.setenv(SOLVER_VARIABLE, "cadical")
    assert solver_backend() == "cadical"
    assert solver_backend("z3") == "z3"
    monkeypatch.setenv(SOLVER_VARIABLE, "minisat")
    with pytest.raises(ValueError, match=SOLVER_VARIABLE):
        solver_backend()
    with pytest.raises(ValueError, match="backend"):
        solve(random_problem(0), backend="glucose")


# -- 𝒪 on both back ends ------------------------------------------------------------------------


def _real_conflict(problem: PlanningProblem, conflict: tuple[str, ...]) -> bool:
    """Whether the groups of ``conflict`` alone are unsatisfiable, on z3."""
    u = Unrolling(problem, pin_frozen=False).build()
    by_label: dict[str, list[str]] = {}
    for guard, group in u.groups.items():
        by_label.setdefault(group.label, []).append(guard)
    guards = tuple(g for label in conflict for g in by_label[label])
    return Z3Session(u.text).check(guards).status == "unsat"


def _same_answer(problem: PlanningProblem) -> str:
    a = solve(problem, backend="z3")
    b = solve(problem, backend="cadical")
    assert type(a) is type(b), (a, b)
    if isinstance(a, Solution):
        assert isinstance(b, Solution)
        assert (b.plan, b.value, b.optimal) == (a.plan, a.value, a.optimal)
        return "solution"
    assert isinstance(a, Infeasible) and isinstance(b, Infeasible)
    if a.conflict == b.conflict:
        return "same conflict"
    # another unsat core is as good an answer: both must be real conflicts
    assert _real_conflict(problem, a.conflict), a.conflict
    assert _real_conflict(problem, b.conflict), b.conflict
    return "other conflict"


@pytest.mark.parametrize("objective", ["makespan", "energy"])
def test_solve_gives_the_same_answers_on_both_back_ends(objective: str) -> None:
    kinds: dict[str, int] = {}
    for seed in range(250):
        problem = random_problem(seed, objective)
        try:
            kind = _same_answer(problem)
        except AssertionError as exc:
            raise AssertionError(f"random_problem({seed}, {objective!r}): {exc}") from exc
        kinds[kind] = kinds.get(kind, 0) + 1
    assert kinds.get("solution", 0) >= 100, kinds
    assert kinds.get("same conflict", 0) + kinds.get("other conflict", 0) >= 10, kinds


@pytest.mark.parametrize("objective", ["makespan", "energy"])
def test_optimal_plans_are_the_same_on_both_back_ends(objective: str) -> None:
    listed = 0
    rng = random.Random(objective)
    for seed in range(150):
        problem = random_problem(seed, objective)
        fold = frozenset()
        if rng.random() < 0.3:
            names = problem.mission.agent_names
            fold = frozenset(rng.sample(names, rng.randint(1, len(names))))
        a = optimal_plans(problem, limit=60, fold=fold, backend="z3")
        b = optimal_plans(problem, limit=60, fold=fold, backend="cadical")
        assert type(a) is type(b), (seed, a, b)
        if isinstance(a, OptimalPlans):
            assert b == a, f"random_problem({seed}, {objective!r}), fold {sorted(fold)}"
            listed += len(a.plans) > 1
    assert listed >= 20


# -- a shared part of the planner suite, again on CaDiCaL -------------------------------------


@settings(SETTINGS, max_examples=150)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_cadical_agrees_with_brute_force(seed: int, objective: str) -> None:
    with solver_env("cadical"):
        brute_suite._check_against_brute_force(random_problem(seed, objective))


@settings(SETTINGS, max_examples=100)
@given(SEEDS, st.sampled_from(["makespan", "energy"]))
def test_cadical_plan_is_first_in_the_canonical_order(seed: int, objective: str) -> None:
    with solver_env("cadical"):
        canonical_suite._check_canonical(random_problem(seed, objective))


def test_cadical_lists_the_brute_force_optima() -> None:
    with solver_env("cadical"):
        for seed in range(60):
            for objective in ("makespan", "energy"):
                alt_suite._check(random_problem(seed, objective))
