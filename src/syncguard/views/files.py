"""The one way syncguard writes a file: atomically, with the permissions the umask asks for.

:func:`write_atomic` writes to a temporary file in the target's directory and renames it over
the target, so a reader never sees a half-written file and a failure (a full disk, Ctrl-C)
leaves an existing file as it was. ``tempfile.mkstemp`` creates its file with mode ``0600``;
the file is given ``0666 & ~umask`` before the rename, like any file a program creates.

A file that cannot be written is an :class:`OutputError` whose message names the file and says
why; the command line prints that message and exits 2.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
from pathlib import Path

from syncguard.model.exceptions import OutputError

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's umask, read without changing it where the system allows.

    Linux reports it in ``/proc/self/status``; elsewhere it is read by setting it and putting it
    back at once, under a lock so that two threads of this module cannot interleave.
    """
    status = "/proc/self/status"
    with contextlib.suppress(OSError, ValueError, IndexError), open(status, encoding="ascii") as fh:
        for line in fh:
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    with _UMASK_LOCK:
        mask = os.umask(0o077)  # a strict value for the instant it is in force
        os.umask(mask)
    return mask


def check_directory(path: str | Path) -> None:
    """Raise :class:`OutputError` ``PATH: directory DIR does not exist`` unless ``path``'s
    directory exists (for commands that check before long work, not only when they write)."""
    directory = Path(path).parent
    if not directory.is_dir():
        raise OutputError(f"{path}: directory {directory} does not exist")


def write_atomic(path: str | Path, data: bytes | str, *, what: str, fsync: bool = False) -> None:
    """Write ``data`` to ``path`` atomically, with mode ``0666 & ~umask``.

    Parameters
    ----------
    path
        The file to (re)place. Its directory must exist.
    data
        The contents; ``str`` is written as UTF-8.
    what
        What the file is, for messages (``"trace"``, ``"CSV"``, ...).
    fsync
        Flush the data to the disk before the rename (for files that must survive a crash).

    Raises
    ------
    OutputError
        ``PATH: directory DIR does not exist`` or ``PATH: cannot write the WHAT: REASON``; the
        target is then unchanged and no temporary file is left behind.
    """
    check_directory(path)
    target = Path(path)
    directory = target.parent
    payload = data.encode("utf-8") if isinstance(data, str) else data
    mode = 0o666 & ~current_umask()
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{target.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(payload)
            fh.flush()
            os.fchmod(fh.fileno(), mode)
            if fsync:
                os.fsync(fh.fileno())
        os.replace(tmp, target)
        tmp = None
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the {what}: {exc.strerror or exc}") from None
    finally:  # also on KeyboardInterrupt
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


__all__ = ["OutputError", "check_directory", "current_umask", "write_atomic"]
