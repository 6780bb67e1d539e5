"""The conflict of an infeasible problem is canonical: a function of the problem alone.

- :func:`syncguard.planner.conflict.preferred_conflict` (QuickXplain) against a brute force on
  random monotone checks ("inconsistent iff the group contains one of these minimal
  conflicts", ≤ 10 items): its answer is the preferred conflict, characterized three ways that
  the brute force checks agree — the inconsistent set of least weight ``Σ 2^i``; the least
  inconsistent set by its indices sorted in decreasing order, compared lexicographically (a
  proper prefix first); the greedy choice of the least possible largest index, then the least
  second largest, … — and it is a minimal conflict.
- The solver's cores only spare checks: with adversarial cores (any conflict inside the group)
  the answer is the same as without them, with no more checks.
- 𝒪 names the same conflict on z3 and CaDiCaL, with and without the core shortcut, and it is
  the brute-force preferred conflict of the groups, on every infeasible planning call of the
  test scenarios' checks and on random tiny problems.
- A problem with two disjoint conflicts gets the preferred one.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Collection, Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from syncguard.encodings import Unrolling, Z3Session
from syncguard.model import Agent, AgentState, AtRegion, Graph, Mission, TaskSite
from syncguard.model.constraints import FrozenPrefix, PlanningProblem, SyncRequirement
from syncguard.planner import Infeasible, Unknown, oracle, solve
from syncguard.planner import cache as planner_cache
from syncguard.planner.conflict import Known, Undecided, preferred_conflict, remembering
from syncguard.scenario import load_scenario
from syncguard.verifier import check
from test_planner_bruteforce import random_problem

ROOT = Path(__file__).resolve().parent.parent
BACKENDS = ("z3", "cadical")

# -- the characterization, by brute force ---------------------------------------------------

Family = list[frozenset[int]]


def inconsistent(family: Family, group: Collection[int]) -> bool:
    s = frozenset(group)
    return any(c <= s for c in family)


def subsets(n: int) -> Iterator[frozenset[int]]:
    return (frozenset(c) for k in range(n + 1) for c in itertools.combinations(range(n), k))


def least_weight(n: int, bad: Callable[[frozenset[int]], bool]) -> frozenset[int] | None:
    """The inconsistent subset of ``range(n)`` of least ``Σ 2^i``: a bit mask is its weight, so
    the first inconsistent mask counting up."""
    for mask in range(2**n):
        s = frozenset(i for i in range(n) if mask >> i & 1)
        if bad(s):
            return s
    return None


def least_reversed_lex(n: int, bad: Callable[[frozenset[int]], bool]) -> frozenset[int] | None:
    """The inconsistent subset whose indices, sorted decreasingly, are lexicographically least
    (Python's list order: a proper prefix comes first)."""
    found = [s for s in subsets(n) if bad(s)]
    return min(found, key=lambda s: sorted(s, reverse=True)) if found else None


def greedy(n: int, bad: Callable[[frozenset[int]], bool]) -> frozenset[int] | None:
    """The least possible largest index, then the least second largest, and so on."""
    if not bad(frozenset(range(n))):
        return None
    chosen: set[int] = set()
    while not bad(frozenset(chosen)):
        k = next(k for k in range(n) if bad(frozenset(range(k + 1)) | chosen))
        chosen.add(k)
    return frozenset(chosen)


@st.composite
def families(draw: st.DrawFn) -> tuple[int, Family]:
    """``n ≤ 10`` items and up to five conflicts over them (the empty one, rarely)."""
    n = draw(st.integers(0, 10))
    items = st.frozensets(st.integers(0, n - 1), min_size=1, max_size=min(n, 4)) if n else None
    family: Family = draw(st.lists(items, max_size=5)) if items is not None else []
    if draw(st.integers(0, 19)) == 0:
        family.append(frozenset())
    return n, family


NAMES = [f"c{i}" for i in range(10)]  # items of another type than their indices


def counted(family: Family) -> tuple[Callable[[tuple[str, ...]], bool], list[tuple[str, ...]]]:
    asked: list[tuple[str, ...]] = []

    def is_consistent(group: tuple[str, ...]) -> bool:
        asked.append(group)
        return not inconsistent(family, [NAMES.index(x) for x in group])

    return is_consistent, asked


@settings(max_examples=500, deadline=None, database=None, derandomize=True)
@given(families())
def test_quickxplain_finds_the_preferred_conflict(case: tuple[int, Family]) -> None:
    n, family = case

    def bad(s: frozenset[int]) -> bool:
        return inconsistent(family, s)

    expected = least_weight(n, bad)
    # the characterization: three definitions, one set
    assert least_reversed_lex(n, bad) == expected
    assert greedy(n, bad) == expected
    is_consistent, asked = counted(family)
    got = preferred_conflict(NAMES[:n], is_consistent)
    if expected is None:
        assert got is None
        return
    assert got is not None
    assert got == tuple(NAMES[i] for i in sorted(expected))  # in the items' order
    conflict = {NAMES.index(x) for x in got}
    assert bad(frozenset(conflict))
    assert all(not bad(frozenset(conflict - {x})) for x in conflict)  # minimal
    assert all(list(q) == sorted(q, key=NAMES.index) for q in asked)  # asked in order


@settings(max_examples=300, deadline=None, database=None, derandomize=True)
@given(families(), st.randoms(use_true_random=False))
def test_cores_only_spare_checks(case: tuple[int, Family], rng: random.Random) -> None:
    """Whatever conflict inside the group the "solver" returns as its core, the answer is
    plain QuickXplain's, with at most as many checks."""
    n, family = case
    plain, plain_asked = counted(family)
    expected = preferred_conflict(NAMES[:n], plain)
    asked: list[tuple[str, ...]] = []

    def check_with_core(group: tuple[str, ...]) -> tuple[bool, tuple[str, ...]]:
        asked.append(group)
        idx = frozenset(NAMES.index(x) for x in group)
        inside = [c for c in family if c <= idx]
        if not inside:
            return True, ()
        core = set(rng.choice(inside))
        core |= {i for i in idx if rng.random() < 0.3}  # not necessarily minimal
        return False, tuple(NAMES[i] for i in sorted(core))

    known: Known[str] = Known()
    assert preferred_conflict(NAMES[:n], remembering(check_with_core, known)) == expected
    assert len(asked) <= len(plain_asked)


def test_an_unknown_answer_is_never_a_conflict() -> None:
    family = [frozenset({1, 3})]

    def is_consistent(group: tuple[str, ...]) -> bool | None:
        if group == ("c0", "c1"):
            return None
        return not inconsistent(family, [NAMES.index(x) for x in group])

    with pytest.raises(Undecided):
        preferred_conflict(NAMES[:4], is_consistent)
    with pytest.raises(ValueError, match="duplicate"):
        preferred_conflict(["a", "a"], is_consistent)


def test_known_facts_are_implications_only() -> None:
    known: Known[str] = Known()
    known.add_conflict({"a", "b"})
    known.add_consistent({"c", "d", "e"})
    assert known.implied({"a", "b", "c"}) is False
    assert known.implied({"d", "e"}) is True
    assert known.implied({"a", "c"}) is None
    # a core that is not part of the group is not trusted
    is_consistent = remembering(lambda group: (False, ("z",)), known)
    assert is_consistent(("x",)) is False
    assert known.implied({"x", "y"}) is False and known.implied({"z"}) is None


# -- 𝒪's conflicts on real problems ---------------------------------------------------------

SCENARIOS = (
    "case_studies/fig2_demo/scenario.yaml",
    "tests/data/examples/e1_line_depot.yaml",
    "tests/data/examples/e2_rendezvous_alg1.yaml",
    "tests/data/examples/e3_no_energy.yaml",
    "tests/data/examples/design_fig2_demo.yaml",
    "docs/examples/first_mission.yaml",
    *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests/data/verifier").glob("*.yaml")),
)


@pytest.fixture(scope="module")
def infeasible_calls() -> list[PlanningProblem]:
    """Every problem 𝒪 finds infeasible while the checks of :data:`SCENARIOS` run (the golden
    outputs' scenarios and the verifier's test scenarios; the road case study has none), and
    those among the first random tiny problems."""
    found: dict[PlanningProblem, None] = {}
    explain = oracle._explain

    def spy(problem: PlanningProblem, *args: object) -> Infeasible | Unknown:
        found[problem] = None
        return explain(problem, *args)  # type: ignore[arg-type]

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(oracle, "_explain", spy)
        # answers cached by earlier tests of this process would hide their calls
        mp.setattr(planner_cache, "_ANSWERS", {})
        mp.setattr(planner_cache, "_OPTIMAL", {})
        for path in SCENARIOS:
            scenario = load_scenario(ROOT / path)
            for entry in scenario.checks:
                check(scenario, entry.spec)
        scenario_calls = len(found)
        for seed in range(120):
            solve(random_problem(seed))
    assert scenario_calls >= 30 and len(found) >= 80, (scenario_calls, len(found))
    return list(found)


def guards_by_label(unrolling: Unrolling) -> dict[str, str]:
    return {group.label: guard for guard, group in unrolling.groups.items()}


def brute_force_preferred(problem: PlanningProblem) -> tuple[str, ...]:
    """The preferred conflict of the problem's groups (sites, Φ, Ψ) by the least weight,
    with z3 checking subsets of guards of the unpinned encoding."""
    u = Unrolling(problem, pin_frozen=False).build()
    guards = (*u.site_guards, *u.frozen_guards, *u.sync_guards)
    session = Z3Session(u.text)

    def bad(s: frozenset[int]) -> bool:
        return session.check(tuple(guards[i] for i in sorted(s))).status == "unsat"

    least = least_weight(len(guards), bad)
    assert least is not None
    return tuple(u.groups[guards[i]].label for i in sorted(least))


def plain_quickxplain(
    check: Callable[[tuple[str, ...]], tuple[bool | None, Collection[str]]],
    known: object = None,
) -> Callable[[tuple[str, ...]], bool | None]:
    """:func:`remembering` without the shortcut: every check asks the solver."""
    return lambda group: check(group)[0]


def test_every_infeasible_call_has_one_conflict_on_both_back_ends(
    infeasible_calls: list[PlanningProblem], monkeypatch: pytest.MonkeyPatch
) -> None:
    for problem in infeasible_calls:
        answers = {}
        for backend in BACKENDS:
            result = solve(problem, backend=backend)
            assert isinstance(result, Infeasible), (backend, result)
            answers[backend] = (result.conflict, result.explanation(problem))
        assert answers["cadical"] == answers["z3"], problem
        conflict = answers["z3"][0]
        assert conflict == brute_force_preferred(problem), problem
    # the core shortcut changes nothing
    monkeypatch.setattr(oracle, "remembering", plain_quickxplain)
    for problem in infeasible_calls:
        for backend in BACKENDS:
            result = solve(problem, backend=backend)
            assert isinstance(result, Infeasible)
            assert result.conflict == brute_force_preferred(problem), (backend, problem)


def test_an_unknown_answer_during_the_explanation_is_unknown(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A check without an answer (a budget) gives :class:`Unknown`, never an unproven
    conflict."""
    problem = two_conflicts()

    def second_unknown(
        check: Callable[[tuple[str, ...]], tuple[bool | None, Collection[str]]],
        known: object = None,
    ) -> Callable[[tuple[str, ...]], bool | None]:
        calls = iter(range(1000))
        return lambda group: None if next(calls) == 1 else check(group)[0]

    monkeypatch.setattr(oracle, "remembering", second_unknown)
    assert isinstance(solve(problem), Unknown)


# -- two disjoint conflicts -----------------------------------------------------------------

LINE = ("n0", "n1", "n2", "n3", "n4", "n5", "n6")
DEPOT = frozenset({"n0"})


def two_conflicts() -> PlanningProblem:
    """On the line n0–n6 with horizon 4, U (uav) and V (ugv) at the depot n0. Two disjoint
    conflicts: V's site ``near`` (n3) and V's sync at the depot at step 4 (3 hops out, 3 back);
    U's site ``far`` (n4, exactly 4 hops) and U's frozen prefix (waiting at n0 to step 1). The
    groups in order: ``near`` 0, ``far`` 1, Φ_U 2, Ψ_V 3 — the preferred conflict is {far, Φ_U}
    (largest index 2 < 3), though the other contains the first group."""
    g = Graph(LINE, tuple(itertools.pairwise(LINE)), {}, {"depot": DEPOT})
    team = (Agent("U", "uav", "n0", frozenset(LINE)), Agent("V", "ugv", "n0", frozenset(LINE)))
    rules = {a.name: (AtRegion("depot", DEPOT),) for a in team}
    sites = (
        TaskSite("near", frozenset({"n3"}), frozenset({"ugv"})),
        TaskSite("far", frozenset({"n4"}), frozenset({"uav"})),
    )
    m = Mission("line", 4, g, team, rules, sites)
    hold = FrozenPrefix("U", 0, (AgentState("n0"), AgentState("n0")))
    return PlanningProblem(m, 0, m.initial_state(), sites, (hold,), (SyncRequirement("V", 4),))


@pytest.mark.parametrize("backend", BACKENDS)
def test_of_two_disjoint_conflicts_the_preferred_one(backend: str) -> None:
    problem = two_conflicts()
    u = Unrolling(problem, pin_frozen=False).build()
    by_label = guards_by_label(u)
    session = Z3Session(u.text)
    # both pairs are conflicts, each group alone is not
    sync_label = u.groups[u.sync_guards[0]].label
    frozen_label = u.groups[u.frozen_guards[0]].label
    for a, b in (("site near", sync_label), ("site far", frozen_label)):
        assert session.check((by_label[a], by_label[b])).status == "unsat"
        assert session.check((by_label[a],)).status == "sat"
        assert session.check((by_label[b],)).status == "sat"
    result = solve(problem, backend=backend)
    assert isinstance(result, Infeasible)
    assert result.conflict == ("site far", frozen_label)
    assert result.explanation(problem) == (
        "no plan from step 0 within horizon 4: conflict between site far and U's frozen prefix "
        "to step 1"
    )
