"""``syncguard verify FILE...``: check properties, write counterexample traces, report.

Each check runs in a worker process (:mod:`syncguard.verifier.isolate`), so ``--timeout`` is a
hard stop and Ctrl-C exits 130 at once. See ``docs/verify.md`` for the exit-code rules.
"""

from __future__ import annotations

import json
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path, PurePath
from typing import Annotated

import typer
from rich.console import Console

from syncguard.cli import helptext, output
from syncguard.cli.common import write_json
from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, INTERRUPTED, OK, UNKNOWN, VIOLATED
from syncguard.model.exceptions import Problem, ScenarioError
from syncguard.model.properties import NEEDS_AGENT, TAKES_NO_AGENT, is_property_name
from syncguard.scenario import CheckEntry, Scenario, load_scenario
from syncguard.verifier import PROPERTIES, PropertySpec, Verdict
from syncguard.verifier.isolate import CheckFailure, IsolatedChecker, Task
from syncguard.verifier.report import (
    CheckResult,
    FileResult,
    json_report,
    junit_report,
    sarif_report,
)
from syncguard.verifier.trace import Trace
from syncguard.views.progress import progress_bar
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


def file_labels(paths: list[str]) -> list[str]:
    """A distinct name per file for trace files: its stem, with parent directories prefixed
    (``fig2_demo-scenario``) where stems collide."""
    parts = [PurePath(p).with_suffix("").parts or (p,) for p in paths]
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


def _options(prop: str | None, agent: str | None, timeout: float | None) -> None:
    if prop is not None and prop not in PROPERTIES:
        raise _usage(f"--property: unknown property {prop!r} (one of: {', '.join(PROPERTIES)})")
    if prop is None and agent is not None:
        raise _usage("--agent only applies with --property")
    if prop in NEEDS_AGENT and agent is None:
        raise _usage(f"--property {prop} needs --agent AGENT")
    if prop in TAKES_NO_AGENT and agent is not None:
        raise _usage(f"--property {prop} takes no --agent")
    if timeout is not None and not timeout > 0:
        raise _usage(f"--timeout: must be a positive number of seconds, not {timeout:g}")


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
        help="Stop a check still running after this many seconds; its verdict is then unknown.",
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
) -> None:
    """Check the properties of scenario files and report the verdicts.

    Checks each file's check: entries (or only --property), writes a counterexample trace for
    each violation to --out-dir and prints a summary.

    Exit status: 0 if every verdict matches its expect (a check without expect must hold); 1
    if one differs or is violated; 3 if the rest is fine but some verdict is unknown; 2 for bad
    input; 4 for an internal error; 130 when interrupted.
    """
    _options(prop, agent, timeout)
    err = output.stderr()
    inputs = [_load(err, i, path, prop, agent, plans) for i, path in enumerate(files)]
    results = _check_all(files, inputs, timeout, Path(out_dir))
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
    return _Input(scenario, problems, jobs)


def _check_all(
    files: list[str], inputs: list[_Input], timeout: float | None, traces: Path
) -> list[list[CheckResult]]:
    """Run every job in the worker, in order, writing traces to ``traces``; the results by
    file."""
    jobs = [job for f in inputs for job in f.jobs]
    labels = file_labels(files)
    results: list[list[CheckResult]] = [[] for _ in files]
    with progress_bar(output.stderr(), "verify", len(jobs)) as bar, IsolatedChecker() as checker:
        for job in jobs:
            scenario = inputs[job.file].scenario
            assert scenario is not None
            what = f"{files[job.file]}: {job.entry.spec.label()}"

            def show(runs: int, states: int, what: str = what) -> None:
                bar.describe(f"{what} ({runs} runs, {states} states)")

            bar.describe(what)
            outcome = _check(checker, scenario, job, timeout, show)
            trace_name = f"{labels[job.file]}.{job.index}.{job.entry.spec.name}.trace.json"
            results[job.file].append(_result(files[job.file], job, outcome, traces, trace_name))
            bar.advance()
    return results


def _check(
    checker: IsolatedChecker,
    scenario: Scenario,
    job: Job,
    timeout: float | None,
    show: Callable[[int, int], None],
) -> Verdict | CheckFailure:
    """Run one job; Ctrl-C exits 130 at once."""
    task = Task(scenario.path, scenario.sha256, job.entry, timeout)
    started = time.monotonic()
    try:
        outcome = checker.run(scenario, task, show)
    except KeyboardInterrupt:
        # the worker is already killed; say so, and report nothing as a verdict
        output.stderr().print("interrupted", markup=False)
        raise typer.Exit(INTERRUPTED) from None
    if isinstance(outcome, CheckFailure):
        return outcome
    return replace(outcome, seconds=time.monotonic() - started)  # the time a person waited


def _result(
    path: str, job: Job, outcome: Verdict | CheckFailure, traces: Path, trace_name: str
) -> CheckResult:
    """The result of a job: a verdict's trace written to ``traces / trace_name``, a failure
    said on standard error."""
    result = CheckResult(
        file=path,
        index=job.index,
        entry=job.entry,
    )
    if isinstance(outcome, CheckFailure):
        output.stderr().print(
            f"syncguard: internal error while checking {path}: {job.entry.spec.label()}: "
            f"{outcome.message}\n"
            "This is a bug in syncguard; please report it with the command line and "
            "the input files.",
            markup=False,
        )
        return replace(result, failure=outcome)
    if outcome.trace is None:
        return replace(result, verdict=outcome)
    trace_path = str(traces / trace_name)
    _write_trace(traces, trace_path, outcome.trace)
    return replace(result, verdict=outcome, trace_path=trace_path)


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
            out = Console(soft_wrap=True, highlight=False, width=100_000)
        output.print_blocks(out, text_report(files, out_dir))


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "verify",
        cls=helptext.Command,
        short_help="Check the properties of scenario files.",
        epilog=EXAMPLES,
    )(verify)
