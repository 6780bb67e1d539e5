"""Loading a scenario file: safe YAML, shape validation, semantic checks, the model mission.

Every problem of a file is collected and raised at once as a
:class:`~syncguard.model.ScenarioError`; nothing in the file is executed.
"""

from __future__ import annotations

import hashlib
import os
import re
import stat

from pydantic import ValidationError

from syncguard.model.exceptions import ModelError, Problem, ScenarioError
from syncguard.scenario.build import build_checks, build_estimates, build_mission
from syncguard.scenario.checks import SemanticChecker
from syncguard.scenario.document import Scenario
from syncguard.scenario.errors import describe, pydantic_problems
from syncguard.scenario.schema import FORMAT, ScenarioSpec
from syncguard.scenario.yaml_nodes import LocatedDocument, compose_located

_VERSION = re.compile(r"^syncguard/(\d+)$")

MAX_FILE_BYTES = 8 * 1024 * 1024
"""Largest scenario file read (8 MiB), checked before anything is parsed."""

MAX_PROBLEMS = 1000
"""Most problems reported for one file; one more line says how many were left out."""


def _too_big(filename: str, size: int | None) -> ScenarioError:
    limit = f"the limit of {MAX_FILE_BYTES // (1024 * 1024)} MiB"
    if size is None:
        message = f"file is larger than {limit}"
    else:
        message = f"file is {size} bytes, larger than {limit}"
    return ScenarioError([Problem(filename, 0, 0, "", message)])


def _check_format(doc: LocatedDocument, filename: str) -> tuple[list[Problem], bool]:
    """Problems with the ``format`` key, and whether reading may go on."""
    data = doc.data
    assert isinstance(data, dict)
    if "format" not in data:
        line, col = doc.value_position(())
        message = f"missing required key 'format' (use {FORMAT})"
        return [Problem(filename, line, col, "format", message)], True
    value = data["format"]
    line, col = doc.value_position(("format",))
    if value == FORMAT:
        return [], True
    match = _VERSION.match(value) if isinstance(value, str) else None
    if match and int(match.group(1)) > 1:
        message = f"unsupported format version {value!r}: this syncguard reads {FORMAT} only"
        return [Problem(filename, line, col, "format", message)], False
    message = f"must be {FORMAT!r}, not {describe(value)}"
    return [Problem(filename, line, col, "format", message)], match is not None


def _sorted(problems: list[Problem]) -> list[Problem]:
    """Unique problems by position, repeats collapsed (:func:`_collapsed`); past
    :data:`MAX_PROBLEMS`, a count of the rest."""
    unique = _collapsed(sorted(dict.fromkeys(problems), key=lambda p: (p.line, p.column)))
    if len(unique) <= MAX_PROBLEMS:
        return unique
    rest = len(unique) - MAX_PROBLEMS
    first = unique[0].file
    note = f"{rest} more problem(s) not shown (only the first {MAX_PROBLEMS} are reported)"
    return [*unique[:MAX_PROBLEMS], Problem(first, 0, 0, "", note)]


REPEATS_SHOWN = 5
"""How many problems with the same message under the same parent field are listed."""

_LAST_STEP = re.compile(r"(?:\[\d+\]|\.[^.\[]*)$")


def _collapsed(problems: list[Problem]) -> list[Problem]:
    """The first :data:`REPEATS_SHOWN` problems of each (parent field, message) group, then
    one line for the rest of the group, where its first hidden member was.

    Ten thousand nodes written ``n1:`` without coordinates are one mistake, not ten thousand:
    collapsing them keeps a different problem (the cause, often) in sight, not after them.
    """
    groups: dict[tuple[str, str], list[Problem]] = {}
    kept: list[Problem | tuple[str, str]] = []
    for problem in problems:
        key = (_LAST_STEP.sub("", problem.field), problem.message)
        members = groups.setdefault(key, [])
        members.append(problem)
        if len(members) <= REPEATS_SHOWN:
            kept.append(problem)
        elif len(members) == REPEATS_SHOWN + 1:
            kept.append(key)  # the summary line goes here
    result: list[Problem] = []
    for item in kept:
        if isinstance(item, Problem):
            result.append(item)
            continue
        parent, message = item
        hidden = groups[item][REPEATS_SHOWN:]
        where = hidden[0]
        note = f"{len(hidden)} more with the same problem: {message}"
        result.append(Problem(where.file, where.line, where.column, parent, note))
    return result


def _parse(text: str, filename: str, sha256: str) -> Scenario:
    doc, problems = compose_located(text, filename)
    if doc is None:
        raise ScenarioError(_sorted(problems))
    if not isinstance(doc.data, dict):
        line, col = doc.value_position(())
        problems.append(
            Problem(
                filename,
                line,
                col,
                "",
                f"the top level must be a mapping of scenario keys, not {describe(doc.data)}",
            )
        )
        raise ScenarioError(_sorted(problems))
    format_problems, go_on = _check_format(doc, filename)
    problems.extend(format_problems)
    if not go_on:
        raise ScenarioError(_sorted(problems))
    spec: ScenarioSpec | None = None
    bad: set[tuple[str | int, ...]] = set()
    try:
        spec = ScenarioSpec.model_validate(doc.data)
    except ValidationError as exc:
        errors = [e for e in exc.errors(include_url=False) if tuple(e["loc"])[:1] != ("format",)]
        shape, bad = pydantic_problems(ScenarioSpec, errors, doc, filename)
        problems.extend(shape)
        bad.add(("format",))
    problems.extend(SemanticChecker(doc, filename, bad).run())
    if problems or spec is None:
        raise ScenarioError(_sorted(problems))
    try:
        mission = build_mission(spec)
    except ModelError as exc:
        # The semantic checks should have caught it; still report it located, never raw.
        raise ScenarioError([Problem(filename, 1, 1, "", f"inconsistent scenario: {exc}")]) from exc
    return Scenario(
        mission=mission,
        checks=build_checks(spec, doc),
        path=filename,
        sha256=sha256,
        text=text,
        estimates=build_estimates(spec, doc),
    )


def parse_scenario(text: str, filename: str = "<string>") -> Scenario:
    """Parse and validate scenario text.

    Parameters
    ----------
    text
        The YAML source of a ``format: syncguard/1`` scenario.
    filename
        The name used in problems and stored as :attr:`Scenario.path`.

    Returns
    -------
    Scenario
        The mission, the ``check:`` entries, and the text with its SHA-256 (of its UTF-8 bytes).

    Raises
    ------
    syncguard.model.ScenarioError
        With every located problem found (syntax, unknown or duplicate keys, types, ranges,
        dangling names, disturbances outside the envelope, ...).
    """
    try:
        raw = text.encode("utf-8")
    except UnicodeEncodeError as exc:
        message = f"not valid Unicode text ({exc.reason} at offset {exc.start})"
        raise ScenarioError([Problem(filename, 0, 0, "", message)]) from None
    if len(raw) > MAX_FILE_BYTES:
        raise _too_big(filename, len(raw))
    return _parse(text, filename, hashlib.sha256(raw).hexdigest())


def _kind(mode: int) -> str:
    """What a file of ``mode`` that is not a regular file is, in words."""
    kinds = (
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    )
    return next((what for test, what in kinds if test(mode)), "a special file")


def _not_regular(filename: str, mode: int) -> ScenarioError:
    if stat.S_ISDIR(mode):
        return ScenarioError([Problem(filename, 0, 0, "", "is a directory, not a file")])
    message = f"not a regular file ({_kind(mode)})"
    return ScenarioError([Problem(filename, 0, 0, "", message)])


def read_scenario_bytes(path: str | os.PathLike[str]) -> bytes:
    """The bytes of a scenario file: a regular file of at most :data:`MAX_FILE_BYTES`.

    The file is checked before it is opened (``stat``) and again once open (``fstat``, the
    same file whatever was renamed in between); it is opened without blocking, so a named
    pipe put in its place never hangs, and read no further than the limit. A device, pipe,
    socket or directory is refused unread, so no error can show what such a file holds.

    Parameters
    ----------
    path
        The file to read.

    Returns
    -------
    bytes
        Its content, as stored (no decoding).

    Raises
    ------
    syncguard.model.ScenarioError
        One problem at line 0: no such file, a directory, not a regular file, larger than
        :data:`MAX_FILE_BYTES`, or cannot be read (the system's reason).
    """
    filename = os.fspath(path)
    if "\0" in filename:
        message = "not a valid file name (it holds a NUL character)"
        raise ScenarioError([Problem(filename, 0, 0, "", message)])
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        info = os.stat(filename)
        if not stat.S_ISREG(info.st_mode):
            raise _not_regular(filename, info.st_mode)
        if info.st_size > MAX_FILE_BYTES:
            raise _too_big(filename, info.st_size)
        fd = os.open(filename, flags)
        with open(fd, "rb", closefd=True) as handle:
            info = os.fstat(handle.fileno())
            if not stat.S_ISREG(info.st_mode):  # replaced between stat and open
                raise _not_regular(filename, info.st_mode)
            if info.st_size > MAX_FILE_BYTES:
                raise _too_big(filename, info.st_size)
            raw = handle.read(MAX_FILE_BYTES + 1)  # the file may grow while read
    except FileNotFoundError:
        missing = "no such file" if filename else "no such file (the file name is empty)"
        raise ScenarioError([Problem(filename, 0, 0, "", missing)]) from None
    except IsADirectoryError:  # pragma: no cover - stat says so first
        raise ScenarioError([Problem(filename, 0, 0, "", "is a directory, not a file")]) from None
    except OSError as exc:
        raise ScenarioError(
            [Problem(filename, 0, 0, "", f"cannot read: {exc.strerror or exc}")]
        ) from None
    if len(raw) > MAX_FILE_BYTES:
        raise _too_big(filename, None)
    return raw


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read, parse and validate a scenario file.

    Parameters
    ----------
    path
        The file to read (UTF-8, an optional byte-order mark is ignored): a regular file, read
        as :func:`read_scenario_bytes` does.

    Returns
    -------
    Scenario
        As :func:`parse_scenario`; :attr:`Scenario.sha256` is of the file's bytes.

    Raises
    ------
    syncguard.model.ScenarioError
        As :func:`parse_scenario`; a file that cannot be read, is not a regular file (a
        directory, a device, a named pipe, a socket), is larger than :data:`MAX_FILE_BYTES` or
        is not UTF-8 gives one problem at line 0, and nothing of its content.
    """
    filename = os.fspath(path)
    return scenario_from_bytes(read_scenario_bytes(filename), filename)


def scenario_from_bytes(raw: bytes, filename: str = "<bytes>") -> Scenario:
    """Decode, parse and validate the bytes of a scenario file (as
    :func:`read_scenario_bytes` gives them).

    Parameters
    ----------
    raw
        The file's bytes: UTF-8, an optional byte-order mark is ignored.
    filename
        The name used in problems and stored as :attr:`Scenario.path`.

    Returns
    -------
    Scenario
        As :func:`parse_scenario`; :attr:`Scenario.sha256` is of ``raw``.

    Raises
    ------
    syncguard.model.ScenarioError
        As :func:`parse_scenario`; bytes that are more than :data:`MAX_FILE_BYTES` or not
        UTF-8 give one problem at line 0.
    """
    if len(raw) > MAX_FILE_BYTES:
        raise _too_big(filename, len(raw))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        message = f"not UTF-8 text (invalid byte at offset {exc.start})"
        raise ScenarioError([Problem(filename, 0, 0, "", message)]) from None
    return _parse(text, filename, hashlib.sha256(raw).hexdigest())
