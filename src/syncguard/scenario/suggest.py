"""Suggestions ("did you mean ...?"): the nearest known name by edit distance.

One rule for every suggestion of the loader (unknown keys, nodes, regions, agents, site ids):
the known name with the fewest edits (insertions, deletions, substitutions and swaps of two
neighbouring characters: the optimal-string-alignment Damerau–Levenshtein distance), at most
:func:`max_edits` of them; ties go to the name that comes first in the scenario.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence


def max_edits(name: str) -> int:
    """The most edits a suggestion for ``name`` may need: 1 up to 5 characters, then 2, then 3."""
    return 1 if len(name) <= 5 else 2 if len(name) <= 8 else 3


def edit_distance(a: str, b: str, limit: int) -> int:
    """Optimal-string-alignment distance of ``a`` and ``b``, or ``limit + 1`` if above ``limit``.

    Parameters
    ----------
    a, b
        The strings.
    limit
        Stop early once the distance is known to exceed it.

    Returns
    -------
    int
        The number of insertions, deletions, substitutions and adjacent transpositions that
        turn ``a`` into ``b`` (each substring edited once), capped at ``limit + 1``.
    """
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    if a == b:
        return 0
    before: list[int] | None = None
    previous = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        current = [i] + [0] * len(b)
        low = i
        for j, cb in enumerate(b, 1):
            cost = 0 if ca == cb else 1
            d = min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + cost)
            if before is not None and j > 1 and ca == b[j - 2] and a[i - 2] == cb:
                d = min(d, before[j - 2] + 1)
            current[j] = d
            low = min(low, d)
        if low > limit:
            return limit + 1
        before, previous = previous, current
    return min(previous[-1], limit + 1)


def nearest(name: str, candidates: Iterable[str], limit: int | None = None) -> str | None:
    """The candidate nearest to ``name`` by edit distance, ties to the first; or ``None``.

    Parameters
    ----------
    name
        The unknown name.
    candidates
        Known names, in the order they appear in the scenario.
    limit
        The most edits allowed (default :func:`max_edits` of ``name``). A candidate is never
        suggested if it needs as many edits as either string has characters (nothing of it
        would be left: ``'q'`` is not a typo of ``'a'``).

    Returns
    -------
    str | None
    """
    best: str | None = None
    best_d = (max_edits(name) if limit is None else limit) + 1
    for candidate in candidates:
        if candidate == name or abs(len(candidate) - len(name)) >= best_d:
            continue
        d = edit_distance(name, candidate, best_d - 1)
        if d < best_d and d < len(name) and d < len(candidate):
            best, best_d = candidate, d
            if d == 1:
                break  # no candidate can be nearer (0 is the name itself)
    return best


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """``" (did you mean 'X'?)"`` for the nearest candidate, or ``""``."""
    close = nearest(name, candidates)
    return f" (did you mean {close!r}?)" if close is not None else ""


def one_edit_away(name: str, alphabet: Iterable[str]) -> set[str]:
    """Every string one edit (as in :func:`edit_distance`) away from ``name``."""
    chars = sorted(set(alphabet))
    out: set[str] = set()
    for i in range(len(name) + 1):
        head, tail = name[:i], name[i:]
        for c in chars:
            out.add(head + c + tail)  # insertion
        if tail:
            out.add(head + tail[1:])  # deletion
            for c in chars:
                out.add(head + c + tail[1:])  # substitution
            if len(tail) > 1:
                out.add(head + tail[1] + tail[0] + tail[2:])  # transposition
    out.discard(name)
    return out


SCAN_LIMIT = 2_000
"""Largest set of names searched name by name; bigger sets get one-edit suggestions only."""

BUDGET = 400_000
"""Names compared at most per :class:`Budget` (later searches look one edit away only)."""


class Budget:
    """How many more names the suggesters sharing it may compare (one per scenario file)."""

    def __init__(self, names: int = BUDGET) -> None:
        self.left = names


class Suggester:
    """Suggestions among one set of known names, fast for big sets and many unknown names.

    Small sets are searched exactly (:func:`nearest`); sets over :data:`SCAN_LIMIT` names,
    and every set once :data:`BUDGET` comparisons are spent, are searched for names one edit
    away only (a few hundred set look-ups). Answers are cached per unknown name.

    Parameters
    ----------
    names
        The known names in scenario order.
    contains
        Membership test (default: a set of ``names``).
    order
        Position of a known name in scenario order (default: computed from ``names``).
    alphabet
        The characters known names use (default: computed from ``names``).
    budget
        Shared with the other suggesters of the same file (default: a fresh one).
    """

    def __init__(
        self,
        names: Sequence[str],
        *,
        contains: Callable[[str], bool] | None = None,
        order: Callable[[str], int] | None = None,
        alphabet: str | None = None,
        budget: Budget | None = None,
    ) -> None:
        self.names = names
        self.budget = budget or Budget()
        self._contains = contains
        self._order = order
        self._alphabet = alphabet
        self._set: set[str] | None = None
        self._index: dict[str, int] | None = None
        self._cache: dict[str, str | None] = {}

    def __len__(self) -> int:
        return len(self.names)

    def _has(self, name: str) -> bool:
        if self._contains is not None:
            return self._contains(name)
        if self._set is None:
            self._set = set(self.names)
        return name in self._set

    def _position(self, name: str) -> int:
        if self._order is not None:
            return self._order(name)
        if self._index is None:
            self._index = {}
            for i, n in enumerate(self.names):
                self._index.setdefault(n, i)
        return self._index[name]

    def nearest(self, name: str) -> str | None:
        """The suggestion for the unknown ``name``, or ``None``."""
        if name in self._cache:
            return self._cache[name]
        found: str | None
        if len(self.names) <= min(SCAN_LIMIT, self.budget.left):
            self.budget.left -= len(self.names)
            found = nearest(name, self.names)
        else:
            found = self._one_edit(name)
        if len(self._cache) < 10_000:
            self._cache[name] = found
        return found

    def _one_edit(self, name: str) -> str | None:
        if len(name) <= 1 or len(name) > 200:
            return None
        if self._alphabet is None:
            chars: set[str] = set()
            for n in self.names:
                chars.update(n)
            self._alphabet = "".join(sorted(chars))
        if len(self._alphabet) > 200:
            return None
        hits = [c for c in one_edit_away(name, self._alphabet) if len(c) > 1 and self._has(c)]
        return min(hits, key=self._position) if hits else None

    def did_you_mean(self, name: str) -> str:
        """``" (did you mean 'X'?)"`` or ``""``."""
        close = self.nearest(name)
        return f" (did you mean {close!r}?)" if close is not None else ""
