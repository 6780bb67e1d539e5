"""Graphviz for the pictures: DOT quoting, and laying a DOT source out into a file.

:func:`write_graph` writes a DOT source as ``.svg`` or ``.png`` (laid out by graphviz's
programs) or ``.dot`` (the source only), by the file's suffix, atomically. Without the graphviz
programs the ``.dot`` source is still written next to the requested file and
:class:`GraphvizNotFound` says how to install them. :func:`quote`, :func:`attr_list` and
:func:`html_text` build the DOT text of :mod:`syncguard.views.plan_versions` and
:mod:`syncguard.views.scenario_map`.
"""

from __future__ import annotations

import html
import subprocess
from pathlib import Path

import graphviz

from syncguard.model.exceptions import GraphvizNotFound, RenderError
from syncguard.views.files import write_atomic

FORMATS = (".svg", ".png", ".dot")
"""Output suffixes understood by the renderers."""

INSTALL_HINT = (
    "install graphviz to draw it: 'apt-get install graphviz' (Debian, Ubuntu), "
    "'brew install graphviz' (macOS), or see https://graphviz.org/download/"
)


# -- writing ------------------------------------------------------------------------------


def check_target(out_path: str) -> tuple[Path, str]:
    """``out_path`` and its lower-case suffix, or :class:`RenderError` for an unknown suffix
    or a missing directory (checked before any work is done)."""
    target = Path(out_path)
    suffix = target.suffix.lower()
    if suffix not in FORMATS:
        raise RenderError(
            f"{out_path}: unknown picture format {target.suffix or '(no suffix)'!r}; "
            "use .svg, .png or .dot"
        )
    parent = target.parent
    if not parent.is_dir():
        raise RenderError(f"{out_path}: directory {parent} does not exist")
    return target, suffix


def write_graph(source: str, out_path: str, engine: str = "dot") -> list[str]:
    """Write the graphviz ``source`` to ``out_path`` as SVG, PNG or DOT (by suffix).

    Parameters
    ----------
    source
        DOT source.
    out_path
        Target file; its suffix picks the format.
    engine
        The graphviz layout program (``dot``, ``neato``).

    Returns
    -------
    list[str]
        The files written.

    Raises
    ------
    RenderError
        Unknown suffix, missing directory, or graphviz failed on the source.
    GraphvizNotFound
        The layout program is missing; the ``.dot`` source was written next to ``out_path``.
    syncguard.views.files.OutputError
        The file cannot be written.
    """
    target, suffix = check_target(out_path)
    if suffix == ".dot":
        write_atomic(target, source, what="picture")
        return [str(target)]
    try:
        data = graphviz.Source(source, engine=engine).pipe(format=suffix[1:], quiet=True)
    except graphviz.ExecutableNotFound:
        dot_path = target.with_suffix(".dot")
        write_atomic(dot_path, source, what="graphviz source")
        raise GraphvizNotFound(
            f"{out_path}: the graphviz program {engine!r} was not found; wrote the source "
            f"{dot_path} instead; {INSTALL_HINT}",
            [str(dot_path)],
        ) from None
    except (graphviz.CalledProcessError, subprocess.CalledProcessError) as exc:
        detail = exc.stderr.decode("utf-8", "replace").strip() if exc.stderr else str(exc)
        raise RenderError(f"{out_path}: graphviz failed: {detail}") from None
    write_atomic(target, data, what="picture")
    return [str(target)]


# -- small DOT helpers ---------------------------------------------------------------------


def quote(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


class Html(str):
    """An HTML-like label, written to DOT as it is (``<...>``): built by this package from
    :func:`html_text`-escaped parts only. Any other string is quoted, whatever it looks like:
    a scenario's name ``<...>`` must never become markup (graphviz would read attributes,
    links and images from it)."""

    __slots__ = ()


def attr_list(**attrs: str | float | int | None) -> str:
    """A DOT attribute list ``[key="value", ...]``; ``None`` values are left out, an
    :class:`Html` value is an HTML-like label, every other value a quoted string; ``""``
    without attributes."""
    parts = []
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, Html):
            parts.append(f"{key}=<{value}>")
        else:
            # graphviz decodes HTML entities in every string attribute: '&' is written as
            # an entity itself, so a name 'a&amp;b' is drawn as written
            parts.append(f"{key}={quote(str(value).replace('&', '&amp;'))}")
    return "[" + ", ".join(parts) + "]" if parts else ""


def html_text(text: object) -> str:
    """Escape text for an HTML-like label (graphviz reads a pair of backslashes there as
    one, even written as character references, so each is doubled)."""
    return html.escape(str(text), quote=True).replace("\\", "\\\\")


__all__ = [
    "FORMATS",
    "INSTALL_HINT",
    "GraphvizNotFound",
    "Html",
    "RenderError",
    "attr_list",
    "check_target",
    "html_text",
    "quote",
    "write_graph",
]
