"""Replay abstract trajectories of the road mission in continuous energy (joules).

The abstraction rounds energy spent up and energy gained down (``build.derive``); this module
is the other side of that claim: it takes the node sequences of an abstract plan (or of a
run's realized trajectory) and recomputes every agent's energy with the real physics:

- a move costs ``P(v)·Δt`` with ``v = cell / Δt`` (the paper's power curves);
- a plain wait costs ``P(0)·Δt`` (a UAV hovers; a UGV idles);
- a UAV's wait at a recharge location — a depot, or its coalition's UGV at its node at both
  ends of the step — charges it along the real, level-dependent curve: constant power
  ``η·P_c`` below the taper state of charge, then linearly tapering to 0 at a full battery,
  integrated exactly over the step (so the battery saturates at the full 287.7 kJ, not at the
  abstraction's usable 80 %). Charging on a UGV (not at a depot) draws ``gain / η`` from that
  UGV's battery.

Nothing here uses the model's transition functions: the replay is an independent check.
:func:`violations` states the conservativeness claim: the continuous energy never goes below
zero and is never below the abstract energy × quantum.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from case_studies.uav_ugv_road.build import (
    RoadMissionParams,
    derive,
    layout,
    uav_power_w,
    ugv_power_w,
)
from syncguard.executor import Run
from syncguard.model import JointPlan, JointState

Traces = dict[str, tuple[float, ...]]
"""Agent name → continuous energy (J) at each step of the replayed trajectory."""

TOLERANCE_J = 1e-6


def charge_gain_j(level_j: float, p: RoadMissionParams) -> float:
    """Stored energy gained by a UAV charging for one step ``Δt`` from ``level_j``.

    ``de/dt = η·P_c`` while ``e < s_T·B``, then ``η·P_c·(B − e) / ((1 − s_T)·B)``: constant
    power up to the taper, then an exponential approach to the full battery ``B``.
    """
    battery = p.uav_battery_j
    power = p.uav_charge_power_w * p.uav_charge_efficiency
    taper = p.uav_taper_soc * battery
    e, t = level_j, p.dt_s
    if e < taper:
        t_const = (taper - e) / power
        if t_const >= t:
            return power * t
        e, t = taper, t - t_const
    if e >= battery:
        return 0.0
    k = power / ((1.0 - p.uav_taper_soc) * battery)
    e_end = battery - (battery - e) * math.exp(-k * t)
    return e_end - level_j


def full_battery(agents: Sequence[str], p: RoadMissionParams) -> dict[str, float]:
    """Every agent starts with its physical battery full (the scenario's ``initial = C``)."""
    lay = layout(p)
    return {a: p.uav_battery_j if a in lay.uavs else p.ugv_battery_j for a in agents}


def tight_start(agents: Sequence[str], joint: JointState, p: RoadMissionParams) -> dict[str, float]:
    """Continuous start levels equal to the abstract ones × quantum (the hardest start)."""
    lay, d = layout(p), derive(p)
    out = {}
    for a, x in zip(agents, joint, strict=True):
        assert x.energy is not None
        q = d.uav.quantum_j if a in lay.uavs else d.ugv.quantum_j
        out[a] = x.energy * q
    return out


def replay_nodes(
    agents: Sequence[str],
    nodes: Sequence[Sequence[str]],
    p: RoadMissionParams | None = None,
    *,
    initial_j: Mapping[str, float] | None = None,
    intended: Mapping[int, Sequence[str]] | None = None,
    losses_j: Mapping[tuple[int, str], float] | None = None,
    lost: Mapping[str, int] | None = None,
) -> Traces:
    """Continuous energies along a joint node sequence.

    Parameters
    ----------
    agents
        Agent names (the builder's: ``G<g>`` UGVs, ``A<u>`` UAVs), in joint-state order.
    nodes
        ``nodes[j][i]``: agent ``i``'s node at the ``j``-th step of the trajectory.
    initial_j
        Start energies; default :func:`full_battery`.
    intended
        For disturbed steps ``j``: the nodes the agents were heading to. An agent whose
        intended node differs from its realized one pays (or charges) for the intended
        transition, evaluated against the others' realized nodes — the physics of the step
        it tried to take; where the wind took it is the disturbance's business.
    losses_j
        Extra energy lost at ``(j, agent)`` after the step (a gust).
    lost
        Agent → the step at which a run lost it. From then on its energy is held, as the
        executor holds a lost agent's abstract state (it is out of the mission; it neither
        spends nor charges).

    Returns
    -------
    dict
        Agent → energy at each step (the energy may go negative: that is what
        :func:`violations` looks for).
    """
    p = RoadMissionParams() if p is None else p
    lay = layout(p)
    v = p.speed_mps
    move = {"uav": uav_power_w(v) * p.dt_s, "ugv": ugv_power_w(v) * p.dt_s}
    wait = {"uav": uav_power_w(0.0) * p.dt_s, "ugv": ugv_power_w(0.0) * p.dt_s}
    kind = {a: ("uav" if a in lay.uavs else "ugv") for a in agents}
    index = {a: i for i, a in enumerate(agents)}
    depots = set(lay.depots)
    start = full_battery(agents, p) if initial_j is None else dict(initial_j)
    levels = [float(start[a]) for a in agents]
    traces: list[list[float]] = [[x] for x in levels]
    for j in range(1, len(nodes)):
        before, after = nodes[j - 1], nodes[j]
        target = list(after) if intended is None or j not in intended else list(intended[j])
        new = list(levels)
        for i, a in enumerate(agents):
            if lost is not None and a in lost and j >= lost[a]:
                continue
            here, there = before[i], target[i]
            if here != there:
                new[i] -= move[kind[a]]
                continue
            partner = lay.coalition.get(a)
            at_depot = here in depots
            on_ugv = (
                partner is not None
                and partner in index
                and before[index[partner]] == here
                and after[index[partner]] == here
            )
            partner_lost = lost is not None and partner in lost and j >= lost[partner]
            if kind[a] == "uav" and (at_depot or (on_ugv and not partner_lost)):
                gain = charge_gain_j(levels[i], p)
                new[i] += gain
                if not at_depot:
                    assert partner is not None
                    new[index[partner]] -= gain / p.uav_charge_efficiency
            else:
                new[i] -= wait[kind[a]]
        for i, a in enumerate(agents):
            if losses_j is not None and (lost is None or a not in lost or j < lost[a]):
                new[i] -= losses_j.get((j, a), 0.0)
            traces[i].append(new[i])
        levels = new
    return {a: tuple(traces[i]) for i, a in enumerate(agents)}


def replay(
    plan: JointPlan,
    p: RoadMissionParams | None = None,
    *,
    initial_j: Mapping[str, float] | None = None,
) -> Traces:
    """Continuous energies along an abstract joint plan (steps ``plan.start … plan.end``)."""
    nodes = [[x.node for x in plan.at(k)] for k in range(plan.start, plan.end + 1)]
    return replay_nodes(plan.agents, nodes, p, initial_j=initial_j)


def replay_run(run: Run, agents: Sequence[str], p: RoadMissionParams | None = None) -> Traces:
    """Continuous energies along a :class:`syncguard.executor.Run`'s realized trajectory.

    A disturbed agent pays for its intended transition, then loses the event's energy loss
    (in quanta × quantum); a lost agent's energy is held from the step it is lost; the run
    starts from full batteries. ``agents``: the mission's agent order (``mission.agent_names``).
    """
    p = RoadMissionParams() if p is None else p
    lay, d = layout(p), derive(p)
    records = run.records
    agents = list(agents)
    nodes = [[x.node for x in r.realized] for r in records]
    intended: dict[int, list[str]] = {}
    losses: dict[tuple[int, str], float] = {}
    lost: dict[str, int] = {}
    for j, r in enumerate(records):
        for abort in r.lost:
            if abort.agent is not None:
                lost.setdefault(abort.agent, j)
        for dist in r.disturbances:
            agent = dist.event.agent
            intended.setdefault(j, [x.node for x in r.realized])[agents.index(agent)] = (
                dist.intended.node
            )
            quanta = (dist.intended.energy or 0) - (dist.actual.energy or 0)
            q = d.uav.quantum_j if agent in lay.uavs else d.ugv.quantum_j
            losses[(j, agent)] = max(0, quanta) * q
    return replay_nodes(agents, nodes, p, intended=intended, losses_j=losses, lost=lost)


def violations(
    agents: Sequence[str],
    abstract: Sequence[JointState],
    traces: Mapping[str, Sequence[float]],
    p: RoadMissionParams | None = None,
) -> list[str]:
    """Where the conservativeness claim fails: continuous energy below 0, or below the
    abstract energy × quantum. Empty means the abstraction was conservative along this
    trajectory."""
    p = RoadMissionParams() if p is None else p
    lay, d = layout(p), derive(p)
    out = []
    for i, a in enumerate(agents):
        q = d.uav.quantum_j if a in lay.uavs else d.ugv.quantum_j
        for j, joint in enumerate(abstract):
            e = traces[a][j]
            level = joint[i].energy
            if e < -TOLERANCE_J:
                out.append(f"{a} at step {j}: continuous energy {e:.1f} J < 0")
            elif level is not None and e < level * q - TOLERANCE_J:
                out.append(
                    f"{a} at step {j}: continuous {e:.1f} J < abstract {level} × {q:g} J "
                    f"= {level * q:.1f} J"
                )
    return out
