"""Safe YAML composition with source positions.

The scenario loader never lets PyYAML construct Python objects from a document: it composes the
node tree with :class:`yaml.SafeLoader` (:func:`yaml.compose`) and walks it here, building plain
data (``dict``/``list``/``str``/``int``/``float``/``bool``/``None``) together with a map from
each value's path to its position. Duplicate keys, non-scalar keys and runaway alias expansion
are reported as located problems instead of being silently accepted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import yaml

from syncguard.model.exceptions import Problem

PathElem = str | int
Path = tuple[PathElem, ...]
Position = tuple[int, int]

MAX_NODES = 200_000
"""Upper bound on values in a document, counted after alias expansion ("billion laughs")."""

_SCALAR_TAGS = {
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
}


def format_path(path: Path) -> str:
    """Render a path as the dotted field name used in messages.

    Parameters
    ----------
    path
        Mapping keys and sequence indices from the document root.

    Returns
    -------
    str
        For example ``agents.A1.energy.capacity`` or ``tasks[0].at[1]``.
    """
    out = ""
    for elem in path:
        if isinstance(elem, int) and not isinstance(elem, bool):
            out += f"[{elem}]"
        else:
            out += ("." if out else "") + str(elem)
    return out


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


def _position(node: yaml.Node) -> Position:
    mark = node.start_mark
    return (mark.line + 1, mark.column + 1)


class _Walker:
    def __init__(self, filename: str) -> None:
        self.filename = filename
        self.doc = LocatedDocument(None)
        self.problems: list[Problem] = []
        self.count = 0
        self.too_large = False
        self._constructor = yaml.SafeLoader("")
        self._active: set[int] = set()

    def problem(self, pos: Position, path: Path, message: str) -> None:
        self.problems.append(Problem(self.filename, pos[0], pos[1], format_path(path), message))

    def scalar(self, node: yaml.ScalarNode) -> Any:
        if node.tag in _SCALAR_TAGS:
            return self._constructor.construct_object(node)
        # Strings and everything else (timestamps, binary, explicit tags) stay text.
        return node.value

    def walk(self, node: yaml.Node, path: Path) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            if not self.too_large:
                self.too_large = True
                self.problem(
                    _position(node),
                    path,
                    f"document too large (more than {MAX_NODES} values after alias expansion)",
                )
            return None
        self.doc.values[path] = _position(node)
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node)
        if id(node) in self._active:
            self.problem(_position(node), path, "recursive alias (a value that contains itself)")
            return None
        self._active.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [self.walk(item, (*path, i)) for i, item in enumerate(node.value)]
            if isinstance(node, yaml.MappingNode):
                return self.mapping(node, path)
        finally:
            self._active.discard(id(node))
        raise AssertionError(f"unexpected YAML node {node!r}")  # pragma: no cover

    def mapping(self, node: yaml.MappingNode, path: Path) -> dict[Any, Any]:
        out: dict[Any, Any] = {}
        first: dict[Any, Position] = {}
        for key_node, value_node in node.value:
            key_pos = _position(key_node)
            if not isinstance(key_node, yaml.ScalarNode):
                self.problem(key_pos, path, "a mapping key must be a plain scalar")
                continue
            key = self.scalar(key_node)
            if isinstance(key, float | bool) or key is None:
                # Not hashable-safe as names, and never meant: quote it.
                key = key_node.value
            child = (*path, key)
            if key in first:
                line, col = first[key]
                self.problem(
                    key_pos,
                    child,
                    f"duplicate key {key!r} (first defined at line {line}, column {col})",
                )
                continue
            first[key] = key_pos
            self.doc.keys[child] = key_pos
            out[key] = self.walk(value_node, child)
        return out


def compose_located(text: str, filename: str) -> tuple[LocatedDocument | None, list[Problem]]:
    """Compose ``text`` safely and return its plain data with positions.

    Parameters
    ----------
    text
        The YAML source.
    filename
        Used in problems.

    Returns
    -------
    tuple[LocatedDocument | None, list[Problem]]
        The document (``None`` when it could not be composed, e.g. a syntax error) and the
        problems found while composing (syntax errors, duplicate keys, non-scalar keys).
    """
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (1, 1)
        what = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            what = f"{exc.context}, {exc.problem}"
        return None, [Problem(filename, line, col, "", f"YAML syntax error: {what}")]
    except yaml.YAMLError as exc:
        return None, [Problem(filename, 1, 1, "", f"YAML error: {exc}")]
    if root is None:
        return None, [
            Problem(filename, 1, 1, "", "the file is empty (expected a scenario mapping)")
        ]
    walker = _Walker(filename)
    walker.doc.data = walker.walk(root, ())
    return walker.doc, walker.problems
