"""``syncguard verify FILE...``: check properties, write counterexample traces, report.

Each check runs in one of ``--jobs`` worker processes (:mod:`syncguard.verifier.isolate`), so
``--timeout`` is a hard stop and Ctrl-C exits 130 at once; the results are reported in job order,
so the output does not depend on ``--jobs``. See ``docs/verify.md`` for the exit-code rules.
"""

from __future__ import annotations

import contextlib
import json
import re
import sys
from collections import Counter
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path, PurePath
from typing import Annotated

import typer
from rich.console import Console

from syncguard.cli import helptext, output
from syncguard.cli.cache_cmd import CacheOpt, NoCacheOpt, cache_directory
from syncguard.cli.common import MAX_JOBS, seconds_option, stopped, whole_option, write_json
from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, OK, UNKNOWN, VIOLATED
from syncguard.model.exceptions import Problem, ScenarioError
from syncguard.model.properties import NEEDS_AGENT, TAKES_NO_AGENT, is_property_name
from syncguard.planner import store
from syncguard.scenario import CheckEntry, Scenario, load_scenario
from syncguard.verifier import PROPERTIES, PropertySpec, Verdict
from syncguard.verifier.cluster import SCHEDULER_ENV, ClusterError, ClusterPool
from syncguard.verifier.isolate import CheckFailure, CheckPool, Done, Task, available_cpus
from syncguard.verifier.report import (
    CheckResult,
    FileResult,
    json_report,
    junit_report,
    sarif_report,
)
from syncguard.verifier.trace import Trace
from syncguard.views.printable import printable
from syncguard.views.progress import ProgressBar, progress_bar
from syncguard.views.verify_text import text_report


class Format(StrEnum):
    """Output formats of ``verify``."""

    text = "text"
    json = "json"
    junit = "junit"
    sarif = "sarif"


@dataclass(frozen=True)
class Job:
    """One check to run: which file, which entry, what to check."""

    file: int
    index: int
    entry: CheckEntry


def _name_parts(path: str) -> tuple[str, ...]:
    """The parts of ``path`` without its suffix; a path with no name (``''``, ``.``, ``/``)
    is ``("scenario",)``."""
    pure = PurePath(path)
    with contextlib.suppress(ValueError):  # no name to take a suffix from
        pure = pure.with_suffix("")
    return pure.parts if pure.name else ("scenario",)


def file_labels(paths: list[str]) -> list[str]:
    """A distinct name per file for trace files: its stem, with parent directories prefixed
    (``fig2_demo-scenario``) where stems collide."""
    parts = [_name_parts(p) for p in paths]
    depth = [1] * len(paths)
    while True:
        labels = ["-".join(ps[-d:]) for ps, d in zip(parts, depth, strict=True)]
        counts = Counter(labels)
        clashes = [
            i for i, lab in enumerate(labels) if counts[lab] > 1 and depth[i] < len(parts[i])
        ]
        if not clashes:
            break
        for i in clashes:
            depth[i] += 1
    # identical paths given twice (or still equal): number them
    seen: Counter[str] = Counter()
    out = []
    for lab in labels:
        seen[lab] += 1
        out.append(lab if seen[lab] == 1 else f"{lab}-{seen[lab]}")
    return out


def _usage(message: str) -> typer.Exit:
    output.stderr().print(message, markup=False)
    return typer.Exit(BAD_INPUT)


def _options(prop: str | None, agent: str | None) -> None:
    if prop is not None and prop not in PROPERTIES:
        raise _usage(f"--property: unknown property {prop!r} (one of: {', '.join(PROPERTIES)})")
    if prop is None and agent is not None:
        raise _usage("--agent only applies with --property")
    if prop in NEEDS_AGENT and agent is None:
        raise _usage(f"--property {prop} needs --agent AGENT")
    if prop in TAKES_NO_AGENT and agent is not None:
        raise _usage(f"--property {prop} takes no --agent")
    # --timeout and --jobs were checked by their parsers (seconds_option, whole_option)


def _jobs(
    index: int, path: str, sc: Scenario, prop: str | None, agent: str | None, plans: Plans | None
) -> tuple[list[Job], list[Problem]]:
    if prop is not None:
        assert is_property_name(prop), prop  # _options checked it
        names = sc.mission.agent_names
        if agent is not None and agent not in names:
            message = f"unknown agent {agent!r} (agents: {', '.join(names)})"
            return [], [Problem(path, 0, 0, "--agent", message)]
        spec = PropertySpec(
            name=prop,
            agent=agent,
            until_sync=prop == "recoverability",
            plans="own" if plans is None else plans.value,
        )
        return [Job(index, 0, CheckEntry(spec))], []
    if not sc.checks:
        message = "no check: entries to verify (add some, or give --property)"
        if sc.estimates:
            message = (
                f"no check: entries to verify, only property: estimate ones ({len(sc.estimates)}), "
                "which `syncguard estimate` runs (add others, or give --property)"
            )
        return [], [Problem(path, 0, 0, "check", message)]
    entries = list(sc.checks)
    if plans is not None:  # every entry under the quantifier given (its expect unchanged)
        entries = [replace(e, spec=replace(e.spec, plans=plans.value)) for e in entries]
    jobs = [Job(index, i, entry) for i, entry in enumerate(entries)]
    return jobs, []


EXAMPLES = """\b
Examples:
  syncguard verify scenario.yaml
  syncguard verify *.yaml --property sync --agent A1
  syncguard verify scenario.yaml --plans every-optimal
  syncguard verify *.yaml --format junit > junit.xml
  syncguard verify *.yaml --jobs 2
"""

FilesArg = Annotated[
    list[str],
    typer.Argument(metavar="FILE", help="Scenario files (format syncguard/1).", show_default=False),
]
PropertyOpt = Annotated[
    str | None,
    typer.Option(
        "--property",
        metavar="PROPERTY",
        help="Check only this property, with its default parameters, instead of the files' "
        f"check: entries. One of: {', '.join(PROPERTIES)}.",
        show_default=False,
    ),
]
AgentOpt = Annotated[
    str | None,
    typer.Option(
        "--agent",
        metavar="AGENT",
        help="The agent of --property: needed by sync and satisfaction; restricts "
        "recoverability to this agent.",
        show_default=False,
    ),
]


class Plans(StrEnum):
    """The quantifiers ``--plans`` takes (the ones the explicit engine decides)."""

    own = "own"
    every_optimal = "every-optimal"


PlansOpt = Annotated[
    Plans | None,
    typer.Option(
        "--plans",
        metavar="PLANS",
        help="Check under this plan quantifier instead of each check entry's plans: own "
        "(syncguard's canonical planner) or every-optimal (every optimal plan at every "
        "planning call and every shortest recovery path).",
        show_default=False,
    ),
]
FormatOpt = Annotated[
    Format,
    typer.Option(
        "--format",
        metavar="FORMAT",
        help="Report on standard output: text, json, junit or sarif.",
    ),
]
OutDirOpt = Annotated[
    str,
    typer.Option("--out-dir", metavar="DIR", help="Directory for the counterexample traces."),
]
TimeoutOpt = Annotated[
    float | None,
    typer.Option(
        "--timeout",
        metavar="SECONDS",
        help="Stop a check still running after this many seconds (at most 1000000); its "
        "verdict is then unknown.",
        show_default=False,
        parser=seconds_option("--timeout"),
    ),
]

JOBS_ENV = "SYNCGUARD_JOBS"
"""Environment variable giving ``--jobs`` when the option is not on the command line."""

JobsOpt = Annotated[
    int | None,
    typer.Option(
        "--jobs",
        metavar="N",
        envvar=JOBS_ENV,
        show_envvar=True,
        help="Run up to N worker processes (at most 256): checks, and the subtrees of one "
        "check's search, run at once. The report is the same whatever N; --timeout applies to "
        "each check.",
        show_default="the CPUs available",
        parser=whole_option(f"--jobs ({JOBS_ENV})", low=1, high=MAX_JOBS),
    ),
]

SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        metavar="ADDRESS",
        envvar=SCHEDULER_ENV,
        show_envvar=True,
        help="Send the checks to the Dask cluster whose scheduler is at ADDRESS (e.g. "
        "tcp://10.0.0.5:8786) instead of local worker processes; the report is the same. "
        "Needs syncguard[cluster].",
        show_default=False,
    ),
]


def verify(
    files: FilesArg,
    prop: PropertyOpt = None,
    agent: AgentOpt = None,
    plans: PlansOpt = None,
    fmt: FormatOpt = Format.text,
    out_dir: OutDirOpt = "syncguard-traces",
    timeout: TimeoutOpt = None,
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    cache: CacheOpt = None,
    no_cache: NoCacheOpt = False,
) -> None:
    """Check the properties of scenario files and report the verdicts.

    Checks each file's check: entries (or only --property), writes a counterexample trace for
    each violation to --out-dir and prints a summary.

    Exit status: 0 if every verdict matches its expect (a check without expect must hold); 1
    if one differs or is violated; 3 if the rest is fine but some verdict is unknown; 2 for bad
    input; 4 for an internal error; 130 when interrupted, 143 when terminated (SIGTERM); 141
    when standard output was closed.
    """
    _options(prop, agent)
    if not out_dir.strip():
        raise _usage("--out-dir: needs a directory, not an empty name")
    directory = cache_directory(cache, no_cache)
    err = output.stderr()
    inputs = [_load(err, i, path, prop, agent, plans) for i, path in enumerate(files)]
    _refuse_foreign_files(files, inputs, Path(out_dir))
    workers = min(available_cpus(), MAX_JOBS) if jobs is None else jobs
    pool = _pool(workers, scheduler)
    with store.using(directory):  # the workers started inside inherit it
        results = _check_all(files, inputs, timeout, Path(out_dir), pool)
    file_results = [
        f.file_result(path, checks) for path, f, checks in zip(files, inputs, results, strict=True)
    ]
    _report(fmt, file_results, out_dir)
    raise typer.Exit(exit_code(file_results))


@dataclass(frozen=True)
class _Input:
    """A file given to ``verify``: its scenario (``None`` if invalid), problems and jobs."""

    scenario: Scenario | None
    problems: list[Problem]
    jobs: list[Job]

    def file_result(self, path: str, checks: list[CheckResult]) -> FileResult:
        """The file's part of the report, with the results of its ``checks``."""
        sc = self.scenario
        return FileResult(
            path=path,
            name=None if sc is None else sc.mission.name,
            sha256=None if sc is None else sc.sha256,
            problems=tuple(self.problems),
            checks=tuple(checks),
        )


def _load(
    err: Console, index: int, path: str, prop: str | None, agent: str | None, plans: Plans | None
) -> _Input:
    """Load file ``index`` and list its jobs; print its problems on ``err``."""
    scenario: Scenario | None
    jobs: list[Job]
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        scenario, jobs, problems = None, [], list(exc.problems)
    else:
        jobs, problems = _jobs(index, path, scenario, prop, agent, plans)
    for problem in problems:
        err.print(output.problem_line(problem))
    if jobs and prop is None and scenario is not None and scenario.estimates:
        # the file's estimate entries are not verified here: say so, lest CI think them gated
        err.print(
            f"{printable(path)}: note: {len(scenario.estimates)} property: estimate entr"
            f"{'y is' if len(scenario.estimates) == 1 else 'ies are'} left to "
            "`syncguard estimate`",
            markup=False,
            highlight=False,
        )
    return _Input(scenario, problems, jobs)


def _pool(workers: int, scheduler: str | None) -> CheckPool | ClusterPool:
    """Local worker processes, or the Dask cluster at ``scheduler`` (not yet connected)."""
    if scheduler is None or not scheduler.strip():
        return CheckPool(max(1, workers))  # a check with subtrees can keep every worker busy
    return ClusterPool(scheduler.strip())


def _check_all(
    files: list[str],
    inputs: list[_Input],
    timeout: float | None,
    traces: Path,
    pool: CheckPool | ClusterPool,
) -> list[list[CheckResult]]:
    """Run every job on ``pool``, writing traces to ``traces``; the results by file, in job
    order. Ctrl-C exits 130 at once."""
    jobs = [job for f in inputs for job in f.jobs]
    labels = file_labels(files)
    work = []
    for job in jobs:
        scenario = inputs[job.file].scenario
        assert scenario is not None
        work.append((scenario, Task(scenario.path, scenario.sha256, job.entry, timeout)))
    checked: list[CheckResult | None] = [None] * len(jobs)
    told = 0  # the results whose failures have been said on stderr: a prefix of the jobs
    try:
        opened = pool.__enter__()
    except ClusterError as exc:
        output.stderr().print(f"error: {exc}", markup=False)
        raise typer.Exit(BAD_INPUT) from None
    with progress_bar(output.stderr(), "verify", len(jobs)) as bar, opened:
        shown = _InFlight(bar, [files[j.file] for j in jobs], [j.entry.spec.label() for j in jobs])

        def done(d: Done) -> None:
            nonlocal told
            job = jobs[d.index]
            outcome = d.outcome
            if not isinstance(outcome, CheckFailure):
                outcome = replace(outcome, seconds=d.seconds)  # the time a person waited
            # the trace is written now, so Ctrl-C keeps every finished check's trace ...
            name = trace_name(labels[job.file], job)
            checked[d.index] = _result(files[job.file], job, outcome, traces, name)
            shown.finish(d.index)
            # ... but failures are said in job order, as the report lists them
            while told < len(checked) and (result := checked[told]) is not None:
                if result.failure is not None:
                    _say_failure(result)
                told += 1

        try:
            pool.run_all(work, on_start=shown.start, on_progress=shown.progress, on_done=done)
        except KeyboardInterrupt:  # Ctrl-C, or SIGTERM (processes.Terminated)
            # every worker is already killed; say so, and report nothing as a verdict
            raise stopped() from None
    results: list[list[CheckResult]] = [[] for _ in files]
    for job, result in zip(jobs, checked, strict=True):
        assert result is not None
        results[job.file].append(result)
    return results


class _InFlight:
    """The progress bar's description: the checks in flight, in job order, each with the runs
    and states it has covered so far (the bar itself counts the finished checks); a file is
    named once for its checks in flight one after another."""

    def __init__(self, bar: ProgressBar, files: list[str], labels: list[str]) -> None:
        self._bar = bar
        self._files = files
        self._labels = labels
        self._running: dict[int, str] = {}

    def start(self, index: int) -> None:
        """Check ``index`` was given a worker."""
        self._running[index] = self._labels[index]
        self._show()

    def progress(self, index: int, runs: int, states: int) -> None:
        """Check ``index`` has covered ``runs`` runs and ``states`` states."""
        self._running[index] = f"{self._labels[index]} ({runs} runs, {states} states)"
        self._show()

    def finish(self, index: int) -> None:
        """Check ``index`` is done."""
        self._running.pop(index, None)
        self._bar.advance()
        if self._running:
            self._show()

    def _show(self) -> None:
        parts, last = [], None
        for i in sorted(self._running):
            file = self._files[i]
            parts.append(self._running[i] if file == last else f"{file}: {self._running[i]}")
            last = file
        self._bar.describe("; ".join(parts))


def _result(
    path: str, job: Job, outcome: Verdict | CheckFailure, traces: Path, trace_name: str
) -> CheckResult:
    """The result of a job, with a verdict's trace written to ``traces / trace_name``."""
    result = CheckResult(
        file=path,
        index=job.index,
        entry=job.entry,
    )
    if isinstance(outcome, CheckFailure):
        return replace(result, failure=outcome)
    if outcome.trace is None:
        return replace(result, verdict=outcome)
    trace_path = str(traces / trace_name)
    _write_trace(traces, trace_path, outcome.trace)
    return replace(result, verdict=outcome, trace_path=trace_path)


def _say_failure(result: CheckResult) -> None:
    """Say on standard error that the check of ``result`` failed: a bug."""
    assert result.failure is not None
    output.stderr().print(
        f"syncguard: internal error while checking {result.file}: "
        f"{result.entry.spec.label()}: {result.failure.message}\n"
        "This is a bug in syncguard; please report it with the command line and "
        "the input files.",
        markup=False,
    )


def trace_name(label: str, job: Job) -> str:
    """The file name of ``job``'s trace, for the file labelled ``label``."""
    return f"{label}.{job.index}.{job.entry.spec.name}.trace.json"


_TRACE_START = re.compile(rb'\A\s*\{\s*"format"\s*:\s*"syncguard-trace/')


def _refuse_foreign_files(files: list[str], inputs: list[_Input], out_dir: Path) -> None:
    """Exit 2 before any work if a trace this run may write would replace a file that is not
    a syncguard trace (a trace of an earlier run is replaced: that is what re-running is)."""
    labels = file_labels(files)
    for f in inputs:
        for job in f.jobs:
            target = out_dir / trace_name(labels[job.file], job)
            try:
                if not target.exists() and not target.is_symlink():
                    continue
                with target.open("rb") as handle:
                    start = handle.read(256) if target.is_file() else b""
            except OSError:
                start = b""
            if not _TRACE_START.match(start):
                raise _usage(
                    f"--out-dir: {target} exists and is not a syncguard trace; not replaced "
                    "(move it, or choose another --out-dir)"
                )


def _write_trace(directory: Path, path: str, trace: Trace) -> None:
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _usage(f"--out-dir: cannot create {directory}: {exc.strerror or exc}") from None
    write_json(path, trace.to_data(), what="trace")


def exit_code(files: list[FileResult]) -> int:
    """docs/design.md §8 for ``verify``: 4 if a check raised; else 2 if a file was bad input;
    else 1 if a check failed (a verdict differs from its ``expect``, or is ``violated`` without
    one); else 3 if a verdict without ``expect`` is ``unknown``; else 0."""
    checks = [c for f in files for c in f.checks]
    if any(c.verdict is None for c in checks):
        return INTERNAL
    if any(f.problems for f in files):
        return BAD_INPUT
    if any(c.failed for c in checks):
        return VIOLATED
    if any(c.expect is None and c.status == "unknown" for c in checks):
        return UNKNOWN
    return OK


def _report(fmt: Format, files: list[FileResult], out_dir: str) -> None:
    if fmt is Format.junit:
        sys.stdout.write(junit_report(files))
    elif fmt is not Format.text:
        data = json_report(files) if fmt is Format.json else sarif_report(files)
        sys.stdout.write(json.dumps(data, indent=1, ensure_ascii=False) + "\n")
    else:
        out = output.stdout()
        if not out.is_terminal:  # a log or a pipe: never truncate a file name or a label
            out = output.console(width=100_000)
        output.print_blocks(out, text_report(files, out_dir))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "verify",
        cls=helptext.Command,
        short_help="Check the properties of scenario files.",
        epilog=EXAMPLES,
    )(verify)
