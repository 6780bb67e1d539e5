"""The preferred conflict of an infeasible problem: QuickXplain (Junker 2004), from answers alone.

A solver's unsatisfiable core is *a* conflict, but which one depends on the solver's release
and back end. The conflict computed here depends on the problem alone: for items
``c_0, c_1, …, c_{n-1}`` in a fixed order (𝒪's constraint groups: sites, then frozen
prefixes Φ, then sync requirements Ψ) and a monotone consistency check (a superset of an
inconsistent set is inconsistent), the **preferred conflict** is the inconsistent set ``X``
whose largest index is as small as possible, then its second largest, and so on. Exactly:

- it is the inconsistent set of least weight ``Σ_{i ∈ X} 2^i``; equivalently, the least
  inconsistent set when sets are compared by their index lists sorted in *decreasing* order,
  lexicographically (a proper prefix comes first). It is unique, and it is a minimal conflict
  (every proper subset is consistent), since removing an element lowers the weight;
- it is built greedily: while the chosen elements ``K`` (none at first) are consistent on
  their own, choose the least ``k`` with ``{c_0 … c_k} ∪ K`` inconsistent (so ``k_1`` is the
  least ``k`` with ``{c_0 … c_k}`` inconsistent, and each next one is smaller);
- it is the empty set when the empty set is inconsistent (the hard part alone has no
  solution).

:func:`preferred_conflict` computes it with Junker's QuickXplain, using nothing but the
consistent/inconsistent answers of the check: given correct answers the result is unique, so
the solver that gives them (z3 of any release, CaDiCaL) cannot change it. It needs at most
about ``2k·log2(n/k) + 2k`` checks for a conflict of ``k`` of ``n`` items (Junker).

:class:`Known` and :func:`remembering` save checks without changing a single answer: a set
that contains a known conflict (a solver's core is one) is inconsistent, and a subset of a
set found consistent is consistent. These are facts of a monotone check, so a check they
answer would have given the same answer; they only decide which checks are *asked*, never
what the answer is.

This module imports no solver: the check is a callback.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Hashable, Sequence
from typing import Generic, TypeVar

__all__ = ["Known", "Undecided", "preferred_conflict", "remembering"]

T = TypeVar("T", bound=Hashable)


class Undecided(Exception):
    """A consistency check answered ``None`` (unknown): no conflict is proven preferred."""


def preferred_conflict(
    items: Sequence[T], is_consistent: Callable[[tuple[T, ...]], bool | None]
) -> tuple[T, ...] | None:
    """The preferred conflict of ``items`` (module docstring), by QuickXplain.

    Parameters
    ----------
    items
        Distinct items, most preferred to keep out of a conflict *last*: the conflict avoids
        late items as long as it can (its largest index is the least possible, and so on).
    is_consistent
        The check, assumed monotone: a superset of an inconsistent group is inconsistent. It
        is only given groups in the order of ``items``; ``None`` means unknown.

    Returns
    -------
    tuple | None
        The preferred conflict, in the order of ``items``; ``()`` if the empty group is
        inconsistent; ``None`` if all of ``items`` together are consistent (no conflict).

    Raises
    ------
    Undecided
        If a check answered ``None``: a conflict that is not proven preferred (or minimal) is
        never returned.
    ValueError
        If ``items`` has duplicates.
    """
    order = list(items)
    if len(set(order)) != len(order):
        raise ValueError("preferred_conflict: duplicate items")

    def consistent(group: Collection[int]) -> bool:
        answer = is_consistent(tuple(order[i] for i in sorted(group)))
        if answer is None:
            raise Undecided
        return answer

    everything = range(len(order))
    if consistent(everything):
        return None
    if not order:
        return ()
    found = _quickxplain(consistent, (), False, list(everything))
    # QuickXplain takes its background (here the empty group) to be consistent. If it is not,
    # every check answers inconsistent, and the recursion then always returns {c_0}: only
    # that result needs the empty group checked (usually implied by an earlier consistent
    # answer, so a remembering check asks nothing).
    if found == [0] and not consistent(()):
        return ()
    return tuple(order[i] for i in sorted(found))


def _quickxplain(
    consistent: Callable[[Collection[int]], bool],
    background: tuple[int, ...],
    added: bool,
    candidates: list[int],
) -> list[int]:
    """Junker's QUICKXPLAIN'(B, Δ, C): the preferred conflict's part in ``candidates`` (an
    index range), given that ``background`` (the earlier indices, or the conflict's part
    found among the later ones) is kept and that ``background ∪ candidates`` is inconsistent.
    ``added``: the background grew since the last check (Δ ≠ ∅), so it may be inconsistent
    alone, which makes the part empty."""
    if added and not consistent(background):
        return []
    if len(candidates) == 1:
        return candidates
    half = len(candidates) // 2
    early, late = candidates[:half], candidates[half:]
    # the late part first, with every early item kept: the conflict avoids late items
    late_part = _quickxplain(consistent, background + tuple(early), True, late)
    early_part = _quickxplain(consistent, background + tuple(late_part), bool(late_part), early)
    return early_part + late_part


class Known(Generic[T]):
    """What the answers of a monotone consistency check so far imply about other groups.

    A group containing a known conflict is inconsistent; a group inside a group found
    consistent is consistent. Nothing else is inferred.
    """

    def __init__(self) -> None:
        self._conflicts: list[frozenset[T]] = []
        self._consistent: list[frozenset[T]] = []

    def implied(self, group: Collection[T]) -> bool | None:
        """The answer the known facts imply for ``group``, or ``None`` if they imply none."""
        s = frozenset(group)
        if any(c <= s for c in self._conflicts):
            return False
        if any(s <= c for c in self._consistent):
            return True
        return None

    def add_conflict(self, group: Collection[T]) -> None:
        """Record that ``group`` is inconsistent (e.g. a solver's unsatisfiable core)."""
        s = frozenset(group)
        if not any(c <= s for c in self._conflicts):
            self._conflicts = [c for c in self._conflicts if not s <= c] + [s]

    def add_consistent(self, group: Collection[T]) -> None:
        """Record that ``group`` is consistent."""
        s = frozenset(group)
        if not any(s <= c for c in self._consistent):
            self._consistent = [c for c in self._consistent if not c <= s] + [s]


def remembering(
    check: Callable[[tuple[T, ...]], tuple[bool | None, Collection[T]]],
    known: Known[T] | None = None,
) -> Callable[[tuple[T, ...]], bool | None]:
    """A consistency check that asks ``check`` only when ``known`` implies no answer.

    Parameters
    ----------
    check
        ``check(group)`` → ``(answer, core)``: the answer as for :func:`preferred_conflict`
        and, for ``False``, an inconsistent part of ``group`` (a solver's unsatisfiable core;
        ``group`` itself will do). A core that is not part of ``group`` is not trusted: the
        group itself is recorded instead.
    known
        The facts to use and extend (default: none yet).

    Returns
    -------
    Callable
        ``is_consistent(group)``: the same answers as ``check``'s, for a monotone check.
    """
    facts: Known[T] = Known() if known is None else known

    def is_consistent(group: tuple[T, ...]) -> bool | None:
        implied = facts.implied(group)
        if implied is not None:
            return implied
        answer, core = check(group)
        if answer is True:
            facts.add_consistent(group)
        elif answer is False:
            part = frozenset(core)
            facts.add_conflict(part if part <= frozenset(group) else group)
        return answer

    return is_consistent
