"""Helpers of the fuzz harness (tests/test_fuzz_harness.py): seeded random sources, bounded
in-process runs of the command line, the oracles every output must pass, and the processes a
run leaves behind.

Nothing here knows a mutation: the harness builds its inputs, these helpers run them and judge
what came out.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import random
import re
import resource
import signal
import threading
import time
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from types import FrameType
from typing import Any

import pytest

from syncguard.cli.main import run

SECRET_MARKERS = ("root:x:", "root:*:", "daemon:x:", "/bin/bash\n", "/usr/sbin/nologin")
"""Pieces of ``/etc/passwd`` that no output may echo (the harness points traces at it)."""

MEMORY_GROWTH_LIMIT = 1024 * 1024 * 1024
"""Most the peak resident size of the test process may grow in one command (1 GiB)."""


def derived_rng(seed: int, *names: object) -> random.Random:
    """A ``random.Random`` of its own for ``names`` under ``seed``: adding a case or a source
    never changes another's draws."""
    key = "\x1f".join(str(n) for n in names).encode("utf-8", "surrogatepass")
    return random.Random(seed ^ zlib.crc32(key))


class Hang(BaseException):
    """Raised by the watchdog in the test's main thread when a command runs past its hard
    limit. A ``BaseException`` so that no ``except Exception`` in the code under test eats it."""


@contextlib.contextmanager
def watchdog(seconds: float) -> Iterator[None]:
    """Raise :class:`Hang` in the main thread after ``seconds`` (``SIGALRM``; a blocking
    ``open`` or ``read`` is interrupted by it too). The previous handler and timer come back."""

    def fire(signum: int, frame: FrameType | None) -> None:
        raise Hang(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB


@dataclass
class Call:
    """One in-process run of ``syncguard ARGS``: its exit code (``None`` if an exception
    escaped :func:`syncguard.cli.main.run`), output, time and peak memory growth."""

    args: list[str]
    code: int | None
    out: str
    err: str
    seconds: float
    memory_growth: int
    escaped: str | None = None
    files: dict[str, str] = field(default_factory=dict)
    """Text of the files the command wrote that the caller asked to be judged too."""
    children: list[int] = field(default_factory=list)
    """Processes this process started that are still alive after the command (and a grace)."""

    @property
    def output(self) -> str:
        return self.out + self.err

    def command_line(self) -> str:
        return "syncguard " + " ".join(_shell_quote(a) for a in self.args)

    def summary(self, limit: int = 1500) -> str:
        text = self.output
        if len(text) > limit:
            text = text[: limit // 2] + "\n[...]\n" + text[-limit // 2 :]
        return f"$ {self.command_line()}\nexit {self.code} in {self.seconds:.2f} s\n{text}"


def _shell_quote(arg: str) -> str:
    if arg and re.fullmatch(r"[\w@%+=:,./-]+", arg):
        return arg
    return "'" + arg.replace("'", "'\\''") + "'"


def run_cli(
    capsys: pytest.CaptureFixture[str], args: Sequence[str], *, hard_limit: float = 30.0
) -> Call:
    """Run ``syncguard ARGS`` in this process, timed, under a :func:`watchdog`. An exception
    that escapes ``run`` (it must never happen) is recorded, not raised."""
    capsys.readouterr()
    before = _peak_rss_bytes()
    start = time.monotonic()
    code: int | None = None
    escaped = None
    try:
        with watchdog(hard_limit):
            code = run(list(args))
    except Hang as exc:
        escaped = f"hang: {exc}"
    except BaseException as exc:  # SystemExit too: the harness reports whatever escapes
        escaped = f"{type(exc).__name__}: {exc}"
    seconds = time.monotonic() - start
    captured = capsys.readouterr()
    call = Call(
        list(args), code, captured.out, captured.err, seconds, _peak_rss_bytes() - before, escaped
    )
    deadline = time.monotonic() + 3
    while (left := descendants()) and time.monotonic() < deadline:
        time.sleep(0.05)
    call.children = left
    return call


# -- oracles ----------------------------------------------------------------------------------
INTERNAL_ERROR = re.compile(r"internal error:")
"""How a bug is reported (``syncguard: internal error: ...``, a check's ``error: internal error:
...``); the help's "4 internal error (a bug ...)" is not one."""

TERMINAL_LINK = re.compile(r"\x1b\]8;")
"""An OSC 8 hyperlink: a live link in a terminal."""


def problems_of(
    call: Call, *, codes: Sequence[int], budget: float, secret: bool = True
) -> list[str]:
    """What is wrong with ``call``: an exit code not in ``codes``, an escaped exception, a
    traceback or internal error, a run past ``budget`` seconds, memory growth past
    :data:`MEMORY_GROWTH_LIMIT`, a live terminal link, or (``secret``) a piece of
    ``/etc/passwd``."""
    found = []
    if call.escaped is not None:
        found.append(f"an exception escaped: {call.escaped}")
    elif call.code not in codes:
        found.append(f"exit {call.code} (allowed: {sorted(codes)})")
    if "Traceback" in call.output:
        found.append("a traceback in the output")
    if INTERNAL_ERROR.search(call.output):
        found.append("'internal error:' in the output")
    if call.seconds > budget:
        found.append(f"took {call.seconds:.1f} s (budget {budget} s)")
    if call.memory_growth > MEMORY_GROWTH_LIMIT:
        found.append(f"peak memory grew by {call.memory_growth // 2**20} MiB")
    if call.children:
        found.append(f"processes left alive: {[(p, command_of(p)[:60]) for p in call.children]}")
    if TERMINAL_LINK.search(call.output):
        found.append("a terminal hyperlink (OSC 8) in the output")
    for name, text in [("output", call.output), *call.files.items()] if secret else []:
        for marker in SECRET_MARKERS:
            if marker in text:
                found.append(f"{name} echoes /etc/passwd ({marker!r})")
    return found


LINK_TAGS = {"image", "img", "script", "foreignobject", "iframe", "feimage", "object", "embed"}
"""Elements of an SVG that load or run something. ``<a>`` is not among them: graphviz wraps
every node and edge in an ``<a xlink:title=...>`` for its tooltip, which links nowhere; an
``<a>`` (or any element) with an ``href`` is a link and is refused below."""

ANCHOR_ATTRIBUTES = {"title", "{http://www.w3.org/1999/xlink}title"}
"""The attributes graphviz gives its tooltip anchors."""


def svg_problems(svg: str) -> list[str]:
    """Live links in an SVG, found by walking it as XML: a link or loading element, an
    ``href`` (any namespace), an event handler attribute or a ``javascript:`` value."""
    try:
        root = ET.fromstring(svg)
    except ET.ParseError as exc:
        return [f"the SVG is not well-formed XML: {exc}"]
    found = []
    for element in root.iter():
        tag = str(element.tag).rsplit("}", 1)[-1].lower()
        if tag in LINK_TAGS:
            found.append(f"a <{tag}> element {dict(element.attrib)}")
        if tag == "a" and set(element.attrib) - ANCHOR_ATTRIBUTES:
            found.append(f"an <a> element with {dict(element.attrib)}")
        for key, value in element.attrib.items():
            local = key.rsplit("}", 1)[-1].lower()
            if local == "href" or local.startswith("on"):
                found.append(f"attribute {key}={value!r} on <{tag}>")
            if "javascript:" in value.lower() and key not in ANCHOR_ATTRIBUTES:  # a tooltip is text
                found.append(f"a javascript: value in {key} of <{tag}>")
    return found


def svg_text(svg: str) -> str:
    """All text of an SVG's ``<text>`` and ``<title>`` elements, joined."""
    root = ET.fromstring(svg)
    parts = []
    for element in root.iter():
        if str(element.tag).rsplit("}", 1)[-1] in ("text", "title"):
            parts.append(element.text or "")
    return "\n".join(parts)


class _Tags(HTMLParser):
    """Every start tag of an HTML page with its attributes, and each script's raw text."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.scripts: list[tuple[dict[str, str | None], str]] = []
        self._script: dict[str, str | None] | None = None
        self._text: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if tag == "script":
            self._script, self._text = dict(attrs), []

    def handle_data(self, data: str) -> None:
        if self._script is not None:
            self._text.append(data)

    def handle_endtag(self, tag: str) -> None:
        if tag == "script" and self._script is not None:
            self.scripts.append((self._script, "".join(self._text)))
            self._script = None


def html_tags(page: str) -> _Tags:
    parser = _Tags()
    parser.feed(page)
    parser.close()
    return parser


VIEWER_TAGS = {
    "html", "head", "meta", "title", "style", "body", "header", "div", "span", "button",
    "input", "label", "select", "main", "section", "svg", "h2", "table", "thead", "tr", "th",
    "tbody", "p", "script",
}  # fmt: skip
"""The elements of the viewer template (``views/viewer_assets/viewer.html``)."""


def viewer_problems(page: str) -> tuple[list[str], Any]:
    """What is wrong with a viewer page, and its embedded trace data (``None`` if missing):
    exactly one ``<script type="application/json" id="trace-data">`` whose text is JSON, one
    other (plain) script, no element outside the template's, no link or event handler."""
    found: list[str] = []
    tags = html_tags(page)
    data_scripts = [
        text
        for attrs, text in tags.scripts
        if attrs.get("id") == "trace-data" and attrs.get("type") == "application/json"
    ]
    others = [attrs for attrs, _ in tags.scripts if attrs.get("id") != "trace-data"]
    data = None
    if len(data_scripts) != 1:
        found.append(f"{len(data_scripts)} trace-data scripts, not 1")
    else:
        try:
            data = json.loads(data_scripts[0])
        except ValueError as exc:
            found.append(f"the trace data is not JSON: {exc}")
    if len(others) != 1 or others[0]:
        found.append(f"other scripts than the viewer's one plain <script>: {others}")
    count = len(re.findall(r"<script\b", page, re.I))
    if count != 2:
        found.append(f"{count} '<script' in the page, not 2")
    for tag, attrs in tags.tags:
        if tag not in VIEWER_TAGS:
            found.append(f"an unexpected <{tag}> element {attrs}")
        for key, value in attrs.items():
            if key in ("href", "src", "xlink:href") or key.startswith("on"):
                found.append(f"attribute {key}={value!r} on <{tag}>")
    return found, data


def strings_in(value: Any) -> Iterator[str]:
    """Every string (keys too) in a parsed JSON value, iteratively."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            yield item
        elif isinstance(item, dict):
            for key, sub in item.items():
                yield str(key)
                stack.append(sub)
        elif isinstance(item, list):
            stack.extend(item)


# -- JSON values ------------------------------------------------------------------------------
def same_json(a: Any, b: Any) -> bool:
    """Equal as JSON values: ``1`` and ``1.0`` are one number, but ``true`` is not ``1`` and
    ``0`` is not ``false`` (Python's ``==`` says they are)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_json(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_json(x, y) for x, y in zip(a, b, strict=True))
    return type(a) is type(b) and a == b


def json_differences(a: Any, b: Any, path: str = "", limit: int = 8) -> list[str]:
    """Where ``a`` and ``b`` differ (JSON paths), at most ``limit``."""
    out: list[str] = []

    def walk(x: Any, y: Any, where: str) -> None:
        if len(out) >= limit:
            return
        if isinstance(x, dict) and isinstance(y, dict):
            for key in sorted(set(x) | set(y), key=str):
                if key not in x or key not in y:
                    out.append(f"{where}.{key}: {'missing' if key not in x else 'added'}")
                else:
                    walk(x[key], y[key], f"{where}.{key}")
        elif isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
            for i, (p, q) in enumerate(zip(x, y, strict=True)):
                walk(p, q, f"{where}[{i}]")
        elif not same_json(x, y):
            shown = repr(y)
            out.append(f"{where or '(top)'}: {repr(x)[:60]} -> {shown[:60]}")

    walk(a, b, path)
    return out


# -- named pipes ------------------------------------------------------------------------------
class FifoWatch:
    """Reads a FIFO while a command runs (a command that writes into it would otherwise wait
    for a reader, as ``echo x > fifo`` does), and counts how often something opened it for
    writing. The FIFO is held by an ``O_PATH`` descriptor, so a command that renames a file over
    it (an atomic write) does not strand the reader (Linux)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = os.fspath(path)
        self.writers = 0
        self._stop = False
        self._handle = -1
        self._thread: threading.Thread | None = None

    def _fifo(self) -> str:
        return f"/proc/self/fd/{self._handle}"

    def _drain(self) -> None:
        while True:
            fd = os.open(self._fifo(), os.O_RDONLY)  # until a writer opens it
            try:
                if self._stop:
                    return
                self.writers += 1
                while os.read(fd, 1 << 16):
                    pass
            finally:
                os.close(fd)

    def __enter__(self) -> FifoWatch:
        self._handle = os.open(self.path, os.O_PATH)
        self._thread = threading.Thread(target=self._drain, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop = True
        with contextlib.suppress(OSError):  # wakes the reader: it is there, so no ENXIO
            os.close(os.open(self._fifo(), os.O_WRONLY | os.O_NONBLOCK))
        if self._thread is not None:
            self._thread.join(5)
        os.close(self._handle)


# -- processes --------------------------------------------------------------------------------
def processes_with_marker(marker: str) -> list[int]:
    """Live (not zombie) processes whose environment holds ``marker`` (a unique value the test
    set in the environment of what it started: every descendant inherits it)."""
    needle = marker.encode()
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if needle not in (entry / "environ").read_bytes():
                continue
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        if stat[stat.rindex(")") + 2 :].split()[0] != "Z":
            found.append(int(entry.name))
    return found


def _parents() -> dict[int, int]:
    out = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                text = (entry / "stat").read_text()
            except OSError:
                continue
            fields = text[text.rindex(")") + 2 :].split()
            if fields[0] != "Z":
                out[int(entry.name)] = int(fields[1])
    return out


def descendants(root: int | None = None) -> list[int]:
    """Live descendants of ``root`` (this process), but multiprocessing's resource tracker
    (started once, kept for the life of the process by design)."""
    parents = _parents()
    found: list[int] = []
    frontier = [os.getpid() if root is None else root]
    while frontier:
        pid = frontier.pop()
        kids = [child for child, parent in parents.items() if parent == pid]
        found += kids
        frontier += kids
    return [p for p in found if "resource_tracker" not in command_of(p)]


def command_of(pid: int) -> str:
    try:
        raw = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return "?"
    return raw.replace(b"\0", b" ").decode("utf-8", "replace").strip()


__all__ = [
    "Call",
    "FifoWatch",
    "Hang",
    "derived_rng",
    "descendants",
    "html_tags",
    "json_differences",
    "problems_of",
    "processes_with_marker",
    "run_cli",
    "same_json",
    "strings_in",
    "svg_problems",
    "svg_text",
    "viewer_problems",
    "watchdog",
]
