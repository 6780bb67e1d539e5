"""The two reductions of ``plans: every-optimal`` (docs/semantics.md, "The plan quantifier") change
no verdict: with them and without them, the same status on random tiny scenarios.

- *merging*: a state equivalent to one already explored (the same run state, the same judged part
  of the records) is not explored again (``syncguard.verifier.search.merge_key``);
- *folding*: optimal plans that differ only in the parts of free agents (always in sync, never
  disturbed, named by no sync rule) after the next step are one choice, unfolded again when a
  replan fails (``syncguard.planner.cache.free_tail_agents``).

Turned off here by replacing the functions that define them (every state its own key; no free
agent). A further test keeps :func:`merge_key` complete: what the executor reads of every field
of a run state is part of it (the aborts and the records aside: the records' part is
``judged_part``), and what it no longer reads is not.
"""

from __future__ import annotations

import dataclasses
import importlib
import itertools
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))

from syncguard.executor import Abort, ExecState, Executor
from syncguard.model import DisturbanceEvent
from syncguard.planner import CachingPlanner
from syncguard.planner.cache import free_tail_agents
from syncguard.scenario import load_scenario
from syncguard.verifier import PropertySpec, check, replay, search
from test_verifier_differential import draw_scenario

check_module = importlib.import_module("syncguard.verifier.check")  # the module, not check()
recoverability = importlib.import_module("syncguard.verifier.recoverability")

ROOT = Path(__file__).resolve().parent.parent
_counter = itertools.count()


def _unique_key(mission: object, spec: object, state: ExecState) -> object:
    return next(_counter)  # never equal: nothing merges


def _verdicts(drawn: object, reduced: bool) -> list[str]:
    out = []
    with pytest.MonkeyPatch.context() as m:
        if not reduced:
            m.setattr(search, "merge_key", _unique_key)
            m.setattr(recoverability, "merge_key", _unique_key)
            m.setattr(check_module, "free_tail_agents", _none)
        for spec in drawn.specs:  # type: ignore[attr-defined]
            verdict = check(
                drawn.scenario,  # type: ignore[attr-defined]
                PropertySpec(
                    spec.name,
                    spec.agent,
                    spec.from_step,
                    spec.assume,
                    spec.max_steps,
                    spec.until_sync,
                    plans="every-optimal",
                ),
                budget_seconds=60,
            )
            if verdict.status == "violated":
                assert verdict.trace is not None
                confirmed = replay(verdict.trace, drawn.scenario.mission)  # type: ignore[attr-defined]
                assert confirmed.confirmed, confirmed.problems
            out.append(verdict.status)
    return out


def _none(mission: object) -> frozenset[str]:
    return frozenset()


SETTINGS = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
    ],
)


@SETTINGS
@given(st.data())
def test_reductions_change_no_verdict(data: st.DataObject) -> None:
    drawn = draw_scenario(data, horizons=(2, 3, 3), max_agents=3)
    with_reductions = _verdicts(drawn, reduced=True)
    without = _verdicts(drawn, reduced=False)
    decided = [
        (a, b) for a, b in zip(with_reductions, without, strict=True) if "unknown" not in (a, b)
    ]
    assert all(a == b for a, b in decided), (with_reductions, without)


def test_merge_key_reads_what_the_executor_reads_of_a_run_state() -> None:
    read = {
        "step",
        "realized",  # the last joint state
        "eigen",
        "beliefs",
        "plan",
        "lost",
        "last_sync",
        "visits",  # those since each agent's last sync (its next upload)
        "confirmed",
        "events",  # how many
        "finished",
    }
    unread = {"aborts", "records"}  # the outcome's and the trace's; records: judged_part
    assert {f.name for f in dataclasses.fields(ExecState)} == read | unread
    sc = load_scenario(ROOT / "tests/data/examples/e1_line_depot.yaml")
    executor = Executor(sc.mission, CachingPlanner(sc.mission))
    root = executor.init()
    spec = PropertySpec("sync", agent="U", plans="every-optimal")

    def key(state: ExecState) -> object:
        return search.merge_key(sc.mission, spec, state)

    after_sync = {"visits": (*root.visits, (1, "U", "east"))}  # U last synced at step 0
    for name in read:  # a change of what is read of any field changes the key
        value = after_sync.get(name, _other(getattr(root, name)))
        assert key(dataclasses.replace(root, **{name: value})) != key(root), name
    one = executor.step(root)
    event = DisturbanceEvent(1, "U", None, 0)
    unchanged = {  # what nothing reads any more: the key stays
        "aborts": (Abort(1, "U", "lost"),),
        "realized": (_other(one.realized[0]), one.realized[-1]),
        "visits": (*one.visits, (0, "U", "east")),  # before U's last sync
        "events": (dataclasses.replace(event, to="n0"),),
    }
    base = dataclasses.replace(one, events=(event,))
    for name, value in unchanged.items():
        assert key(dataclasses.replace(base, **{name: value})) == key(base), name


def _other(value: object) -> object:
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, frozenset):
        return value | {"x"}
    if isinstance(value, tuple):
        return (*value, None)
    return None


def test_the_fig2_ugv_is_a_free_agent_and_the_uavs_are_not() -> None:
    fig2 = load_scenario(ROOT / "case_studies/fig2_demo/scenario.yaml").mission
    assert free_tail_agents(fig2) == frozenset({"G"})  # its `with: G` clauses are redundant
    e1 = load_scenario(ROOT / "tests/data/examples/e1_line_depot.yaml").mission
    assert free_tail_agents(e1) == frozenset()  # U has a sync rule
