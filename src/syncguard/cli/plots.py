"""Pictures drawn with matplotlib (imported only when a picture is asked for)."""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Sequence

from syncguard.verifier.sweep import SweepRow


def sweep_plot(rows: Sequence[SweepRow], horizon: int, title: str, path: str) -> None:
    """Fig. 3: disturbance level vs task time; aborted runs in a band above the horizon;
    colour says whether Theorem 2's conditions held in the run."""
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
    fig.savefig(path)
    plt.close(fig)


def _jitter(seed: int, width: float) -> float:
    # deterministic spread so runs at one level do not hide each other
    return ((seed * 0.6180339887) % 1.0 - 0.5) * width * 0.5
