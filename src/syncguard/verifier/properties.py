"""The paper's guarantees as properties of one run (docs/design.md §5).

A property is judged on a run's records, step by step, so the search can stop a branch as
soon as the verdict of every extension is known: :func:`judge` returns ``PENDING`` until then.

Readings (docs/semantics.md): ``k*_i``, ``k'_i``, ``X̂'`` and ``i_max`` come from the plan
made at ``from`` *in that run*; ``Ξ_from`` is the planner's working set at ``from``; a
*disturbance* is what the paper's Definition 7 calls one — any realized state off its eigen
plan (an envelope event, or a state a partner's absence left short of energy); a disturbance
at ``κ`` is ``n``-step recoverable when Algorithm 2 rejoins within ``n`` steps (least
``n* ≤ n``); conclusions are read literally, at exactly the step they name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Literal

from syncguard.executor import StepRecord
from syncguard.model import JointPlan, Mission, next_sync_step
from syncguard.model.mission import Algorithm
from syncguard.model.properties import PropertySpec

RunJudgement = Literal["pending", "excluded", "vacuous", "satisfied", "counterexample"]
"""What one run says of a property: not yet known, the hypothesis excludes the run, the
conclusion speaks of nothing in it, the conclusion is met, or the run is a counterexample.
(``holds`` and ``violated``, the verdict statuses, speak of every run of the bound.)"""


@dataclass(frozen=True)
class Judgement:
    """The state of one run with respect to a property."""

    kind: RunJudgement
    reason: str = ""
    step: int | None = None
    agent: str | None = None
    decided_at: int | None = None


PENDING = Judgement("pending")


def planned_by(mission: Mission, algorithm: Algorithm | None) -> Mission:
    """``mission`` planned by ``algorithm`` (a property may name its own planner: see
    :attr:`PropertySpec.algorithm`; ``None`` keeps the scenario's)."""
    if algorithm is None or mission.planner.algorithm == algorithm:
        return mission
    return replace(mission, planner=replace(mission.planner, algorithm=algorithm))


def next_sync(mission: Mission, plan: JointPlan, agent: str, after: int) -> int | None:
    """``k*_i``: the first step after ``after`` at which ``plan`` is in ``X^i_sync``."""
    return next_sync_step(mission, plan, agent, after)


def last_site_step(
    mission: Mission, plan: JointPlan, agent: str, first: int, last: int, sites: tuple[str, ...]
) -> tuple[int, str] | None:
    """``(k'_i, X̂')``: the last step in ``[first, last]`` at which ``plan`` puts ``agent`` on a
    site of ``sites`` (an allowed kind), and that site (the first listed on a tie). A
    collaborative site (count k > 1) counts only at a step where the plan has k allowed
    agents on it, ``agent`` among them."""
    spec = mission.agent(agent)
    for k in range(last, first - 1, -1):
        node = plan.project(agent).at(k).node
        for site_id in sites:
            site = mission.site(site_id)
            if site.satisfied_by(spec.kind, node) and (
                site.count == 1
                or site.satisfied_at(
                    (a.kind, x.node) for a, x in zip(mission.agents, plan.at(k), strict=True)
                )
            ):
                return k, site_id
    return None


def disturbances_between(
    records: Sequence[StepRecord], first: int, last: int, agent: str | None
) -> list[tuple[int, str, int | None]]:
    """``(κ, agent, n*)`` for every disturbance (state off its eigen plan) at ``κ ∈
    [first, last]`` — ``n*`` is ``None`` when it is unrecoverable — of ``agent`` (or anyone)."""
    out: list[tuple[int, str, int | None]] = []
    for k in range(max(first, 1), min(last, len(records) - 1) + 1):
        rec = records[k]
        for r in rec.recoveries:
            if agent is None or r.agent == agent:
                out.append((k, r.agent, r.n_star))
        for a in rec.unrecoverable:
            if agent is None or a == agent:
                out.append((k, a, None))
        for abort in rec.lost:
            known = abort.agent is not None and abort.agent not in rec.unrecoverable
            if known and (agent is None or abort.agent == agent):
                assert abort.agent is not None
                out.append((k, abort.agent, None))  # lost at κ: no recovery exists
    return out


def _recoverable_until(
    records: Sequence[StepRecord], first: int, target: int, agent: str | None
) -> tuple[int, str, int | None] | None:
    """The first disturbance at ``κ ∈ [first, target]`` (among the steps recorded so far) that
    is not ``(target − κ)``-step recoverable, or ``None`` if all are."""
    for k, a, n in disturbances_between(records, first, target, agent):
        if n is None or n > target - k:
            return k, a, n
    return None


def _excluded(found: tuple[int, str, int | None], target: int, what: str) -> Judgement:
    k, a, n = found
    how = "unrecoverable" if n is None else f"needs n* = {n} > {target - k}"
    return Judgement("excluded", f"hypothesis fails: {a}'s disturbance at step {k} {how} ({what})")


def _out_at(records: Sequence[StepRecord], step: int) -> set[str]:
    """Agents that take no part at ``step``: lost before it, or lost at it before it could
    satisfy a site (sub-steps 1–2). An agent lost only for want of a new plan (sub-step 6)
    was in sync at that step, uploaded, and did satisfy (docs/semantics.md)."""
    out = {a.agent for r in records[:step] for a in r.lost if a.agent}
    rec = records[step]
    out |= {a.agent for a in rec.lost if a.agent and a.agent not in rec.synced}
    return out


def _lost_at(records: Sequence[StepRecord], agent: str, step: int) -> bool:
    return agent in _out_at(records, step)


def _visited(
    mission: Mission, records: Sequence[StepRecord], site_id: str, first: int
) -> int | None:
    """First step ``>= first`` at which a (not lost) allowed agent's realized node is on the
    site (for a collaborative site: as many such agents as its count, at that one step)."""
    site = mission.site(site_id)
    for r in records[first:]:
        out = _out_at(records, r.step)
        if site.satisfied_at(
            (agent.kind, x.node)
            for agent, x in zip(mission.agents, r.realized, strict=True)
            if agent.name not in out
        ):
            return r.step
    return None


def judge(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], *, final: bool
) -> Judgement:
    """Judge a run (``records`` from step 0 to the last executed step) for ``spec``.

    Returns ``PENDING`` while later steps could still change the judgement; ``final`` says the
    run is over (the horizon, or the run ended).
    """
    f = spec.from_step
    if len(records) <= f:
        return Judgement("vacuous", f"the run ended before step {f}") if final else PENDING
    base = records[f]
    plan = base.plan
    if plan is None:
        return Judgement("vacuous", f"no plan was made at step {f}")
    if spec.name == "theorem1":
        return _judge_theorem(mission, spec, records, final, plan)
    if spec.name == "theorem2":
        return _judge_theorem(mission, spec, records, final, plan)
    if spec.name == "sync":
        return _judge_sync(mission, spec, records, plan)
    if spec.name == "satisfaction":
        return _judge_satisfaction(mission, spec, records, plan)
    raise ValueError(f"property {spec.name!r} is not judged per run")


def _judge_sync(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], plan: JointPlan
) -> Judgement:
    f = spec.from_step
    agent = spec.agent
    assert agent is not None
    k_star = next_sync(mission, plan, agent, f)
    if k_star is None:
        return Judgement(
            "vacuous",
            f"k*_{agent} does not exist: the plan made at step {f} "
            f"never puts {agent} in sync after step {f}",
        )
    if spec.hypothesis:
        found = _recoverable_until(records, f, k_star, None)
        if found is not None:
            return _excluded(found, k_star, f"Lemma 1, k* = {k_star}")
    if len(records) <= k_star:
        return PENDING
    if agent in records[k_star].synced:
        return Judgement("satisfied", decided_at=k_star)
    where = records[k_star].realized[mission.index(agent)]
    return Judgement(
        "counterexample",
        f"{agent} is not in sync at k* = {k_star} (it is at {where})",
        step=k_star,
        agent=agent,
        decided_at=k_star,
    )


def _judge_satisfaction(
    mission: Mission, spec: PropertySpec, records: Sequence[StepRecord], plan: JointPlan
) -> Judgement:
    f = spec.from_step
    agent = spec.agent
    assert agent is not None
    k_star = next_sync(mission, plan, agent, f)
    if k_star is None:
        return Judgement("vacuous", f"k*_{agent} does not exist in the plan made at step {f}")
    found_site = last_site_step(mission, plan, agent, f, k_star, records[f].working_set)
    if found_site is None:
        return Judgement(
            "vacuous",
            f"k'_{agent} does not exist: no site of Ξ_{f} on {agent}'s plan in [{f}, {k_star}]",
        )
    k_prime, site_id = found_site
    if spec.hypothesis:
        found = _recoverable_until(records, f, k_prime, agent)
        if found is not None:
            return _excluded(found, k_prime, f"Lemma 2, k' = {k_prime}")
    if len(records) <= k_prime:
        return PENDING
    x = records[k_prime].realized[mission.index(agent)]
    spec_a = mission.agent(agent)
    site = mission.site(site_id)
    if not _lost_at(records, agent, k_prime) and site.satisfied_by(spec_a.kind, x.node):
        if (
            site.count == 1
            or _visited(mission, records[: k_prime + 1], site_id, k_prime) == k_prime
        ):
            return Judgement("satisfied", decided_at=k_prime)
        return Judgement(
            "counterexample",
            f"{agent} is on {site_id} at k' = {k_prime} but fewer than {site.count} agents "
            "are (a collaborative site)",
            step=k_prime,
            agent=agent,
            decided_at=k_prime,
        )
    return Judgement(
        "counterexample",
        f"{agent} does not satisfy {site_id} at k' = {k_prime} (it is at {x})",
        step=k_prime,
        agent=agent,
        decided_at=k_prime,
    )


def theorem2_target(
    mission: Mission, plan: JointPlan, f: int, sites: tuple[str, ...]
) -> tuple[str, int, int] | None:
    """``(i_max, k*_{i_max}, k'_max)`` of Theorem 2 for the plan made at ``f`` (ties go to the
    agent listed first), or ``None`` if no agent has a ``k'_i``."""
    best: tuple[str, int, int] | None = None
    for agent in mission.agent_names:
        k_star = next_sync(mission, plan, agent, f)
        if k_star is None:
            continue
        found = last_site_step(mission, plan, agent, f, k_star, sites)
        if found is None:
            continue
        if best is None or found[0] > best[2]:
            best = (agent, k_star, found[0])
    return best


def plan_facts(
    mission: Mission, spec: PropertySpec, plan: JointPlan | None, sites: tuple[str, ...]
) -> object:
    """What :func:`judge` reads from the plan made at ``from`` (``sites`` being ``Ξ_from``):
    ``k*`` of the property's agent, ``(k', X̂')``, ``(i_max, k*, k')``. Two runs that agree on
    these, and on the rest :func:`judged_part` keeps, are judged alike whatever else their
    plans say (the search merges them)."""
    if plan is None:
        return None
    f = spec.from_step
    if spec.name in ("sync", "satisfaction"):
        agent = spec.agent
        assert agent is not None
        k_star = next_sync(mission, plan, agent, f)
        if spec.name == "sync" or k_star is None:
            return k_star
        return k_star, last_site_step(mission, plan, agent, f, k_star, sites)
    if spec.name == "theorem2":
        return theorem2_target(mission, plan, f, sites)
    return ()


def judged_part(mission: Mission, spec: PropertySpec, records: Sequence[StepRecord]) -> object:
    """What :func:`judge` reads of ``records`` once the run goes on from a step it leaves
    pending: the plan facts at ``from`` (:func:`plan_facts`; whether there is a plan) and
    ``Ξ_from``, and for the theorems the sites of ``Ξ_from`` visited so far. Nothing before
    ``from`` (the conclusions and hypotheses speak of ``[from, H]``; who is lost is the run
    state's, which the caller keys on). Of the steps since ``from`` nothing else: a pending
    judgement has found every disturbance so far recoverable within its bound, and the
    steps a conclusion names (``k*``, ``k'``) are still to come. With the number of records
    (the step), this and the run state decide every later judgement; a judgement already
    made (not pending) is the caller's to compare."""
    f = spec.from_step
    if len(records) <= f:
        return None
    base = records[f]
    facts = plan_facts(mission, spec, base.plan, base.working_set)
    visited = None
    if spec.name in ("theorem1", "theorem2"):
        visited = _visited_sites(mission, records, base.working_set, f)
    return base.plan is None, facts, base.working_set, visited


def _visited_sites(
    mission: Mission, records: Sequence[StepRecord], sites: tuple[str, ...], first: int
) -> tuple[str, ...]:
    """The sites of ``sites`` that :func:`_visited` finds visited at a step ``>= first``, in
    one pass over ``records``."""
    left = [mission.site(s) for s in sites]
    done: set[str] = set()
    lost_before: set[str] = set()
    for r in records:
        if r.step >= first and len(done) < len(left):
            out = lost_before | {a.agent for a in r.lost if a.agent and a.agent not in r.synced}
            here = [
                (agent.kind, x.node)
                for agent, x in zip(mission.agents, r.realized, strict=True)
                if agent.name not in out
            ]
            done.update(s.id for s in left if s.satisfied_at(here))
        lost_before.update(a.agent for a in r.lost if a.agent)
    return tuple(s for s in sites if s in done)


def _judge_theorem(
    mission: Mission,
    spec: PropertySpec,
    records: Sequence[StepRecord],
    final: bool,
    plan: JointPlan,
) -> Judgement:
    f = spec.from_step
    sites = records[f].working_set
    if spec.name == "theorem1" and spec.hypothesis and mission.updates_after(f):
        return Judgement("vacuous", f"the scenario updates its tasks after step {f}")
    if spec.name == "theorem2" and spec.hypothesis:
        if mission.additions_after(f):
            return Judgement("vacuous", f"condition 1 fails: sites are added after step {f}")
        target = theorem2_target(mission, plan, f, sites)
        if target is None:
            return Judgement("vacuous", "i_max does not exist: no agent has a k'_i")
        i_max, k_star, k_prime = target
        for bound, what in ((k_star, "condition 2"), (k_prime, "condition 3")):
            found = _recoverable_until(records, f, bound, i_max)
            if found is not None:
                return _excluded(found, bound, f"Theorem 2 {what}, i_max = {i_max}")
        pending_hyp = len(records) - 1 < max(k_star, k_prime) and not final
    else:
        pending_hyp = False
    missing = [s for s in sites if _visited(mission, records, s, f) is None]
    if not missing and not pending_hyp:
        return Judgement("satisfied", decided_at=len(records) - 1)
    if not final:
        return PENDING
    if not missing:
        return Judgement("satisfied", decided_at=len(records) - 1)
    return Judgement(
        "counterexample",
        f"the realized trajectory after step {f} leaves {', '.join(missing)} of Ξ_{f} "
        f"unvisited by the horizon {mission.horizon}",
        step=len(records) - 1,
        decided_at=len(records) - 1,
    )
