"""How ``-h`` looks: click's plain layout, with arguments named as most tools name them.

Typer's plain help writes a required argument as ``{files}...`` in the usage line and adds its
Python type (``files... <list[str]>``) to the list of arguments. :class:`Command` writes
``FILE...`` (required) or ``[FILE]...`` (optional), named by the argument's ``metavar``.
:class:`HelpFormatter` wraps like click but never breaks a word at a hyphen, so an option name
(``--random-disturbances``) is never split across lines. :class:`Group` lists its commands in
the order they were registered (typer puts sub-groups such as ``trace`` last).

The text itself is plain: click rewraps each paragraph to the width (``$COLUMNS``, at most
``max_content_width``), and keeps a paragraph whose first line is only ``\\b`` as it is.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import Any

from typer._click import Context, HelpFormatter  # typer vendors click (typer._click)
from typer.core import TyperArgument, TyperCommand, TyperGroup

RAW = "\b"
"""A paragraph whose first line is only this is printed as written (click's convention)."""


def wrap_text(
    text: str,
    width: int,
    initial_indent: str = "",
    subsequent_indent: str = "",
    preserve_paragraphs: bool = False,
) -> str:
    """Click's ``wrap_text``, but words (option names) are never broken at hyphens."""

    def fill(body: str, extra: str = "") -> str:
        wrapper = textwrap.TextWrapper(
            width,
            initial_indent=initial_indent + extra,
            subsequent_indent=subsequent_indent + extra,
            replace_whitespace=False,
            break_on_hyphens=False,
            break_long_words=False,
        )
        return wrapper.fill(body)

    text = text.expandtabs()
    if not preserve_paragraphs:
        return fill(text)
    paragraphs: list[tuple[int, bool, list[str]]] = []
    lines: list[str] = []
    indent = 0
    for line in [*text.splitlines(), ""]:
        if line:
            if not lines:
                indent = len(line) - len(line.lstrip())
            lines.append(line.lstrip() if not lines else line)
            continue
        if lines:
            raw = lines[0].strip() == RAW
            paragraphs.append((indent, raw, lines[1:] if raw else lines))
            lines = []
    out = []
    for indent, raw, body in paragraphs:
        extra = " " * indent
        if raw:
            first, rest = initial_indent + extra, subsequent_indent + extra
            out.append("\n".join((first if i == 0 else rest) + b for i, b in enumerate(body)))
        else:
            out.append(fill(" ".join(b.strip() for b in body), extra))
    return "\n\n".join(out)


class Formatter(HelpFormatter):
    """Click's help formatter with :func:`wrap_text` for paragraphs and definition lists."""

    def write_text(self, text: str) -> None:
        indent = " " * self.current_indent
        self.write(wrap_text(text, self.width, indent, indent, preserve_paragraphs=True))
        self.write("\n")

    def write_dl(
        self, rows: Sequence[tuple[str, str]], col_max: int = 30, col_spacing: int = 2
    ) -> None:
        first_col = min(max((len(first) for first, _ in rows), default=0), col_max) + col_spacing
        margin = " " * self.current_indent
        for first, second in rows:
            self.write(f"{margin}{first}")
            if not second:
                self.write("\n")
                continue
            if len(first) <= first_col - col_spacing:
                self.write(" " * (first_col - len(first)))
            else:
                self.write("\n" + " " * (first_col + self.current_indent))
            text_width = max(self.width - first_col - 2, 10)
            lines = wrap_text(second, text_width, preserve_paragraphs=True).splitlines()
            self.write(f"{lines[0] if lines else ''}\n")
            for line in lines[1:]:
                self.write(f"{'':>{first_col + self.current_indent}}{line}\n")


class HelpContext(Context):
    """A context whose help is written by :class:`Formatter`."""

    formatter_class = Formatter


def argument_name(param: TyperArgument) -> str:
    """``FILE``, ``FILE...``, ``[FILE]`` or ``[FILE]...``: the argument as usage shows it."""
    name = param.metavar or (param.name or "arg").upper()
    if not param.required:
        name = f"[{name}]"
    return name if param.nargs == 1 else f"{name}..."


class Command(TyperCommand):
    """A command whose usage line and argument list name arguments by their metavar, and that
    stops on Ctrl-C (exit 130), SIGTERM (143) and a closed standard output (141) as every
    command does (:func:`syncguard.cli.common.exit_130_on_ctrl_c`: typer would exit 130
    silently, click exit 1 on a closed pipe)."""

    context_class = HelpContext

    def invoke(self, ctx: Context) -> Any:
        from syncguard.cli.common import exit_130_on_ctrl_c  # the commands' module, not help's

        with exit_130_on_ctrl_c():
            return super().invoke(ctx)

    def collect_usage_pieces(self, ctx: Context) -> list[str]:
        pieces = [self.options_metavar] if self.options_metavar else []
        for param in self.get_params(ctx):
            if isinstance(param, TyperArgument):
                pieces.append(argument_name(param))
            else:
                pieces.extend(param.get_usage_pieces(ctx))
        return pieces

    def format_options(self, ctx: Context, formatter: HelpFormatter) -> None:
        arguments: list[tuple[str, str]] = []
        options: list[tuple[str, str]] = []
        for param in self.get_params(ctx):
            if isinstance(param, TyperArgument):
                if not param.hidden:
                    arguments.append((argument_name(param), param.help or ""))
                continue
            record = param.get_help_record(ctx)
            if record is not None:
                options.append(record)
        if arguments:
            with formatter.section("Arguments"):
                formatter.write_dl(arguments)
        if options:
            with formatter.section("Options"):
                formatter.write_dl(options)


class Group(TyperGroup):
    """A group that lists its commands in :attr:`order` (the others after them)."""

    context_class = HelpContext
    order: Sequence[str] = ()

    def list_commands(self, ctx: Context) -> list[str]:
        names = super().list_commands(ctx)
        first = [n for n in self.order if n in names]
        return first + [n for n in names if n not in first]


def ordered_group(order: Sequence[str]) -> type[Group]:
    """A :class:`Group` class that lists its commands in ``order``."""
    return type("OrderedGroup", (Group,), {"order": tuple(order)})


__all__ = [
    "Command",
    "Formatter",
    "Group",
    "HelpContext",
    "argument_name",
    "ordered_group",
    "wrap_text",
]
