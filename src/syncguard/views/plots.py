"""Pictures drawn with matplotlib (imported only when a picture is asked for)."""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Sequence
from typing import Any, BinaryIO

from syncguard.executor import StepRecord
from syncguard.model import Mission
from syncguard.verifier.sweep import SweepRow


def sweep_plot(rows: Sequence[SweepRow], horizon: int, title: str, path: str | BinaryIO) -> None:
    """Fig. 3: disturbance level vs task time; aborted runs in a band above the horizon;
    colour says whether Theorem 2's conditions held in the run.

    ``path`` is a file name (its suffix picks the format) or a binary stream (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=120)
    levels = sorted({r.level for r in rows})
    width = min((b - a for a, b in itertools.pairwise(levels)), default=0.1)
    abort_y = horizon + 2
    for held, colour, label in (
        (True, "tab:green", "conditions held"),
        (False, "tab:orange", "conditions failed"),
    ):
        done = [
            r
            for r in rows
            if r.conditions_held == held and r.task_time is not None and not r.aborted
        ]
        ax.scatter(
            [r.level + _jitter(r.seed, width) for r in done],
            [float(r.task_time or 0) for r in done],
            s=18,
            c=colour,
            alpha=0.75,
            label=f"task done, {label}",
        )
        lost = [r for r in rows if r.conditions_held == held and (r.aborted or r.task_time is None)]
        ax.scatter(
            [r.level + _jitter(r.seed, width) for r in lost],
            [abort_y for _ in lost],
            s=28,
            c=colour,
            marker="x",
            label=f"aborted, {label}",
        )
    means = []
    for level in levels:
        times = [
            r.task_time
            for r in rows
            if r.level == level and r.task_time is not None and not r.aborted
        ]
        means.append(statistics.mean(times) if times else None)
    xs = [lv for lv, m in zip(levels, means, strict=True) if m is not None]
    ys = [m for m in means if m is not None]
    if xs:
        ax.plot(xs, ys, "-", c="tab:blue", lw=1.5, label="mean task time (completed runs)")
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
    ax.set_yticklabels([*(str(t) for t in ticks[:-1]), "aborted"])
    ax.set_ylim(bottom=0, top=abort_y + 1)
    ax.set_title(title)
    aborted = sum(1 for r in rows if r.aborted or r.task_time is None)
    ax.legend(
        fontsize=7,
        loc="upper left",
        bbox_to_anchor=(1.13, 1.0),
        title=f"{len(rows)} runs, {aborted} aborted",
        title_fontsize=7,
    )
    fig.tight_layout()
    fig.savefig(path, format=None if isinstance(path, str) else "png")
    plt.close(fig)


def _jitter(seed: int, width: float) -> float:
    # deterministic spread so runs at one level do not hide each other
    return ((seed * 0.6180339887) % 1.0 - 0.5) * width * 0.5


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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    coords = mission.graph.coords
    cols = min(2, len(moments))
    rows_n = (len(moments) + cols - 1) // cols
    fig, axes = plt.subplots(
        rows_n, cols, figsize=(6.2 * cols, 5.4 * rows_n), dpi=110, squeeze=False
    )
    palette = ["#9e9e9e", "#1f77b4", "#2ca02c", "#8c564b", "#e377c2", "#17becf"]
    styles = region_styles or {
        name: palette[n % len(palette)] for n, name in enumerate(mission.graph.regions)
    }

    def xy(node: str) -> tuple[float, float]:
        return coords[node]

    for ax, moment in zip(axes.flat, moments, strict=False):
        step, caption = moment[0], moment[1]
        who = moment[2] if len(moment) > 2 else agent
        i = mission.index(who)
        for a, b in mission.graph.edges:
            (x0, y0), (x1, y1) = xy(a), xy(b)
            ax.plot([x0, x1], [y0, y1], c="#eeeeee", lw=0.6, zorder=0)
        for name, colour in styles.items():
            nodes = mission.graph.region(name)
            ax.scatter(
                [xy(v)[0] for v in nodes],
                [xy(v)[1] for v in nodes],
                s=70,
                c=colour,
                marker="s",
                alpha=0.35,
                label=name,
                zorder=1,
            )
        rec = records[step]
        confirmed = set(rec.confirmed)
        for site in mission.sites_at(step):
            done = site.id in confirmed
            ax.scatter(
                [xy(v)[0] for v in site.nodes],
                [xy(v)[1] for v in site.nodes],
                s=22,
                c="#2ca02c" if done else "#d62728",
                marker="D",
                zorder=2,
            )
        realized = [r.realized[i].node for r in records[: step + 1]]
        ax.plot(
            [xy(v)[0] for v in realized],
            [xy(v)[1] for v in realized],
            c="black",
            lw=2.2,
            zorder=4,
            label="realized",
        )
        eigen = rec.eigen[i]
        if eigen is not None:
            ahead = [eigen.at(t).node for t in range(step, eigen.end + 1)]
            ax.plot(
                [xy(v)[0] for v in ahead],
                [xy(v)[1] for v in ahead],
                c="#1f77b4",
                lw=1.8,
                ls="--",
                zorder=3,
                label="eigen plan",
            )
            plan = rec.plan
            if plan is not None:
                mine = plan.project(who)
                later = [mine.at(t).node for t in range(max(step, mine.start), mine.end + 1)]
                if later != ahead:
                    ax.plot(
                        [xy(v)[0] + 0.12 for v in later],
                        [xy(v)[1] + 0.12 for v in later],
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
                    [xy(eigen.at(t).node)[0] for t in sync_at],
                    [xy(eigen.at(t).node)[1] for t in sync_at],
                    s=60,
                    facecolors="none",
                    edgecolors="#1f77b4",
                    zorder=5,
                    label="sync states on the plan",
                )
        for d in rec.disturbances:
            if d.event.agent == who:
                (x0, y0), (x1, y1) = xy(d.intended.node), xy(d.actual.node)
                ax.annotate(
                    "",
                    (x1, y1),
                    (x0, y0),
                    arrowprops={"arrowstyle": "->", "color": "#d62728", "lw": 2},
                )
        for r in rec.recoveries:
            if r.agent == who:
                ax.plot(
                    [xy(s.node)[0] for s in r.path],
                    [xy(s.node)[1] for s in r.path],
                    c="#ff7f0e",
                    lw=3,
                    alpha=0.8,
                    zorder=6,
                    label=f"recovery (n* = {r.n_star})",
                )
        here = rec.realized[i]
        ax.scatter([xy(here.node)[0]], [xy(here.node)[1]], s=120, c="black", marker="*", zorder=7)
        synced = who in rec.synced
        ax.set_title(
            f"({caption}) step {step}: {who} {'in sync' if synced else 'out of sync'}",
            fontsize=10,
        )
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in list(axes.flat)[len(moments) :]:
        ax.axis("off")
    seen: dict[str, Any] = {}
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(lab, h)
    fig.legend(
        list(seen.values()), list(seen), loc="lower center", ncol=min(6, len(seen)), fontsize=8
    )
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path)
    plt.close(fig)
