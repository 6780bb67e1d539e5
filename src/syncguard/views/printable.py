"""Text shown on a terminal as data: characters that would act on the terminal are escaped."""

from __future__ import annotations

import re

UNPRINTABLE = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")
"""Characters that would act on a terminal instead of being shown: C0 and C1 controls
(escape sequences, carriage return, bell) but tab and newline, and the bidirectional marks and
overrides that reorder what is shown."""


def printable(text: str) -> str:
    """``text`` with each character of :data:`UNPRINTABLE` written as ``\\xNN`` or ``\\uNNNN``.

    Parameters
    ----------
    text
        A file path, a name, a message.

    Returns
    -------
    str
        The same text where it holds none of those characters.
    """
    return UNPRINTABLE.sub(_visible, text)


def _visible(match: re.Match[str]) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


__all__ = ["UNPRINTABLE", "printable"]
