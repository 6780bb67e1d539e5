"""Safe YAML reading with source positions, without recursion.

The scenario loader never lets PyYAML construct Python objects from a document. It reads the
*event stream* of the document (libyaml's parser when PyYAML has it, else PyYAML's own; both
are state machines, not recursive) and builds plain data (``dict``/``list``/``str``/``int``/
``float``/``bool``/``None``) together with a map from each value's path to its position, with
an explicit stack: no input, however deeply nested, can overflow Python's recursion limit, and
nesting deeper than :data:`MAX_DEPTH` is refused before anything else walks the data.
Duplicate keys, non-scalar keys, runaway alias expansion and recursive aliases are reported as
located problems instead of being silently accepted.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import yaml
from yaml.constructor import SafeConstructor
from yaml.events import (
    AliasEvent,
    DocumentStartEvent,
    MappingEndEvent,
    MappingStartEvent,
    ScalarEvent,
    SequenceEndEvent,
    SequenceStartEvent,
    StreamEndEvent,
)

from syncguard.model.exceptions import Problem

PathElem = str | int
Path = tuple[PathElem, ...]
Position = tuple[int, int]

MAX_NODES = 200_000
"""Upper bound on values in a document, counted after alias expansion ("billion laughs")."""

MAX_DEPTH = 64
"""Deepest nesting of lists and mappings accepted (the top-level mapping is level 1)."""

MAX_NUMBER_CHARS = 1000
"""Longest integer or float literal accepted (longer ones are slow to convert, never meant)."""

_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_STR = "tag:yaml.org,2002:str"
_SCALAR_TAGS = {_INT, _FLOAT, "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null"}

HAS_LIBYAML: bool = bool(getattr(yaml, "__with_libyaml__", False))
"""Whether PyYAML's fast libyaml parser is available (it is used when it is)."""


def default_loader() -> type[Any]:
    """The safe loader class used to read the event stream: libyaml's if available."""
    return yaml.CSafeLoader if HAS_LIBYAML else yaml.SafeLoader


def format_path(path: Path) -> str:
    """Render a path as the dotted field name used in messages.

    Parameters
    ----------
    path
        Mapping keys and sequence indices from the document root.

    Returns
    -------
    str
        For example ``agents.A1.energy.capacity`` or ``tasks[0].at[1]``; a key holding a
        control character is shown escaped (``agents.U\\x1b[31m``), never raw.
    """
    out = ""
    for elem in path:
        if isinstance(elem, int) and not isinstance(elem, bool):
            out += f"[{elem}]"
        else:
            out += ("." if out else "") + _inert(str(elem))
    return out


_CONTROL = re.compile("[\\x00-\\x1f\\x7f-\\x9f\\u202a-\\u202e\\u2066-\\u2069]")


def _inert(text: str) -> str:
    """``text`` with each control character or bidirectional override as a ``\\x..`` or
    ``\\u....`` escape, so that printing it cannot act on a terminal."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], text)


def _short_path(path: Path, keep: int = 8) -> str:
    """``format_path`` of at most ``keep`` elements, ``...`` marking the rest."""
    for i, elem in enumerate(path):
        if isinstance(elem, int) and elem < 0:
            path = path[:i]
            break
    if len(path) <= keep:
        return format_path(path)
    return format_path(path[:keep]) + "..."


def depth_message() -> str:
    """The message for a value nested too deeply."""
    return f"nesting deeper than {MAX_DEPTH} levels"


@dataclass
class LocatedDocument:
    """Plain data of a YAML document plus the positions of its values and keys.

    ``values[path]`` is the 1-based ``(line, column)`` where the value at ``path`` starts;
    ``keys[path]`` is where the mapping key that leads to ``path`` starts.
    """

    data: Any
    values: dict[Path, Position] = field(default_factory=dict)
    keys: dict[Path, Position] = field(default_factory=dict)

    def value_position(self, path: Path) -> Position:
        """Position of the value at ``path``, or of its nearest ancestor that exists."""
        for n in range(len(path), -1, -1):
            pos = self.values.get(path[:n])
            if pos is not None:
                return pos
        return (1, 1)

    def key_position(self, path: Path) -> Position:
        """Position of the key leading to ``path`` (the value's position when there is no key)."""
        pos = self.keys.get(path)
        return pos if pos is not None else self.value_position(path)


class _Fatal(Exception):
    """Stop reading: the document cannot be used (the problem is already recorded)."""


_NO_KEY = object()

# Path elements of values that are not part of the document (a rejected key, its value);
# real sequence indices are never negative.
_KEY_MARK = -1
_VALUE_MARK = -2


class _Frame:
    """An open list or mapping while reading the event stream."""

    __slots__ = (
        "anchor",
        "bad_key",
        "child",
        "container",
        "count0",
        "first",
        "ghost",
        "height",
        "is_key",
        "k0",
        "key",
        "path",
        "pos",
        "v0",
    )

    def __init__(
        self, container: Any, path: Path, pos: Position, ghost: bool, is_key: bool
    ) -> None:
        self.container = container
        self.path = path
        self.pos = pos
        self.ghost = ghost  # not part of the document (a rejected key or its value)
        self.is_key = is_key  # this collection stands where a mapping key belongs
        self.anchor: str | None = None
        self.height = 0  # nesting levels below this one
        self.count0 = 0
        self.v0 = 0
        self.k0 = 0
        # mappings: the pending key (or _NO_KEY), whether it was rejected, the child's path
        self.key: Any = _NO_KEY
        self.bad_key = False
        self.child: Path = ()
        self.first: dict[Any, Position] = {}


@dataclass
class _Anchor:
    value: Any
    pos: Position
    path: Path
    scalar: bool
    key: Any  # the value as a mapping key (scalars only)
    size: int
    height: int
    values: tuple[int, int]
    keys: tuple[int, int]


class _Reader:
    """Builds plain data and positions from one loader's event stream, iteratively."""

    def __init__(self, filename: str) -> None:
        self.filename = filename
        self.problems: list[Problem] = []
        self.count = 0
        self.values: list[tuple[Path, Position, bool]] = []
        self.keys: list[tuple[Path, Position, bool]] = []
        self.stack: list[_Frame] = []
        self.anchors: dict[str, _Anchor] = {}
        self.open_anchors: dict[str, Position] = {}
        self.deep_reported = False
        self._constructor = SafeConstructor()
        self._tags: dict[str, str] = {}
        self._built: dict[tuple[str, str], tuple[Any, str | None]] = {}
        self._plain: dict[str, Any] = {}  # untagged plain scalars read without a problem

    # -- problems -------------------------------------------------------------------------
    def problem(self, pos: Position, path: Path | str, message: str) -> None:
        where = path if isinstance(path, str) else format_path(path)
        self.problems.append(Problem(self.filename, pos[0], pos[1], where, message))

    def syntax(self, pos: Position, message: str) -> _Fatal:
        self.problem(pos, "", f"YAML syntax error: {message}")
        return _Fatal()

    def too_deep(self, pos: Position, path: Path, note: str = "") -> None:
        self.deep_reported = True
        self.problem(pos, _short_path(path), depth_message() + note)

    def slot_path(self) -> Path:
        """The path of the value the stream is at (for problems raised by the parser)."""
        if not self.stack:
            return ()
        top = self.stack[-1]
        if isinstance(top.container, list):
            return (*top.path, len(top.container))
        return top.child if top.key is not _NO_KEY else top.path

    # -- scalars --------------------------------------------------------------------------
    def scalar(self, loader: Any, event: ScalarEvent, pos: Position, path: Path) -> Any:
        tag = event.tag
        text: str = event.value
        # A plain decimal integer (the most common number); "0..." is octal in YAML 1.1.
        if (
            tag is None
            and event.implicit[0]
            and text.isdigit()
            and text.isascii()
            and (text[0] != "0" or len(text) == 1)
            and len(text) <= MAX_NUMBER_CHARS
        ):
            value = int(text)
            if len(self._plain) < 100_000:
                self._plain[text] = value
            return value
        if tag is None or tag == "!":
            if event.implicit[0]:
                tag = self._tags.get(text)
                if tag is None:
                    tag = self._tags[text] = loader.resolve(yaml.ScalarNode, text, event.implicit)
            else:
                tag = _STR
        if tag not in _SCALAR_TAGS:
            # Strings and everything else (timestamps, binary, explicit tags) stay text.
            if event.tag is None and event.implicit[0] and len(self._plain) < 100_000:
                self._plain[text] = text
            return text
        built = self._built.get((tag, text))
        if built is None:
            built = self._build(tag, text)
            if len(self._built) < 100_000:
                self._built[(tag, text)] = built
        value, error = built
        if error is not None:
            self.problem(pos, path, error)
        elif event.tag is None and event.implicit[0] and len(self._plain) < 100_000:
            self._plain[text] = value
        return value

    def _build(self, tag: str, text: str) -> tuple[Any, str | None]:
        short = "!!" + tag.rsplit(":", 1)[-1]
        if tag in (_INT, _FLOAT) and len(text) > MAX_NUMBER_CHARS:
            return text, f"number too long ({len(text)} characters, at most {MAX_NUMBER_CHARS})"
        try:
            node = yaml.ScalarNode(tag, text)
            return SafeConstructor.yaml_constructors[tag](self._constructor, node), None
        except (ValueError, KeyError, TypeError, OverflowError, yaml.YAMLError):
            shown = text if len(text) <= 40 else text[:37] + "..."
            return text, f"cannot read {shown!r} as {short}"

    # -- values ---------------------------------------------------------------------------
    def add(self, pos: Position, path: Path) -> None:
        """Count one value (refusing runaway documents)."""
        self.count += 1
        if self.count > MAX_NODES:
            self.problem(
                pos,
                path,
                f"document too large (more than {MAX_NODES} values after alias expansion)",
            )
            raise _Fatal

    def slot(self) -> tuple[bool, Path, bool]:
        """Where the next value goes: (is it a mapping key, its path, is it a ghost)."""
        if not self.stack:
            return False, (), False
        top = self.stack[-1]
        if isinstance(top.container, list):
            return False, (*top.path, len(top.container)), top.ghost
        if top.key is _NO_KEY:
            return True, (*top.path, _KEY_MARK), True
        return False, top.child, top.ghost or top.bad_key

    def deliver(self, value: Any, height: int) -> Any:
        """Put a finished value into the open collection; return it if it is the root."""
        if not self.stack:
            return value
        top = self.stack[-1]
        top.height = max(top.height, height)
        if isinstance(top.container, list):
            top.container.append(value)
        else:
            if not top.bad_key:
                top.container[top.key] = value
            top.key = _NO_KEY
            top.bad_key = False
        return None

    def set_key(self, key: Any, pos: Position, bad: bool) -> None:
        """The open mapping gets ``key`` (``bad``: not a usable key, already reported)."""
        top = self.stack[-1]
        top.key = key
        top.bad_key = bad
        if bad:
            top.child = (*top.path, _VALUE_MARK)
            return
        child = (*top.path, key)
        top.child = child
        if key in top.first:
            line, col = top.first[key]
            self.problem(
                pos, child, f"duplicate key {key!r} (first defined at line {line}, column {col})"
            )
            top.bad_key = True
            return
        top.first[key] = pos
        self.keys.append((child, pos, top.ghost))

    @staticmethod
    def as_key(value: Any, text: str) -> Any:
        # Not hashable-safe as names, and never meant: quote it.
        return text if isinstance(value, float | bool) or value is None else value

    def define(self, name: str, pos: Position) -> None:
        if name in self.anchors or name in self.open_anchors:
            raise self.syntax(
                pos, f"found duplicate anchor {name!r}; first occurrence, second occurrence"
            )

    def replay(self, anchor: _Anchor, path: Path, ghost: bool) -> None:
        """Record the positions of an alias's expansion under ``path``."""
        self.values.append((path, anchor.pos, ghost))
        cut = len(anchor.path)
        start, end = anchor.values
        for p, pos, _ in self.values[start:end]:
            self.values.append(((*path, *p[cut:]), pos, ghost))
        start, end = anchor.keys
        for p, pos, _ in self.keys[start:end]:
            self.keys.append(((*path, *p[cut:]), pos, ghost))

    def alias(self, event: AliasEvent, pos: Position) -> Any:
        name = str(event.anchor)  # an alias always names an anchor
        is_key, path, ghost = self.slot()
        if name in self.open_anchors:
            where = self.stack[-1].path if is_key else path
            self.problem(pos, where, "recursive alias (a value that contains itself)")
            if is_key:
                self.set_key(None, pos, bad=True)
                return None
            self.add(pos, path)
            return self.deliver(None, 0)
        anchor = self.anchors.get(name)
        if anchor is None:
            raise self.syntax(pos, f"found undefined alias {name!r}")
        if is_key:
            if anchor.scalar:
                self.set_key(anchor.key, pos, bad=False)
            else:
                self.problem(pos, self.stack[-1].path, "a mapping key must be a plain scalar")
                self.set_key(None, pos, bad=True)
            return None
        if len(self.stack) + anchor.height > MAX_DEPTH:
            self.too_deep(pos, path, f" (through the alias *{name})")
            self.add(pos, path)
            return self.deliver(None, 0)
        if self.count + anchor.size > MAX_NODES:
            self.count = MAX_NODES
            self.add(pos, path)
        self.count += anchor.size
        self.replay(anchor, path, ghost)
        return self.deliver(anchor.value, anchor.height)

    def read(self, loader: Any) -> Any:
        """Read one document's root value from the event stream.

        The common events (untagged, unanchored scalars inside a collection) take a fast
        path; everything else goes through the general one. Each step handles one event and
        the explicit stack carries the nesting, so nothing here recurses.
        """
        stack = self.stack
        get_event = loader.get_event
        while True:
            event = get_event()
            mark = event.start_mark
            pos = (mark.line + 1, mark.column + 1)
            kind = type(event)
            if kind is ScalarEvent and stack and event.anchor is None and event.tag is None:
                self.untagged_scalar(loader, event, pos, stack[-1])
                continue
            if kind is ScalarEvent:
                done = self.general_scalar(loader, event, pos)
            elif kind is AliasEvent:
                done = self.alias(event, pos)
            elif kind is SequenceStartEvent or kind is MappingStartEvent:
                self.start_collection(event, pos, [] if kind is SequenceStartEvent else {})
                continue
            elif kind is SequenceEndEvent or kind is MappingEndEvent:
                done = self.end_collection()
            else:  # pragma: no cover - the parser gives nothing else inside a document
                raise AssertionError(f"unexpected YAML event {event!r}")
            # a value delivered with no collection open is the root: the document is read
            if not stack:
                return done

    def untagged_scalar(self, loader: Any, event: ScalarEvent, pos: Position, top: _Frame) -> None:
        """The fast path: an untagged, unanchored scalar in the open collection ``top``.

        It does what :meth:`slot`, :meth:`add` and :meth:`deliver` do, inline, because most
        events of a document come here.
        """
        text: str = event.value
        container = top.container
        is_list = container.__class__ is list
        if event.implicit[0]:
            value = self._plain.get(text, _NO_KEY)
            if value is _NO_KEY:
                where = (
                    (*top.path, len(container))
                    if is_list
                    else top.path
                    if top.key is _NO_KEY
                    else top.child
                )
                value = self.scalar(loader, event, pos, where)
        else:
            value = text
        if is_list:
            path: Path = (*top.path, len(container))
            self.count += 1
            if self.count > MAX_NODES:
                self.add(pos, path)
            self.values.append((path, pos, top.ghost))
            container.append(value)
        elif top.key is _NO_KEY:
            self.set_key(self.as_key(value, text), pos, bad=False)
        else:
            self.count += 1
            if self.count > MAX_NODES:
                self.add(pos, top.child)
            self.values.append((top.child, pos, top.ghost or top.bad_key))
            if not top.bad_key:
                container[top.key] = value
            top.key = _NO_KEY
            top.bad_key = False

    def general_scalar(self, loader: Any, event: ScalarEvent, pos: Position) -> Any:
        """Any scalar (tagged, anchored or the root) as a key or a value; return the value if
        it is the root."""
        is_key, path, ghost = self.slot()
        if is_key:
            value = self.scalar(loader, event, pos, self.stack[-1].path)
            key = self.as_key(value, event.value)
            if event.anchor is not None:
                self.define(event.anchor, pos)
                self.anchors[event.anchor] = _Anchor(
                    value, pos, path, True, key, 1, 0, (0, 0), (0, 0)
                )
            self.set_key(key, pos, bad=False)
            return None
        self.add(pos, path)
        value = self.scalar(loader, event, pos, path)
        self.values.append((path, pos, ghost))
        if event.anchor is not None:
            self.define(event.anchor, pos)
            n = len(self.values)
            key = self.as_key(value, event.value)
            self.anchors[event.anchor] = _Anchor(value, pos, path, True, key, 1, 0, (n, n), (0, 0))
        return self.deliver(value, 0)

    def start_collection(
        self, event: SequenceStartEvent | MappingStartEvent, pos: Position, container: Any
    ) -> None:
        """Push a new list or mapping (``container``) onto the stack, refusing one too deep."""
        stack = self.stack
        is_key, path, ghost = self.slot()
        if is_key:
            self.problem(pos, stack[-1].path, "a mapping key must be a plain scalar")
        if len(stack) + 1 > MAX_DEPTH:
            # Stop here: reading on would only parse more of the same (and PyYAML's
            # pure-Python scanner is slow on deep flow nesting).
            self.too_deep(pos, stack[-1].path if is_key else path)
            raise _Fatal
        if event.anchor is not None:
            self.define(event.anchor, pos)
            self.open_anchors[event.anchor] = pos
        frame = _Frame(container, path, pos, ghost or is_key, is_key)
        frame.anchor = event.anchor
        frame.count0 = self.count
        if not is_key:
            self.add(pos, path)
            self.values.append((path, pos, frame.ghost))
        frame.v0 = len(self.values)
        frame.k0 = len(self.keys)
        stack.append(frame)

    def end_collection(self) -> Any:
        """Pop the finished list or mapping and deliver it (or, in the place of a key, reject
        it); return it if it is the root."""
        frame = self.stack.pop()
        height = frame.height + 1
        if frame.anchor is not None:
            del self.open_anchors[frame.anchor]
            self.anchors[frame.anchor] = _Anchor(
                frame.container,
                frame.pos,
                frame.path,
                False,
                None,
                self.count - frame.count0,
                height,
                (frame.v0, len(self.values)),
                (frame.k0, len(self.keys)),
            )
        if frame.is_key:
            self.set_key(None, frame.pos, bad=True)
            return None
        return self.deliver(frame.container, height)

    def document(self, loader: Any) -> LocatedDocument:
        data = self.read(loader)
        doc = LocatedDocument(data)
        doc.values = {p: pos for p, pos, ghost in self.values if not ghost}
        doc.keys = {p: pos for p, pos, ghost in self.keys if not ghost}
        return doc


def _reader_error_position(exc: yaml.reader.ReaderError, text: str, libyaml: bool) -> Position:
    """Line and column of a ReaderError (libyaml counts UTF-8 bytes, PyYAML characters)."""
    offset = exc.position
    if libyaml:
        offset = len(text.encode("utf-8")[:offset].decode("utf-8", "ignore"))
    before = text[:offset]
    line = before.count("\n") + 1
    return line, offset - (before.rfind("\n") + 1) + 1


def compose_located(
    text: str, filename: str, *, loader: type[Any] | None = None
) -> tuple[LocatedDocument | None, list[Problem]]:
    """Read ``text`` safely and return its plain data with positions.

    Parameters
    ----------
    text
        The YAML source.
    filename
        Used in problems.
    loader
        The PyYAML loader class whose parser reads the event stream; default
        :func:`default_loader` (libyaml's when available).

    Returns
    -------
    tuple[LocatedDocument | None, list[Problem]]
        The document (``None`` when it cannot be used: a syntax error, an empty file, a
        document over :data:`MAX_NODES` values) and the problems found while reading (syntax
        errors, duplicate keys, non-scalar keys, nesting deeper than :data:`MAX_DEPTH`, ...).
    """
    cls = loader or default_loader()
    libyaml = HAS_LIBYAML and issubclass(cls, yaml.CSafeLoader)
    reader = _Reader(filename)
    parser: Any = None
    try:
        parser = cls(text)
        return _read_single_document(parser, reader, filename)
    except _Fatal:
        return None, reader.problems
    except yaml.MarkedYAMLError as exc:
        return None, _parser_error_problems(exc, reader, filename)
    except yaml.reader.ReaderError as exc:
        line, col = _reader_error_position(exc, text, libyaml)
        what = f"unacceptable character #x{exc.character:04x}: {exc.reason}"
        return None, [Problem(filename, line, col, "", f"YAML error: {what}")]
    except yaml.YAMLError as exc:
        return None, [Problem(filename, 1, 1, "", f"YAML error: {exc}")]
    except UnicodeEncodeError as exc:
        return None, [Problem(filename, 0, 0, "", f"not valid Unicode text ({exc.reason})")]
    finally:
        dispose = getattr(parser, "dispose", None)
        if callable(dispose):
            dispose()


def _read_single_document(
    parser: Any, reader: _Reader, filename: str
) -> tuple[LocatedDocument | None, list[Problem]]:
    """Read the stream's one document with ``reader``: an empty stream or a second document
    is a problem of its own."""
    parser.get_event()  # stream start
    if parser.check_event(StreamEndEvent):
        return None, [
            Problem(filename, 1, 1, "", "the file is empty (expected a scenario mapping)")
        ]
    parser.get_event()  # document start
    doc = reader.document(parser)
    parser.get_event()  # document end
    if not parser.check_event(StreamEndEvent):
        event = parser.peek_event()
        mark = event.start_mark
        if isinstance(event, DocumentStartEvent):
            message = "expected a single document in the stream, but found another document"
        else:  # pragma: no cover - the parser allows nothing else
            message = "unexpected content after the document"
        return None, [
            Problem(filename, mark.line + 1, mark.column + 1, "", f"YAML syntax error: {message}")
        ]
    return doc, reader.problems


def _parser_error_problems(
    exc: yaml.MarkedYAMLError, reader: _Reader, filename: str
) -> list[Problem]:
    """The problems of a document the parser gave up on: those found before, and the error."""
    mark = exc.problem_mark or exc.context_mark
    line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, 1)
    what = exc.problem or exc.context or "invalid YAML"
    if "maximum nesting depth" in what:
        # libyaml's own limit (1000 levels), met while scanning ahead of our check.
        if not reader.deep_reported:
            reader.too_deep((line, col), reader.slot_path())
        return reader.problems
    if exc.context and exc.problem:
        what = f"{exc.context}, {exc.problem}"
    return [*reader.problems, Problem(filename, line, col, "", f"YAML syntax error: {what}")]
