"""``syncguard estimate SCENARIO``: statistical model checking under the random disturbance
model (``disturbances.random:``)."""

from __future__ import annotations

import enum
import json
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.cache_cmd import CacheOpt, NoCacheOpt, cache_directory
from syncguard.cli.common import (
    MAX_JOBS,
    check_directory,
    exit_130_on_ctrl_c,
    fail,
    fraction_option,
    load_or_exit,
    whole_option,
    write_file,
)
from syncguard.cli.exit_codes import BAD_INPUT, OK, UNKNOWN, VIOLATED
from syncguard.planner import store
from syncguard.scenario import EstimateEntry, Scenario
from syncguard.scenario.schema import MAX_RECOVERY_STEPS
from syncguard.verifier.cluster import SCHEDULER_ENV, ClusterError, ClusterPool
from syncguard.verifier.estimate import (
    EVENTS,
    EVENTS_WITH_AGENT,
    MAX_RUNS,
    Estimate,
    Question,
    estimate,
)
from syncguard.verifier.isolate import available_cpus
from syncguard.verifier.statistics import INTERVAL_METHODS
from syncguard.views.estimate_report import estimates_json, estimates_text, runs_csv
from syncguard.views.printable import printable
from syncguard.views.progress import ProgressBar, progress_bar

EXAMPLE = """\b
Examples:
  syncguard estimate scenario.yaml
  syncguard estimate scenario.yaml --width 0.1
  syncguard estimate scenario.yaml --at-least 0.9
  syncguard estimate scenario.yaml --of sync --agent A1
"""

Event = enum.Enum("Event", {e: e for e in EVENTS}, type=str)  # type: ignore[misc]
Method = enum.Enum("Method", {m: m for m in INTERVAL_METHODS}, type=str)  # type: ignore[misc]


class Format(enum.StrEnum):
    text = "text"
    json = "json"


ScenarioArg = Annotated[
    str,
    typer.Argument(
        metavar="SCENARIO", help="Scenario file with disturbances.random.", show_default=False
    ),
]
OfOpt = Annotated[
    Event | None,
    typer.Option(
        "--of",
        help="The event to estimate: task (every site done by the horizon), sync / "
        "satisfaction (Lemma 1 / 2's conclusion for --agent), recoverable (every disturbance "
        "recoverable, within --max-steps), conditions (Theorem 2's conditions held). "
        "Default: the scenario's estimate entries, else task.",
        show_default=False,
    ),
]
AgentOpt = Annotated[
    str | None,
    typer.Option(
        "--agent",
        metavar="AGENT",
        help="The agent (sync, satisfaction, and optionally recoverable).",
        show_default=False,
    ),
]
MaxStepsOpt = Annotated[
    int | None,
    typer.Option(
        "--max-steps",
        metavar="N",
        help="recoverable: within N steps.",
        parser=whole_option("--max-steps", low=1, high=MAX_RECOVERY_STEPS),
        show_default=False,
    ),
]
RunsOpt = Annotated[
    int | None,
    typer.Option(
        "--runs",
        metavar="N",
        help=f"Runs to make (default 100); with --width or a threshold, the most runs (default "
        f"10000). At most {MAX_RUNS}.",
        parser=whole_option("--runs", low=1, high=MAX_RUNS),
        show_default=False,
    ),
]
WidthOpt = Annotated[
    float | None,
    typer.Option(
        "--width",
        metavar="W",
        help="Stop once the interval is at most W wide (looked at every 10 runs).",
        parser=fraction_option("--width"),
        show_default=False,
    ),
]
AtLeastOpt = Annotated[
    float | None,
    typer.Option(
        "--at-least",
        metavar="T",
        help="Decide P(event) >= T by Wald's SPRT (exit 0 if so, 1 if not, 3 if undecided).",
        parser=fraction_option("--at-least"),
        show_default=False,
    ),
]
AtMostOpt = Annotated[
    float | None,
    typer.Option(
        "--at-most",
        metavar="T",
        help="Decide P(event) <= T by Wald's SPRT.",
        parser=fraction_option("--at-most"),
        show_default=False,
    ),
]
ConfidenceOpt = Annotated[
    float,
    typer.Option(
        "--confidence",
        metavar="C",
        help="Confidence of the interval.",
        parser=fraction_option("--confidence"),
    ),
]
IntervalOpt = Annotated[Method, typer.Option("--interval", help="Interval method.")]
IndifferenceOpt = Annotated[
    float,
    typer.Option(
        "--indifference",
        metavar="D",
        help="SPRT: half-width of the indifference region around the threshold.",
        parser=fraction_option("--indifference"),
    ),
]
AlphaOpt = Annotated[
    float,
    typer.Option(
        "--alpha",
        metavar="A",
        help="SPRT: chance of saying 'below' when P >= threshold + D.",
        parser=fraction_option("--alpha"),
    ),
]
BetaOpt = Annotated[
    float,
    typer.Option(
        "--beta",
        metavar="B",
        help="SPRT: chance of saying 'at least' when P <= threshold - D.",
        parser=fraction_option("--beta"),
    ),
]
SeedOpt = Annotated[
    int | None,
    typer.Option(
        "--seed",
        metavar="N",
        help="Base seed of the runs (default 0); also replaces the seeds of the file's "
        "estimate entries.",
        show_default=False,
        parser=whole_option("--seed", low=0, high=2**32 - 1),
    ),
]
SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        envvar=SCHEDULER_ENV,
        show_envvar=True,
        help="Send the runs to the Dask cluster whose scheduler is at ADDRESS (e.g. "
        "tcp://10.0.0.5:8786) instead of local worker processes; the output is the same. "
        "Needs syncguard[cluster].",
        show_default=False,
    ),
]
JobsOpt = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        metavar="N",
        help=f"Worker processes (at most {MAX_JOBS}).",
        show_default="the number of CPUs",
        parser=whole_option("--jobs", low=1, high=MAX_JOBS),
    ),
]
FormatOpt = Annotated[Format, typer.Option("--format", help="Output format.")]
CsvOpt = Annotated[
    str | None,
    typer.Option("--csv", metavar="FILE", help="Also write one line per run.", show_default=False),
]


def estimate_command(
    scenario: ScenarioArg,
    of: OfOpt = None,
    agent: AgentOpt = None,
    max_steps: MaxStepsOpt = None,
    runs: RunsOpt = None,
    width: WidthOpt = None,
    at_least: AtLeastOpt = None,
    at_most: AtMostOpt = None,
    confidence: ConfidenceOpt = 0.95,
    interval: IntervalOpt = Method("clopper-pearson"),  # noqa: B008
    indifference: IndifferenceOpt = 0.05,
    alpha: AlphaOpt = 0.05,
    beta: BetaOpt = 0.05,
    seed: SeedOpt = None,
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    fmt: FormatOpt = Format.text,
    csv_path: CsvOpt = None,
    cache: CacheOpt = None,
    no_cache: NoCacheOpt = False,
) -> None:
    """Estimate the probability of an event over seeded random runs, with a confidence interval.

    Each run draws its disturbances from the scenario's random model (disturbances.random),
    not from the verification envelope. A fixed number of runs by default; --width stops when
    the interval is narrow enough; --at-least / --at-most decide a threshold by Wald's SPRT.
    The same scenario and options give the same output for any --jobs.

    Exit status: 0 (estimated, or the threshold holds); 1 if a threshold is refuted; 3 if a
    sequential rule stayed undecided (--runs reached); 2 for bad input; 130 when interrupted,
    143 when terminated.
    """
    with exit_130_on_ctrl_c(end_line=True):
        code = _estimate(
            scenario,
            of.value if of is not None else None,
            agent,
            max_steps,
            runs,
            width,
            at_least,
            at_most,
            confidence,
            interval.value,
            indifference,
            alpha,
            beta,
            seed,
            jobs,
            scheduler,
            fmt,
            csv_path,
            cache,
            no_cache,
        )
    raise typer.Exit(code)


def _estimate(
    path: str,
    of: str | None,
    agent: str | None,
    max_steps: int | None,
    runs: int | None,
    width: float | None,
    at_least: float | None,
    at_most: float | None,
    confidence: float,
    method: str,
    indifference: float,
    alpha: float,
    beta: float,
    seed: int | None,
    jobs: int | None,
    scheduler: str | None,
    fmt: Format,
    csv_path: str | None,
    cache: str | None,
    no_cache: bool,
) -> int:
    if at_least is not None and at_most is not None:
        raise fail("--at-least and --at-most exclude each other")
    if width is not None and (at_least is not None or at_most is not None):
        raise fail("--width and a threshold (--at-least, --at-most) exclude each other")
    sc = load_or_exit(path)
    if sc.mission.random_model is None:
        raise fail(f"{path}: disturbances.random: estimate needs a random disturbance model")
    options = {
        "runs": runs,
        "width": width,
        "confidence": confidence,
        "method": method,
        "indifference": indifference,
        "alpha": alpha,
        "beta": beta,
    }
    questions, entries = _questions(sc, of, agent, max_steps, at_least, at_most, seed, options)
    if csv_path is not None:
        check_directory(csv_path)  # before the runs, not after them
    directory = cache_directory(cache, no_cache)
    workers = min(available_cpus(), MAX_JOBS) if jobs is None else jobs
    err = output.stderr()
    results: list[Estimate] = []
    cluster = None
    if scheduler is not None and scheduler.strip():
        cluster = ClusterPool(scheduler.strip())
        try:
            cluster.__enter__()
        except ClusterError as exc:
            err.print(f"error: {exc}", markup=False)
            return BAD_INPUT
    try:
        with store.using(directory):
            for q in questions:
                with progress_bar(err, printable(q.label()), q.limit) as bar:
                    found = estimate(sc, q, jobs=workers, on_run=_progress(bar, q), cluster=cluster)
                results.append(found)
    finally:
        if cluster is not None:
            cluster.close()
    if csv_path is not None:
        write_file(csv_path, runs_csv(results), what="CSV")
    out = output.stdout()
    if fmt is Format.json:
        out.print(
            json.dumps(estimates_json(sc, results, entries), indent=2),
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
    else:
        output.print_blocks(out, estimates_text(sc, results, entries))
    return _exit_code(results)


def _questions(
    sc: Scenario,
    of: str | None,
    agent: str | None,
    max_steps: int | None,
    at_least: float | None,
    at_most: float | None,
    seed: int | None,
    options: Mapping[str, object],
) -> tuple[list[Question], list[EstimateEntry | None]]:
    """The question of the command line or, when it asks none (no --of, --agent,
    --max-steps, --runs, --width, --at-least, --at-most), the scenario's ``property:
    estimate`` entries (with --seed's seed, if given), or else P(task); with the entry
    that asked each question (``None``: the command line)."""
    asked = (of, agent, max_steps, options["runs"], options["width"], at_least, at_most)
    entries: list[EstimateEntry | None] = []
    if sc.estimates and all(x is None for x in asked):
        entries = list(sc.estimates)
        questions = [e.question for e in sc.estimates]
        if seed is not None:
            questions = [replace(q, seed=seed) for q in questions]
    else:
        threshold = at_least if at_least is not None else at_most
        direction = "at_most" if at_most is not None else "at_least"
        questions = [
            Question(
                event=of or "task",  # type: ignore[arg-type]
                agent=agent,
                max_steps=max_steps,
                threshold=threshold,
                direction=direction,  # type: ignore[arg-type]
                seed=0 if seed is None else seed,
                **options,  # type: ignore[arg-type]
            )
        ]
    for q in questions:
        if q.agent is not None and q.agent not in sc.mission.agent_names:
            raise fail(f"--agent {q.agent}: no such agent in {sc.path}")
        if not entries and q.event in EVENTS_WITH_AGENT and q.agent is None:
            raise fail(f"--of {q.event} needs --agent AGENT")
        if not entries and q.event in ("task", "conditions") and q.agent is not None:
            raise fail(f"--agent applies to --of sync, satisfaction or recoverable, not {q.event}")
        if not entries and q.max_steps is not None and q.event != "recoverable":
            raise fail("--max-steps applies to --of recoverable only")
        problems = q.problems()
        if problems:
            raise fail(f"estimate: {'; '.join(problems)}")
    return questions, entries


def _exit_code(results: list[Estimate]) -> int:
    statuses = {e.status for e in results}
    if "violated" in statuses:
        return VIOLATED
    if "unknown" in statuses:
        return UNKNOWN
    return OK


def _progress(bar: ProgressBar, q: Question) -> Callable[[int, int], None]:
    """A callback that moves ``bar`` (a terminal's, or nothing) as the runs come in."""
    label = printable(q.label())

    def show(done: int, met: int) -> None:
        bar.describe(f"{label}: {met}/{done} met")
        bar.reach(done)

    return show


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "estimate",
        cls=helptext.Command,
        short_help="Estimate a probability under random disturbances.",
        epilog=EXAMPLE,
    )(estimate_command)
