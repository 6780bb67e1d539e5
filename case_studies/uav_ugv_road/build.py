"""Build the paper's UAV–UGV road mission as a ``syncguard/1`` scenario from physical parameters.

The paper (EXPERIMENTAL RESULTS, Implementation Setting) fixes the team, the batteries and the
power curves; it gives no map, speeds or step length. :class:`RoadMissionParams` holds those
choices (README.md explains each); :func:`derive` turns them into integer energy quanta with
conservative rounding (energy spent rounded up, energy gained rounded down, docs/design.md §2), and
:func:`scenario_text` writes the scenario. The output is deterministic: the checked-in
``scenario.yaml`` is exactly ``scenario_text(RoadMissionParams())``.

Usage (from the repository root)::

    python -m case_studies.uav_ugv_road.build [--param value ...] -o scenario.yaml
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

Point = tuple[int, int]

# -- the paper's figures (fixed) ---------------------------------------------------------------


def uav_power_w(v: float) -> float:
    """UAV power draw at speed ``v`` m/s: 1.05(0.0461 v³ − 0.5834 v² − 1.8761 v + 229.6) W."""
    return 1.05 * (0.0461 * v**3 - 0.5834 * v**2 - 1.8761 * v + 229.6)


def ugv_power_w(v: float) -> float:
    """UGV power draw at speed ``v`` m/s: 1.05(464.8 v + 356.3) W."""
    return 1.05 * (464.8 * v + 356.3)


# -- the parameters ------------------------------------------------------------------------------


@dataclass(frozen=True)
class RoadMissionParams:
    """Every choice the builder makes; the defaults build the checked-in scenario.

    Energies in joules, powers in watts, lengths in metres, times in seconds. Both vehicles
    move one grid cell per step, so their speed is ``cell_m / dt_s``.
    """

    name: str = "uav-ugv-road"
    width: int = 17
    height: int = 17
    cell_m: float = 500.0
    dt_s: float = 50.0
    road: tuple[Point, ...] = ((3, 3), (12, 3), (12, 8), (4, 8), (4, 13), (13, 13))
    """Corners of the road polyline (axis-parallel legs); the road is every grid node on it."""
    horizon: int = 40
    segment_nodes: int = 4
    """Road nodes per task site (the road is split evenly into ``round(len / segment_nodes)``)."""
    n_ugvs: int = 2
    uavs_per_ugv: int = 2
    ugv_start_depots: tuple[int, ...] = (0, 2)
    """Depot index (0 = road start, 1 = middle, 2 = road end) where each UGV's coalition starts."""
    # UAV
    uav_battery_j: float = 287.7e3
    uav_quantum_j: float = 3.5e3
    uav_charge_power_w: float = 400.0
    uav_charge_efficiency: float = 0.95
    uav_taper_soc: float = 0.8
    """Charging is constant-power up to this state of charge, then tapers linearly to 0 at 1."""
    # UGV
    ugv_battery_j: float = 25.01e6
    ugv_quantum_j: float = 0.25e6
    # planner and disturbances
    algorithm: str = "alg3"
    objective: str = "makespan"
    seed: int = 0
    gust_steps: tuple[int, int] = (1, 6)
    gust_radius: int = 1
    gust_energy_loss: int = 1
    gust_max_events: int = 1
    schedule_step: int = 3
    schedule_agent: str = "A1"
    schedule_energy_loss: int = 1
    checks: str = "quick"
    """``quick``: the checks CI runs (minutes); ``deep``: the paper's lemmas and theorems over the
    whole envelope (tens of minutes; their verdicts are recorded in case_studies/README.md)."""

    @property
    def speed_mps(self) -> float:
        return self.cell_m / self.dt_s


@dataclass(frozen=True)
class Quanta:
    """The integer energy model of one vehicle type (docs/design.md §2 ``energy:``)."""

    quantum_j: float
    capacity: int
    move_cost: int
    wait_cost: int
    rate: int  # 0: no recharge

    @property
    def capacity_j(self) -> float:
        return self.capacity * self.quantum_j


@dataclass(frozen=True)
class Derived:
    uav: Quanta
    ugv: Quanta


def _up(joules: float, quantum: float) -> int:
    """Energy spent, in quanta, rounded up (a tiny tolerance absorbs float noise)."""
    return math.ceil(joules / quantum - 1e-9)


def _down(joules: float, quantum: float) -> int:
    """Energy available or gained, in quanta, rounded down."""
    return math.floor(joules / quantum + 1e-9)


def derive(p: RoadMissionParams) -> Derived:
    """The conservative quantization of both vehicle types.

    UAV: capacity = the usable battery below the charging taper (the model's recharge is a
    constant ``rate`` capped at ``C``, which is only a lower bound on the real charger below the
    taper); rate = the constant-power phase's stored energy per step, rounded down. UGV: no
    recharge (the paper gives none).
    """
    v = p.speed_mps
    qa, qg = p.uav_quantum_j, p.ugv_quantum_j
    uav = Quanta(
        quantum_j=qa,
        capacity=_down(p.uav_taper_soc * p.uav_battery_j, qa),
        move_cost=_up(uav_power_w(v) * p.dt_s, qa),
        wait_cost=_up(uav_power_w(0.0) * p.dt_s, qa),
        rate=_down(p.uav_charge_power_w * p.uav_charge_efficiency * p.dt_s, qa),
    )
    ugv = Quanta(
        quantum_j=qg,
        capacity=_down(p.ugv_battery_j, qg),
        move_cost=_up(ugv_power_w(v) * p.dt_s, qg),
        wait_cost=_up(ugv_power_w(0.0) * p.dt_s, qg),
        rate=0,
    )
    return Derived(uav, ugv)


# -- the layout ----------------------------------------------------------------------------------


def node(pt: Point) -> str:
    return f"{pt[0]},{pt[1]}"


@dataclass(frozen=True)
class Layout:
    """Where everything is: road, depots, sites, agents and coalitions."""

    road: tuple[str, ...]
    depots: tuple[str, ...]
    sites: tuple[tuple[str, tuple[str, ...]], ...]
    ugvs: tuple[str, ...]
    uavs: tuple[str, ...]
    coalition: dict[str, str]  # UAV → its UGV
    start: dict[str, str]


def road_nodes(corners: Sequence[Point]) -> tuple[Point, ...]:
    """Every grid point on the polyline through ``corners`` (legs must be axis-parallel)."""
    if len(corners) < 2:
        raise ValueError("the road needs at least two corners")
    pts = [tuple(corners[0])]
    for (x0, y0), (x1, y1) in itertools.pairwise(corners):
        if x0 != x1 and y0 != y1:
            raise ValueError(f"road leg {(x0, y0)} → {(x1, y1)} is not axis-parallel")
        n = abs(x1 - x0) + abs(y1 - y0)
        if n == 0:
            raise ValueError(f"road corner {(x0, y0)} is repeated")
        dx, dy = (x1 > x0) - (x1 < x0), (y1 > y0) - (y1 < y0)
        pts.extend((x0 + dx * s, y0 + dy * s) for s in range(1, n + 1))
    if len(set(pts)) != len(pts):
        raise ValueError("the road crosses itself")
    return tuple((int(x), int(y)) for x, y in pts)


def layout(p: RoadMissionParams) -> Layout:
    pts = road_nodes(p.road)
    for x, y in pts:
        if not (0 <= x < p.width and 0 <= y < p.height):
            raise ValueError(f"road point {(x, y)} is outside the {p.width}×{p.height} map")
    road = tuple(node(pt) for pt in pts)
    depots = (road[0], road[len(road) // 2], road[-1])
    n_sites = max(1, round(len(road) / p.segment_nodes))
    bounds = [i * len(road) // n_sites for i in range(n_sites + 1)]
    sites = tuple((f"road{j + 1}", road[bounds[j] : bounds[j + 1]]) for j in range(n_sites))
    if len(p.ugv_start_depots) < p.n_ugvs:
        raise ValueError("ugv_start_depots needs one depot index per UGV")
    ugvs = tuple(f"G{g}" for g in range(p.n_ugvs))
    uavs: list[str] = []
    coalition: dict[str, str] = {}
    start: dict[str, str] = {}
    for g, ugv in enumerate(ugvs):
        depot = depots[p.ugv_start_depots[g]]
        start[ugv] = depot
        for u in range(p.uavs_per_ugv):
            name = f"A{g * p.uavs_per_ugv + u}"
            uavs.append(name)
            coalition[name] = ugv
            start[name] = depot
    return Layout(road, depots, sites, ugvs, tuple(uavs), coalition, start)


# -- the scenario text ---------------------------------------------------------------------------


def _q(s: str) -> str:
    return json.dumps(s)


def _flow(items: Sequence[str], indent: int, width: int = 100) -> str:
    """A YAML flow sequence of quoted strings starting at column ``indent``, wrapped at
    ``width`` columns (continuation lines line up after the ``[``)."""
    quoted = [_q(s) for s in items]
    lines: list[str] = []
    line, col = "[", indent + 1
    for n, item in enumerate(quoted):
        piece = item + ("," if n < len(quoted) - 1 else "]")
        if line.strip() not in ("[", "") and col + 1 + len(piece) > width:
            lines.append(line)
            line, col = " " * (indent + 1) + piece, indent + 1 + len(piece)
        else:
            sep = "" if line.endswith("[") else " "
            line, col = line + sep + piece, col + len(sep) + len(piece)
    lines.append(line)
    return "\n".join(lines)


def _energy(q: Quanta) -> str:
    """The energy mapping's scalar fields (without braces)."""
    return (
        f"capacity: {q.capacity}, initial: {q.capacity}, move_cost: {q.move_cost}, "
        f"wait_cost: {q.wait_cost}"
    )


def scenario_text(p: RoadMissionParams | None = None) -> str:
    """The scenario for ``p`` (default :class:`RoadMissionParams`), deterministic byte for byte."""
    p = RoadMissionParams() if p is None else p
    d = derive(p)
    lay = layout(p)
    v = p.speed_mps
    if p.schedule_agent not in lay.uavs:
        raise ValueError(f"schedule_agent {p.schedule_agent!r} is not one of {lay.uavs}")
    out: list[str] = []
    w = out.append
    w("# The paper's UAV–UGV road mission (EXPERIMENTAL RESULTS, Implementation Setting).")
    w("# GENERATED by `python -m case_studies.uav_ugv_road.build`; do not edit by hand.")
    w("# Parameters, their reasoning and the derivation of the quanta: README.md.")
    w(
        f"# Map {p.width}×{p.height} cells of {p.cell_m:g} m, step {p.dt_s:g} s, "
        f"one cell per step = {v:g} m/s."
    )
    w(
        f"# UAV: quantum {p.uav_quantum_j / 1e3:g} kJ; capacity {d.uav.capacity} "
        f"(usable {p.uav_taper_soc:.0%} of {p.uav_battery_j / 1e3:g} kJ), move {d.uav.move_cost}, "
        f"hover {d.uav.wait_cost}, recharge {d.uav.rate}/step."
    )
    w(
        f"# UGV: quantum {p.ugv_quantum_j / 1e6:g} MJ; capacity {d.ugv.capacity} "
        f"({p.ugv_battery_j / 1e6:g} MJ), move {d.ugv.move_cost}, wait {d.ugv.wait_cost}, "
        "no recharge."
    )
    depots = ", ".join(map(_q, lay.depots))
    w(f"# Road: {len(lay.road)} nodes, depots at {depots}; UGVs stay on it.")
    w("format: syncguard/1")
    w(f"name: {p.name}")
    w(f"horizon: {p.horizon}")
    w("graph:")
    w(f"  grid: {{width: {p.width}, height: {p.height}}}")
    w("  regions:")
    w(f"    road: {_flow(lay.road, 10)}")
    w(f"    depot: {_flow(lay.depots, 11)}")
    w("agents:")
    for ugv in lay.ugvs:
        w(f"  {ugv}: {{kind: ugv, start: {_q(lay.start[ugv])}, nodes: road,")
        w(f"       energy: {{{_energy(d.ugv)}}}}}")
    for uav in lay.uavs:
        recharge = f"{{rate: {d.uav.rate}, at: depot, with: [{lay.coalition[uav]}]}}"
        w(f"  {uav}: {{kind: uav, start: {_q(lay.start[uav])},")
        w(f"       energy: {{{_energy(d.uav)},")
        w(f"               recharge: {recharge}}}}}")
    w("sync:                            # UGVs are not listed: always in sync (permanent link)")
    for uav in lay.uavs:
        w(f"  {uav}: [{{at: depot}}, {{with: {lay.coalition[uav]}}}]")
    w("tasks:                           # monitor the road: one site per road segment")
    for site_id, nodes in lay.sites:
        w(f"  - {{id: {site_id}, at: {_flow(nodes, 4 + len(site_id) + 12)}, kinds: [uav]}}")
    w(
        f"planner: {{algorithm: {p.algorithm}, objective: {p.objective}, replan_every: 1, "
        f"seed: {p.seed}}}"
    )
    w("disturbances:                    # wind gusts on the UAVs")
    first, last = p.gust_steps
    w(
        f"  envelope: {{agents: [{', '.join(lay.uavs)}], steps: [{first}, {last}], "
        f"radius: {p.gust_radius}, energy_loss: {p.gust_energy_loss}, "
        f"max_events: {p.gust_max_events}}}"
    )
    w(
        f"  schedule: [{{step: {p.schedule_step}, agent: {p.schedule_agent}, "
        f"energy_loss: {p.schedule_energy_loss}}}]"
    )
    if p.checks == "deep":
        w(
            "check:                           "
            "# the lemmas and theorems over the whole envelope (slow)"
        )
        w("  - {property: sync, agent: A1, expect: violated}")
        w("  - {property: satisfaction, agent: A1, expect: violated}")
        w("  - {property: theorem2}")
        w("  - {property: sync, agent: A1, assume: none, expect: violated}")
    else:
        w("check:                           # the quick checks; scenario_deep.yaml has the rest")
        w("  - {property: plan, expect: holds}")
        w("  - {property: theorem1, expect: holds}")
        w("  - {property: recoverability, until_sync: true, expect: violated}")
        w("  - {property: recoverability, max_steps: 3, expect: violated}")
    return "\n".join(out) + "\n"


# -- command line --------------------------------------------------------------------------------


def _parse_points(text: str) -> tuple[Point, ...]:
    """``"3,3 12,3 12,8"`` → ``((3, 3), (12, 3), (12, 8))``."""
    pts = []
    for part in text.split():
        x, y = part.split(",")
        pts.append((int(x), int(y)))
    return tuple(pts)


def _parse_ints(text: str) -> tuple[int, ...]:
    return tuple(int(s) for s in text.replace(",", " ").split())


def params_from_args(argv: Sequence[str] | None = None) -> tuple[RoadMissionParams, str | None]:
    """Parse ``--field value`` overrides of :class:`RoadMissionParams` and ``-o FILE``."""
    defaults = RoadMissionParams()
    parser = argparse.ArgumentParser(
        prog="python -m case_studies.uav_ugv_road.build",
        description="Write the UAV–UGV road mission as a syncguard/1 scenario.",
    )
    parser.add_argument("-o", "--output", help="file to write (default: standard output)")
    for f in dataclasses.fields(RoadMissionParams):
        default = getattr(defaults, f.name)
        flag = "--" + f.name.replace("_", "-")
        if f.name == "road":
            parser.add_argument(
                flag, type=_parse_points, default=default, help='corners, e.g. "3,3 12,3 12,8"'
            )
        elif isinstance(default, tuple):
            parser.add_argument(flag, type=_parse_ints, default=default, help=f"e.g. {default}")
        else:
            parser.add_argument(flag, type=type(default), default=default, help=f"{default!r}")
    ns = parser.parse_args(argv)
    values = {f.name: getattr(ns, f.name) for f in dataclasses.fields(RoadMissionParams)}
    return RoadMissionParams(**values), ns.output


def main(argv: Sequence[str] | None = None) -> int:
    params, output = params_from_args(argv)
    try:
        text = scenario_text(params)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if output is None:
        sys.stdout.write(text)
    else:
        Path(output).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
