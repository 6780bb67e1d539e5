"""Turning pydantic validation errors into located :class:`~syncguard.model.Problem` values."""

from __future__ import annotations

import re
import types
from collections.abc import Iterable, Sequence
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic_core import ErrorDetails

from syncguard.model.exceptions import Problem
from syncguard.scenario.schema import EXPECT_TAGS, NAME_PATTERN
from syncguard.scenario.suggest import nearest
from syncguard.scenario.yaml_nodes import LocatedDocument, Path, format_path

_EXPECT_FORMS = {(tag,) for tag in EXPECT_TAGS}


def describe(value: Any) -> str:
    """A short, YAML-flavoured description of a plain value, for messages.

    Parameters
    ----------
    value
        A value built from YAML.

    Returns
    -------
    str
        E.g. ``a string ('3')``, ``a boolean (true)``, ``a mapping``.
    """
    if value is None:
        return "null"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, int):
        return f"an integer ({value})"
    if isinstance(value, float):
        return f"a number ({value})"
    if isinstance(value, str):
        shown = value if len(value) <= 40 else value[:37] + "..."
        return f"a string ({shown!r})"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__  # pragma: no cover


_TYPE_WORDS = {
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "float_type": "a number",
    "float_parsing": "a number",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "string_type": "a string",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
}


def _allowed_keys(model: type[BaseModel], path: Sequence[Any]) -> list[str] | None:
    """The keys the model allows at the mapping ``path`` leads to (``None`` if unknown)."""
    current: Any = model
    for elem in path:
        current = _descend(current, elem)
        if current is None:
            return None
    current = _unwrap(current)
    if isinstance(current, type) and issubclass(current, BaseModel):
        return [f.alias or name for name, f in current.model_fields.items()]
    return None


def _unwrap(annotation: Any) -> Any:
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
            continue
        if origin is Union or origin is types.UnionType:
            args = [a for a in get_args(annotation) if a is not type(None)]
            if len(args) == 1:
                annotation = args[0]
                continue
        return annotation


def _descend(annotation: Any, elem: Any) -> Any:
    annotation = _unwrap(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        for name, f in annotation.model_fields.items():
            if (f.alias or name) == elem:
                return f.annotation
        return None
    origin = get_origin(annotation)
    if origin is dict:
        return get_args(annotation)[1]
    if origin is list:
        return get_args(annotation)[0]
    return None


def unknown_key_message(root: type[BaseModel], path: Path) -> str:
    """The message for an unknown key at ``path``, with a suggestion when one is close.

    Parameters
    ----------
    root
        The top-level model.
    path
        The path of the unknown key (its last element is the key).

    Returns
    -------
    str
        E.g. ``unknown key 'capcity' (did you mean 'capacity'?)``.
    """
    key = path[-1]
    message = f"unknown key {str(key)!r}"
    allowed = _allowed_keys(root, path[:-1])
    if allowed:
        close = nearest(str(key), allowed)
        if close is not None:
            message += f" (did you mean {close!r}?)"
        else:
            message += f" (allowed: {', '.join(allowed)})"
    return message


def _message(root: type[BaseModel], error: ErrorDetails, path: Path, on_key: bool) -> str:
    kind = error["type"]
    ctx: dict[str, Any] = dict(error.get("ctx") or {})
    value = error.get("input")
    if kind == "extra_forbidden":
        return unknown_key_message(root, path)
    if kind == "missing":
        return f"missing required key {str(path[-1])!r}"
    if on_key and kind == "string_type":
        return f"a name must be a string, not {describe(value)} (quote it)"
    if kind in _TYPE_WORDS:
        hint = ""
        if isinstance(value, bool) and kind == "string_type":
            hint = " (YAML reads yes/no/on/off/true/false as booleans: quote it)"
        elif isinstance(value, int | float) and kind == "string_type":
            hint = " (quote it)"
        return f"must be {_TYPE_WORDS[kind]}, not {describe(value)}{hint}"
    if kind == "greater_than_equal":
        return f"must be >= {ctx.get('ge')}, not {value!r}"
    if kind == "greater_than":
        return f"must be > {ctx.get('gt')}, not {value!r}"
    if kind == "less_than_equal":
        return f"must be <= {ctx.get('le')}, not {value!r}"
    if kind == "literal_error":
        expected = str(ctx.get("expected", "")).replace("'", "").replace(" or ", ", ")
        return f"must be one of {expected}, not {describe(value)}"
    if kind == "string_pattern_mismatch" and isinstance(value, str):
        # the name itself is not echoed: its control characters would act on the terminal
        bad = next((i, c) for i, c in enumerate(value) if not re.match(NAME_PATTERN, c))
        return (
            f"a name must not contain control characters (U+{ord(bad[1]):04X} at "
            f"position {bad[0] + 1})"
        )
    if kind == "too_short":
        if isinstance(value, str):
            return "must not be empty"
        return f"needs at least {ctx.get('min_length')} item(s), has {ctx.get('actual_length')}"
    if kind == "too_long":
        return f"allows at most {ctx.get('max_length')} item(s), has {ctx.get('actual_length')}"
    msg = str(error.get("msg", "invalid value"))
    return msg[:1].lower() + msg[1:]


def pydantic_problems(
    root: type[BaseModel], errors: Iterable[ErrorDetails], doc: LocatedDocument, filename: str
) -> tuple[list[Problem], set[Path]]:
    """Locate pydantic errors in the YAML document.

    Parameters
    ----------
    root
        The model the document was validated against.
    errors
        ``ValidationError.errors()``.
    doc
        The located document.
    filename
        Used in the problems.

    Returns
    -------
    tuple[list[Problem], set[Path]]
        The problems, and the paths that failed validation (so that later semantic checks can
        skip them).
    """
    problems: list[Problem] = []
    bad: set[Path] = set()
    for error in errors:
        loc = tuple(error["loc"])
        on_key = bool(loc) and loc[-1] == "[key]"
        path: Path = tuple(e for e in loc if e != "[key]")
        if path[:1] == ("check",) and path[2:3] == ("expect",) and path[3:4] in _EXPECT_FORMS:
            path = path[:3] + path[4:]  # the tag of expect's form is no place in the file
        bad.add(path)
        if error["type"] == "extra_forbidden" or on_key:
            line, col = doc.key_position(path)
        elif error["type"] == "missing":
            line, col = doc.value_position(path[:-1])
        else:
            line, col = doc.value_position(path)
        message = _message(root, error, path, on_key)
        problems.append(Problem(filename, line, col, format_path(path), message))
    return problems, bad
