"""Read-only containers for the metadata a results frame carries in ``df.attrs``.

pandas copies ``DataFrame.attrs`` with :func:`copy.deepcopy` whenever an operation makes a
new frame or Series from another (pandas 3: every column access, every arithmetic result,
every ``abs()`` or ``quantile()`` on the way). A run's metadata holds the nominal case's
history (tens of kB of lists), so each of those copies cost ~0.6 ms, against ~0.02 ms for
the 10,000-row column itself (in a profile, a quarter of ``reentry-mc stats`` and a ninth of
``reentry-mc report`` were spent in them; docs/performance.md, session 9).

:func:`freeze` turns the metadata's dicts and lists into :class:`FrozenDict` and
:class:`FrozenList`: still ``dict`` and ``list`` (``isinstance``, ``==``, ``json.dumps``,
pickling and ``dict(x)`` / ``list(x)`` work as before), read-only, and, being read-only, a
(deep) copy of one is the object itself, as for a tuple or a string. A copy to change:
:func:`thaw`.
"""

from __future__ import annotations

from typing import Any, NoReturn

#: The message of the TypeError a change of a frozen value raises.
READ_ONLY = (
    "the metadata of a results frame is read-only (the record of its run); "
    "reentry_mc.frozen.thaw(value) gives a copy to change"
)
#: The types of a list that :func:`freeze` copies whole (nothing in it to freeze).
_ATOMIC = frozenset({float, int, bool, str, type(None)})


def _read_only(self: Any, *args: Any, **kwargs: Any) -> NoReturn:
    raise TypeError(READ_ONLY)


class FrozenDict(dict):
    """A ``dict`` that cannot change: its copies and deep copies are itself."""

    __slots__ = ()
    __setitem__ = __delitem__ = __ior__ = clear = pop = popitem = setdefault = update = _read_only

    def __copy__(self) -> "FrozenDict":
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> "FrozenDict":
        return self

    def __reduce__(self) -> tuple[type, tuple[dict[Any, Any]]]:
        return FrozenDict, (dict(self),)


class FrozenList(list):
    """A ``list`` that cannot change: its copies and deep copies are itself."""

    __slots__ = ()
    __setitem__ = __delitem__ = __iadd__ = __imul__ = append = extend = insert = pop = remove = clear = sort = (
        reverse
    ) = _read_only

    def __copy__(self) -> "FrozenList":
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> "FrozenList":
        return self

    def __reduce__(self) -> tuple[type, tuple[list[Any]]]:
        return FrozenList, (list(self),)


def freeze(value: Any) -> Any:
    """``value`` with every dict in it a :class:`FrozenDict`, every list a :class:`FrozenList`
    and every tuple a tuple of frozen items (other values as they are)."""
    if isinstance(value, FrozenDict | FrozenList):
        return value
    if isinstance(value, dict):
        return FrozenDict({k: freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        if _ATOMIC.issuperset(map(type, value)):  # a column of numbers: copied as it is, at C speed
            return FrozenList(value)
        return FrozenList(freeze(v) for v in value)
    if isinstance(value, tuple):
        return tuple(freeze(v) for v in value)
    return value


def thaw(value: Any) -> Any:
    """A copy of ``value`` with plain, changeable dicts and lists in place of the frozen ones."""
    if isinstance(value, dict):
        return {k: thaw(v) for k, v in value.items()}
    if isinstance(value, list):
        return [thaw(v) for v in value]
    if isinstance(value, tuple):
        return tuple(thaw(v) for v in value)
    return value
