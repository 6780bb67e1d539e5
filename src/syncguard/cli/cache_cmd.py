"""``syncguard cache info|clear`` and the ``--cache DIR`` / ``--no-cache`` options of the commands
that plan (:mod:`syncguard.planner.store`: the persistent store of 𝒪's final answers)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from syncguard.cli import helptext, output
from syncguard.cli.common import fail
from syncguard.cli.exit_codes import OK
from syncguard.planner import store

CACHE_HELP = (
    "Keep 𝒪's answers in DIR (default: $SYNCGUARD_CACHE_DIR, else the user cache directory "
    "~/.cache/syncguard) and reuse them across checks, files, processes and runs."
)

CacheOpt = Annotated[
    str | None, typer.Option("--cache", metavar="DIR", help=CACHE_HELP, show_default=False)
]
NoCacheOpt = Annotated[
    bool,
    typer.Option(
        "--no-cache",
        help="Do not read or write the planner cache (also: $SYNCGUARD_NO_CACHE set).",
    ),
]


def cache_directory(cache: str | None, no_cache: bool) -> Path | None:
    """The cache directory a command uses: ``None`` with ``--no-cache``, else ``--cache``;
    without either, ``None`` if ``$SYNCGUARD_NO_CACHE`` is set, else ``$SYNCGUARD_CACHE_DIR``
    or the default.

    Raises
    ------
    typer.Exit
        Exit 2 when both options are given, or ``--cache`` names something that is not a
        directory (a missing one is created when the first answer is written).
    """
    if no_cache and cache is not None:
        raise fail("--cache and --no-cache exclude each other")
    if no_cache:
        return None
    if cache is not None:  # an option given beats the environment
        path = Path(cache)
        try:
            if path.exists() and not path.is_dir():
                raise fail(f"--cache {cache}: not a directory")
            if not cache.strip():
                raise fail("--cache: needs a directory, not an empty name")
        except OSError as exc:  # a name too long, a component that is not a directory...
            raise fail(f"--cache {cache}: {exc.strerror or exc}") from None
        return path
    if os.environ.get(store.OFF_ENV):
        return None
    env = os.environ.get(store.DIR_ENV)
    return Path(env) if env else store.default_directory()


def _store(cache: str | None) -> store.PlanStore:
    if cache is not None:
        directory = cache_directory(cache, False)
    else:  # info and clear speak of the cache even when $SYNCGUARD_NO_CACHE is set
        env = os.environ.get(store.DIR_ENV)
        directory = Path(env) if env else store.default_directory()
    assert directory is not None
    return store.PlanStore(directory)


def info(cache: CacheOpt = None) -> None:
    """Print the planner cache's directory, its number of entries and their size.

    The cache keeps 𝒪's answers on disk for 'verify'. An entry is named by the planning
    problem, the planner's code and the solver's version, so a new syncguard or z3 never reads
    an old answer; an entry that is corrupt or not an answer to its problem is ignored with a
    warning.

    Exit status: 0, or 2 for bad usage.
    """
    disk = _store(cache)
    try:
        stats = disk.info()
    except OSError as exc:
        raise fail(f"planner cache {disk.root}: {exc.strerror or exc}") from None
    out = output.stdout()
    out.print(f"planner cache: {disk.root}", markup=False)
    out.print(
        f"{stats.entries} entries, {_size(stats.bytes)} (at most {_size(stats.max_bytes)})",
        markup=False,
    )
    out.print(f"planner version: {store.planner_version()}", markup=False)
    raise typer.Exit(OK)


def clear(cache: CacheOpt = None) -> None:
    """Remove every entry of the planner cache (only the cache's own subdirectory of the
    directory is touched).

    Exit status: 0, or 2 for bad usage.
    """
    disk = _store(cache)
    try:
        count = disk.clear()
    except OSError as exc:
        raise fail(f"planner cache {disk.root}: {exc.strerror or exc}") from None
    output.stdout().print(f"removed {count} entries from {disk.root}", markup=False)
    raise typer.Exit(OK)


def _size(n: int) -> str:
    size, unit = float(n), "B"
    for bigger in ("KiB", "MiB", "GiB"):
        if size < 1024:
            break
        size, unit = size / 1024, bigger
    return f"{n} B" if unit == "B" else f"{size:.1f} {unit}"


def register(app: typer.Typer) -> None:
    """Add the ``cache`` sub-app to ``app``."""
    sub = typer.Typer(
        cls=helptext.Group,
        help="Show or empty the planner cache: 𝒪's answers kept on disk by 'verify'.",
        short_help="Show or empty the planner cache.",
        epilog="Run 'syncguard cache COMMAND -h' for the options of a command.",
        no_args_is_help=True,
        rich_markup_mode=None,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    sub.command(
        "info",
        cls=helptext.Command,
        short_help="Directory, entries and size of the cache.",
        epilog="Example: syncguard cache info",
    )(info)
    sub.command(
        "clear",
        cls=helptext.Command,
        short_help="Remove every entry of the cache.",
        epilog="Example: syncguard cache clear --cache .syncguard-cache",
    )(clear)
    app.add_typer(sub, name="cache")
