"""Exit codes of the ``syncguard`` command (docs/design.md §8)."""

OK = 0
"""Every checked property holds (or: every file is valid)."""
VIOLATED = 1
"""A property is violated, or a verdict differs from its ``expect``."""
BAD_INPUT = 2
"""Bad input or usage; the message locates it."""
UNKNOWN = 3
"""No violation, but some verdict is ``unknown``."""
INTERNAL = 4
"""Internal error: a bug in syncguard."""
INTERRUPTED = 130
"""Interrupted (Ctrl-C)."""
BROKEN_PIPE = 141
"""Standard output (or error) was closed by its reader, e.g. ``| head -1`` (128 + SIGPIPE, what a
shell reports for a process a closed pipe stops); nothing more is printed."""
TERMINATED = 143
"""Terminated by SIGTERM (128 + SIGTERM), as a CI timeout does; stopped like on Ctrl-C."""
