"""Pictures drawn with matplotlib (imported only when a picture is asked for)."""

from __future__ import annotations

import io
import itertools
import statistics
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, BinaryIO

from syncguard.executor import StepRecord
from syncguard.model import AgentPlan, Mission
from syncguard.verifier.statistics import Interval
from syncguard.verifier.sweep import SweepRow

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

Coords = Mapping[str, tuple[float, float]]


def _pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend (files only, no window)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _xs_ys(coords: Coords, nodes: Iterable[str]) -> tuple[list[float], list[float]]:
    """The x and the y coordinates of ``nodes``, for ``plot`` and ``scatter``."""
    points = [coords[v] for v in nodes]
    return [p[0] for p in points], [p[1] for p in points]


# -- Fig. 3 ----------------------------------------------------------------------------------


def sweep_plot(rows: Sequence[SweepRow], horizon: int, title: str, path: str | BinaryIO) -> None:
    """Fig. 3: disturbance level vs task time; aborted runs in a band above the horizon;
    colour says whether Theorem 2's conditions held in the run.

    ``path`` is a file name (its suffix picks the format) or a binary stream (PNG)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=120)
    _runs_panel(ax, rows, horizon, title)
    fig.tight_layout()
    fig.savefig(path, format=None if isinstance(path, str) else "png")
    plt.close(fig)


def _runs_panel(
    ax: Axes,
    rows: Sequence[SweepRow],
    horizon: int,
    title: str,
    *,
    aborted_after_task: bool = False,
) -> float:
    """The runs of Fig. 3 on ``ax``: task time per run (jittered around its level), aborted
    runs in a band above the horizon, colour for Theorem 2's conditions, the mean task time,
    a legend; returns the jitter width (the least gap between levels)."""
    levels = sorted({r.level for r in rows})
    width = min((b - a for a, b in itertools.pairwise(levels)), default=0.1)
    abort_y = horizon + 2
    for held, colour, label in (
        (True, "tab:green", "conditions held"),
        (False, "tab:orange", "conditions failed"),
    ):
        runs = [r for r in rows if r.conditions_held == held]
        _scatter_runs(
            ax, runs, width, abort_y, colour, label, aborted_after_task=aborted_after_task
        )
    _mean_line(ax, rows, levels, with_aborted=aborted_after_task)
    _task_time_axis(ax, horizon, abort_y, band="not done" if aborted_after_task else "aborted")
    ax.set_title(title)
    aborted = sum(1 for r in rows if r.aborted or r.task_time is None)
    ax.legend(
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.13, 1.0),
        title=f"{len(rows)} runs, {aborted} aborted",
        title_fontsize=7,
    )
    return width


def sweep_png(rows: Sequence[SweepRow], horizon: int, title: str) -> bytes:
    """:func:`sweep_plot` as the bytes of a PNG file."""
    picture = io.BytesIO()
    sweep_plot(rows, horizon, title, picture)
    return picture.getvalue()


def _scatter_runs(
    ax: Axes,
    runs: Sequence[SweepRow],
    width: float,
    abort_y: int,
    colour: str,
    label: str,
    *,
    aborted_after_task: bool = False,
) -> None:
    """Completed runs at their task time (dots), aborted ones at ``abort_y`` (crosses). With
    ``aborted_after_task``, a run that did the task and aborted later (an agent lost after the
    last site was visited) is drawn at its task time as a triangle, and only runs that never
    did the task go to ``abort_y``."""

    def x(r: SweepRow) -> float:
        return r.level + _jitter(r.seed, width)

    done = [r for r in runs if r.task_time is not None and not r.aborted]
    ax.scatter(
        [x(r) for r in done],
        [float(r.task_time or 0) for r in done],
        s=18,
        c=colour,
        alpha=0.75,
        label=f"task done, {label}",
    )
    later = [r for r in runs if r.task_time is not None and r.aborted] if aborted_after_task else []
    if later:
        ax.scatter(
            [x(r) for r in later],
            [float(r.task_time or 0) for r in later],
            s=24,
            c=colour,
            marker="^",
            alpha=0.75,
            label=f"task done, aborted later, {label}",
        )
    lost = [r for r in runs if (r.aborted or r.task_time is None) and r not in later]
    ax.scatter(
        [x(r) for r in lost],
        [abort_y for _ in lost],
        s=28,
        c=colour,
        marker="x",
        label=f"{'task not done' if aborted_after_task else 'aborted'}, {label}",
    )


def _mean_line(
    ax: Axes, rows: Sequence[SweepRow], levels: list[float], *, with_aborted: bool = False
) -> None:
    """The mean task time of the completed runs (with ``with_aborted``: of every run that did
    the task, aborted later or not), level by level."""
    means = []
    for level in levels:
        times = [
            r.task_time
            for r in rows
            if r.level == level and r.task_time is not None and (with_aborted or not r.aborted)
        ]
        means.append(statistics.mean(times) if times else None)
    xs = [lv for lv, m in zip(levels, means, strict=True) if m is not None]
    ys = [m for m in means if m is not None]
    which = "runs that did the task" if with_aborted else "completed runs"
    if xs:
        ax.plot(xs, ys, "-", c="tab:blue", lw=1.5, label=f"mean task time ({which})")


def _task_time_axis(ax: Axes, horizon: int, abort_y: int, band: str = "aborted") -> None:
    """Axis labels, the horizon as a dashed line, and an ``aborted`` tick at ``abort_y``."""
    ax.axhline(horizon, c="grey", lw=0.8, ls="--")
    ax.text(
        1.0,
        horizon,
        f" horizon {horizon}",
        fontsize=8,
        color="grey",
        va="center",
        transform=ax.get_yaxis_transform(),
    )
    ax.set_xlabel("disturbance level (probability per agent and step)")
    ax.set_ylabel("task time (steps)")
    every = max(1, horizon // 8)
    ticks = [*range(0, horizon + 1, every), abort_y]
    ax.set_yticks(ticks)
    ax.set_yticklabels([*(str(t) for t in ticks[:-1]), band])
    ax.set_ylim(bottom=0, top=abort_y + 1)


@dataclass(frozen=True)
class LevelShare:
    """A share of the runs at one level (``k`` of ``n``) with its confidence interval, for the
    lower panel of :func:`random_sweep_plot`."""

    level: float
    label: str
    k: int
    n: int
    interval: Interval


def random_sweep_plot(
    rows: Sequence[SweepRow],
    shares: Sequence[LevelShare],
    horizon: int,
    title: str,
    path: str | BinaryIO,
) -> None:
    """Fig. 3 under a random disturbance model: above, :func:`sweep_plot`'s runs (task time per
    run, aborted runs in a band above the horizon, colour for Theorem 2's conditions); below,
    each share (e.g. "task done by H") per level as ``k/n`` with its confidence interval."""
    plt = _pyplot()
    fig, (ax, low) = plt.subplots(
        2, 1, figsize=(9, 6.4), dpi=120, sharex=True, gridspec_kw={"height_ratios": [3, 2]}
    )
    width = _runs_panel(ax, rows, horizon, title, aborted_after_task=True)
    ax.set_xlabel("")
    labels = list(dict.fromkeys(s.label for s in shares))
    for i, (label, colour) in enumerate(
        zip(labels, ("tab:blue", "tab:green", "tab:red"), strict=False)
    ):
        mine = [s for s in shares if s.label == label]
        offset = (i - (len(labels) - 1) / 2) * width * 0.12
        xs = [s.level + offset for s in mine]
        ys = [s.k / s.n for s in mine]
        below = [y - s.interval.low for y, s in zip(ys, mine, strict=True)]
        above = [s.interval.high - y for y, s in zip(ys, mine, strict=True)]
        low.errorbar(xs, ys, yerr=[below, above], fmt="o", ms=4, capsize=3, c=colour, label=label)
    confidence = shares[0].interval.confidence if shares else 0.95
    low.set_ylim(-0.05, 1.05)
    low.set_ylabel("share of runs")
    low.set_xlabel("disturbance level (probability per agent and step)")
    low.legend(
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.13, 1.0),
        title=f"k/n with {confidence:g} intervals",
        title_fontsize=7,
    )
    low.grid(axis="y", lw=0.4, alpha=0.5)
    fig.tight_layout()
    fig.savefig(path, format=None if isinstance(path, str) else "png")
    plt.close(fig)


def _jitter(seed: int, width: float) -> float:
    # deterministic spread so runs at one level do not hide each other
    return ((seed * 0.6180339887) % 1.0 - 0.5) * width * 0.5


# -- Fig. 4 ----------------------------------------------------------------------------------

PALETTE = ("#9e9e9e", "#1f77b4", "#2ca02c", "#8c564b", "#e377c2", "#17becf")
"""Default colours of the regions in :func:`plan_snapshots` (cycled)."""


def plan_snapshots(
    mission: Mission,
    records: Sequence[StepRecord],
    agent: str,
    moments: Sequence[tuple[int, str] | tuple[int, str, str]],
    path: str,
    *,
    region_styles: dict[str, str] | None = None,
) -> None:
    """Fig. 4: the map and one agent's plan at several moments of a run.

    Each panel shows the graph (regions such as the road and depots), the agent's realized path
    up to the moment (solid), its eigen plan from there on (dashed), the steps of that plan at
    which it can sync (circles), a disturbance at that moment (intended → actual, red) and a
    recovery path (orange).

    Parameters
    ----------
    moments
        ``(step, caption)`` per panel, or ``(step, caption, other_agent)`` to show another
        agent in that panel.
    region_styles
        Region name → colour, for the regions to draw (default: every region).
    """
    plt = _pyplot()
    cols = min(2, len(moments))
    rows_n = (len(moments) + cols - 1) // cols
    fig, axes = plt.subplots(
        rows_n, cols, figsize=(6.2 * cols, 5.4 * rows_n), dpi=110, squeeze=False
    )
    styles = region_styles or {
        name: PALETTE[n % len(PALETTE)] for n, name in enumerate(mission.graph.regions)
    }
    for ax, moment in zip(axes.flat, moments, strict=False):
        who = moment[2] if len(moment) > 2 else agent
        _snapshot(ax, mission, records, moment[0], moment[1], who, styles)
    for ax in list(axes.flat)[len(moments) :]:
        ax.axis("off")
    _shared_legend(fig, list(axes.flat))
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path)
    plt.close(fig)


def _snapshot(
    ax: Axes,
    mission: Mission,
    records: Sequence[StepRecord],
    step: int,
    caption: str,
    who: str,
    styles: dict[str, str],
) -> None:
    """One panel: agent ``who`` at ``step``, drawn back to front."""
    coords = mission.graph.coords
    i = mission.index(who)
    rec = records[step]
    _draw_map(ax, mission, styles)
    _draw_sites(ax, mission, rec, step)
    ax.plot(
        *_xs_ys(coords, (r.realized[i].node for r in records[: step + 1])),
        c="black",
        lw=2.2,
        zorder=4,
        label="realized",
    )
    eigen = rec.eigen[i]
    if eigen is not None:
        _draw_plans(ax, mission, rec, who, eigen, step)
    _draw_events(ax, coords, rec, who)
    ax.scatter(*_xs_ys(coords, [rec.realized[i].node]), s=120, c="black", marker="*", zorder=7)
    synced = who in rec.synced
    ax.set_title(
        f"({caption}) step {step}: {who} {'in sync' if synced else 'out of sync'}",
        fontsize=10,
    )
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _draw_map(ax: Axes, mission: Mission, styles: dict[str, str]) -> None:
    """The edges (light grey) and the nodes of the styled regions (squares)."""
    coords = mission.graph.coords
    for a, b in mission.graph.edges:
        (x0, y0), (x1, y1) = coords[a], coords[b]
        ax.plot([x0, x1], [y0, y1], c="#eeeeee", lw=0.6, zorder=0)
    for name, colour in styles.items():
        ax.scatter(
            *_xs_ys(coords, mission.graph.region(name)),
            s=70,
            c=colour,
            marker="s",
            alpha=0.35,
            label=name,
            zorder=1,
        )


def _draw_sites(ax: Axes, mission: Mission, rec: StepRecord, step: int) -> None:
    """The task sites of ``step``: green once confirmed, red before."""
    confirmed = set(rec.confirmed)
    for site in mission.sites_at(step):
        done = site.id in confirmed
        ax.scatter(
            *_xs_ys(mission.graph.coords, site.nodes),
            s=22,
            c="#2ca02c" if done else "#d62728",
            marker="D",
            zorder=2,
        )


def _draw_plans(
    ax: Axes, mission: Mission, rec: StepRecord, who: str, eigen: AgentPlan, step: int
) -> None:
    """The eigen plan ahead (dashed), the planner's undelivered new plan (dotted, offset) and
    the sync states on the plan (circles)."""
    coords = mission.graph.coords
    ahead = [eigen.at(t).node for t in range(step, eigen.end + 1)]
    ax.plot(*_xs_ys(coords, ahead), c="#1f77b4", lw=1.8, ls="--", zorder=3, label="eigen plan")
    plan = rec.plan
    if plan is None:
        return
    mine = plan.project(who)
    later = [mine.at(t).node for t in range(max(step, mine.start), mine.end + 1)]
    if later != ahead:
        xs, ys = _xs_ys(coords, later)
        ax.plot(
            [x + 0.12 for x in xs],
            [y + 0.12 for y in ys],
            c="#9467bd",
            lw=1.4,
            ls=":",
            zorder=3,
            label="planner's new plan (not yet delivered)",
        )
    sync_at = [
        t
        for t in range(max(step, plan.start), plan.end + 1)
        if eigen.covers(t) and mission.in_sync(who, plan.at(t))
    ]
    ax.scatter(
        *_xs_ys(coords, (eigen.at(t).node for t in sync_at)),
        s=60,
        facecolors="none",
        edgecolors="#1f77b4",
        zorder=5,
        label="sync states on the plan",
    )


def _draw_events(ax: Axes, coords: Coords, rec: StepRecord, who: str) -> None:
    """``who``'s disturbance of the step (red arrow) and its recovery path (orange)."""
    for d in rec.disturbances:
        if d.event.agent == who:
            ax.annotate(
                "",
                coords[d.actual.node],
                coords[d.intended.node],
                arrowprops={"arrowstyle": "->", "color": "#d62728", "lw": 2},
            )
    for r in rec.recoveries:
        if r.agent == who:
            ax.plot(
                *_xs_ys(coords, (s.node for s in r.path)),
                c="#ff7f0e",
                lw=3,
                alpha=0.8,
                zorder=6,
                label=f"recovery (n* = {r.n_star})",
            )


def _shared_legend(fig: Figure, axes: list[Axes]) -> None:
    """One legend below the panels: each label once, first handle wins."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    fig.legend(
        list(seen.values()), list(seen), loc="lower center", ncol=min(6, len(seen)), fontsize=8
    )
