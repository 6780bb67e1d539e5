"""``syncguard verify FILE...``: check properties, write counterexample traces, report.

Each check runs in a worker process (:mod:`syncguard.verifier.isolate`), so ``--timeout`` is a
hard stop and Ctrl-C exits 130 at once. See ``docs/verify.md`` for the exit-code rules.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, replace
from enum import StrEnum
from pathlib import Path, PurePath
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    SpinnerColumn,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Table

from syncguard.cli import helptext, output
from syncguard.cli.common import write_json
from syncguard.cli.exit_codes import BAD_INPUT, INTERNAL, INTERRUPTED, OK, UNKNOWN, VIOLATED
from syncguard.model.exceptions import Problem, ScenarioError
from syncguard.model.properties import is_property_name
from syncguard.scenario import CheckSpec, Scenario, load_scenario
from syncguard.verifier import PROPERTIES, PropertySpec, Status
from syncguard.verifier.isolate import CheckFailure, IsolatedChecker, Task
from syncguard.verifier.report import (
    CheckResult,
    FileResult,
    json_report,
    junit_report,
    sarif_report,
)
from syncguard.verifier.trace import Trace

NEEDS_AGENT = ("sync", "satisfaction")
NO_AGENT = ("plan", "theorem1", "theorem2")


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
    spec: PropertySpec
    expect: Status | None
    line: int
    column: int


def spec_of(entry: CheckSpec) -> PropertySpec:
    """The property of a scenario's ``check:`` entry."""
    return PropertySpec(
        name=entry.property,
        agent=entry.agent,
        from_step=entry.from_step,
        assume=entry.assume,
        max_steps=entry.max_steps,
        until_sync=entry.until_sync,
    )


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
    if prop in NO_AGENT and agent is not None:
        raise _usage(f"--property {prop} takes no --agent")
    if timeout is not None and not timeout > 0:
        raise _usage(f"--timeout: must be a positive number of seconds, not {timeout:g}")


def _jobs(
    index: int, path: str, sc: Scenario, prop: str | None, agent: str | None
) -> tuple[list[Job], list[Problem]]:
    if prop is not None:
        assert is_property_name(prop), prop  # _options checked it
        names = sc.mission.agent_names
        if agent is not None and agent not in names:
            message = f"unknown agent {agent!r} (agents: {', '.join(names)})"
            return [], [Problem(path, 0, 0, "--agent", message)]
        spec = PropertySpec(name=prop, agent=agent, until_sync=prop == "recoverability")
        return [Job(index, 0, spec, None, 0, 0)], []
    if not sc.checks:
        message = "no check: entries to verify (add some, or give --property)"
        return [], [Problem(path, 0, 0, "check", message)]
    jobs = [Job(index, i, spec_of(c), c.expect, c.line, c.column) for i, c in enumerate(sc.checks)]
    return jobs, []


@contextlib.contextmanager
def _progress(total: int) -> Iterator[Progress | None]:
    console = output.stderr()
    if not console.is_terminal:
        yield None
        return
    progress = Progress(
        SpinnerColumn(),
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    )
    with progress:
        yield progress


EXAMPLES = """\b
Examples:
  syncguard verify scenario.yaml
  syncguard verify *.yaml --property sync --agent A1
  syncguard verify *.yaml --format junit > junit.xml
"""


def verify(
    files: Annotated[
        list[str],
        typer.Argument(
            metavar="FILE", help="Scenario files (format syncguard/1).", show_default=False
        ),
    ],
    prop: Annotated[
        str | None,
        typer.Option(
            "--property",
            metavar="PROPERTY",
            help="Check only this property, with its default parameters, instead of the files' "
            f"check: entries. One of: {', '.join(PROPERTIES)}.",
            show_default=False,
        ),
    ] = None,
    agent: Annotated[
        str | None,
        typer.Option(
            "--agent",
            metavar="AGENT",
            help="The agent of --property: needed by sync and satisfaction; restricts "
            "recoverability to this agent.",
            show_default=False,
        ),
    ] = None,
    fmt: Annotated[
        Format,
        typer.Option(
            "--format",
            metavar="FORMAT",
            help="Report on standard output: text, json, junit or sarif.",
        ),
    ] = Format.text,
    out_dir: Annotated[
        str,
        typer.Option("--out-dir", metavar="DIR", help="Directory for the counterexample traces."),
    ] = "syncguard-traces",
    timeout: Annotated[
        float | None,
        typer.Option(
            "--timeout",
            metavar="SECONDS",
            help="Stop a check still running after this many seconds; its verdict is then unknown.",
            show_default=False,
        ),
    ] = None,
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
    scenarios: list[Scenario | None] = []
    problems: list[list[Problem]] = []
    jobs: list[Job] = []
    for i, path in enumerate(files):
        try:
            sc = load_scenario(path)
        except ScenarioError as exc:
            for problem in exc.problems:
                err.print(output.problem_line(problem))
            scenarios.append(None)
            problems.append(list(exc.problems))
            continue
        found, bad = _jobs(i, path, sc, prop, agent)
        for problem in bad:
            err.print(output.problem_line(problem))
        scenarios.append(sc)
        problems.append(bad)
        jobs.extend(found)
    labels = file_labels(files)
    results: list[list[CheckResult]] = [[] for _ in files]
    traces = Path(out_dir)
    with _progress(len(jobs)) as progress, IsolatedChecker() as checker:
        bar = None if progress is None else progress.add_task("verify", total=len(jobs))
        for job in jobs:
            loaded = scenarios[job.file]
            assert loaded is not None
            what = f"{files[job.file]}: {job.spec.label()}"

            def show(runs: int, states: int, what: str = what) -> None:
                if progress is not None and bar is not None:
                    progress.update(bar, description=f"{what} ({runs} runs, {states} states)")

            if progress is not None and bar is not None:
                progress.update(bar, description=what)
            task = Task(
                loaded.path, loaded.sha256, job.spec, timeout, job.expect, job.line, job.column
            )
            started = time.monotonic()
            try:
                outcome = checker.run(loaded, task, show)
            except KeyboardInterrupt:
                # the worker is already killed; say so, and report nothing as a verdict
                err.print("interrupted", markup=False)
                raise typer.Exit(INTERRUPTED) from None
            if not isinstance(outcome, CheckFailure):  # the time a person waited for it
                outcome = replace(outcome, seconds=time.monotonic() - started)
            verdict = None if isinstance(outcome, CheckFailure) else outcome
            failure = outcome if isinstance(outcome, CheckFailure) else None
            trace_path = None
            if verdict is not None and verdict.trace is not None:
                name = f"{labels[job.file]}.{job.index}.{job.spec.name}.trace.json"
                trace_path = str(traces / name)
                _write_trace(traces, trace_path, verdict.trace)
            if failure is not None:
                err.print(
                    f"syncguard: internal error while checking {what}: {failure.message}\n"
                    "This is a bug in syncguard; please report it with the command line and "
                    "the input files.",
                    markup=False,
                )
            results[job.file].append(
                CheckResult(
                    file=files[job.file],
                    index=job.index,
                    spec=job.spec,
                    expect=job.expect,
                    line=job.line,
                    column=job.column,
                    verdict=verdict,
                    failure=failure,
                    trace_path=trace_path,
                )
            )
            if progress is not None and bar is not None:
                progress.advance(bar)
    file_results = [
        FileResult(
            path=path,
            name=None if sc is None else sc.mission.name,
            sha256=None if sc is None else sc.sha256,
            problems=tuple(problems[i]),
            checks=tuple(results[i]),
        )
        for i, (path, sc) in enumerate(zip(files, scenarios, strict=True))
    ]
    _report(fmt, file_results, out_dir)
    raise typer.Exit(exit_code(file_results))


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


MARKS = {True: "✓", False: "✗", None: "-"}


def summary_table(files: list[FileResult]) -> Table:
    """One row per file × check: file, property, verdict, expect, match mark, time."""
    table = Table(box=None, pad_edge=False, show_edge=False)
    for name, justify in (
        ("file", "left"),
        ("property", "left"),
        ("verdict", "left"),
        ("expect", "left"),
        ("match", "center"),
        ("time", "right"),
    ):
        table.add_column(name, justify=justify)  # type: ignore[arg-type]
    for f in files:
        if f.problems:
            table.add_row(f.path, "(scenario)", "invalid", "", MARKS[False], "")
        for c in f.checks:
            table.add_row(
                f.path,
                c.label,
                c.status,
                c.expect or "",
                MARKS[c.matches] if c.verdict is not None else MARKS[False],
                f"{c.seconds:.2f} s",
            )
    return table


def totals_line(files: list[FileResult], out_dir: str) -> str:
    checks = [c for f in files for c in f.checks]
    counts = Counter(c.status for c in checks)
    order = ("holds", "violated", "vacuous", "unknown", "error")
    parts = [f"{counts[s]} {s}" for s in order if counts[s] or s in ("holds", "violated")]
    expected = [c for c in checks if c.expect is not None]
    text = f"{len(checks)} check(s) in {len(files)} file(s): " + ", ".join(parts)
    if expected:
        good = sum(1 for c in expected if c.matches)
        text += f"; {good} of {len(expected)} as expected"
    bad = sum(1 for f in files if f.problems)
    if bad:
        text += f"; {bad} file(s) with problems"
    written = sum(1 for c in checks if c.trace_path)
    if written:
        text += f"; {written} trace(s) in {out_dir}"
    return text + f"; {sum(c.seconds for c in checks):.2f} s"


def _report(fmt: Format, files: list[FileResult], out_dir: str) -> None:
    if fmt is Format.json:
        sys.stdout.write(json.dumps(json_report(files), indent=1, ensure_ascii=False) + "\n")
        return
    if fmt is Format.junit:
        sys.stdout.write(junit_report(files))
        return
    if fmt is Format.sarif:
        sys.stdout.write(json.dumps(sarif_report(files), indent=1, ensure_ascii=False) + "\n")
        return
    out = output.stdout()
    if not out.is_terminal:  # a log or a pipe: never truncate a file name or a label
        out = Console(soft_wrap=True, highlight=False, width=100_000)
    out.print(summary_table(files))
    notes = [(f, c) for f in files for c in f.checks if c.status != "holds" or c.failed]
    if notes:
        out.print("", markup=False)
    for f, c in notes:
        where = f"{f.path}:{c.line}:{c.column}" if c.line else f.path
        expect = f" (expected {c.expect})" if c.expect is not None and c.matches is False else ""
        out.print(f"{where}: {c.label}: {c.status}{expect}: {c.reason}", markup=False)
        if c.trace_path is not None:
            out.print(f"  trace: {c.trace_path}", markup=False)
    out.print(totals_line(files, out_dir), markup=False)


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command(
        "verify",
        cls=helptext.Command,
        short_help="Check the properties of scenario files.",
        epilog=EXAMPLES,
    )(verify)
