"""Read-only containers for the metadata a results frame carries in ``df.attrs``.

pandas copies ``DataFrame.attrs`` with :func:`copy.deepcopy` whenever an operation makes a
new frame or Series from another (pandas 3: every column access, every arithmetic result,
every ``abs()`` or ``quantile()`` on the way). A run's metadata holds the nominal case's
history (tens of kB of lists), so each of those copies cost ~0.6 ms, against ~0.02 ms for
the 10,000-row column itself (in a profile, a quarter of ``reentry-mc stats`` and a ninth of
``reentry-mc report`` were spent in them; docs/performance.md, "A results frame's metadata, read-only").

:func:`freeze` turns the metadata's dicts and lists into :class:`FrozenDict` and
:class:`FrozenList`: still ``dict`` and ``list`` (``isinstance``, ``==``, ``json.dumps``,
pickling and ``dict(x)`` / ``list(x)`` work as before), read-only, and, being read-only, a
(deep) copy of one is the object itself, as for a tuple or a string. A copy to change:
:func:`thaw`.

The top level of a results frame's ``attrs`` is a :class:`RunMetadata`: its run's keys
(``seed``, ``n``, ``vehicle``, ...) can be neither replaced nor deleted, so that
``df.attrs["seed"] = 5`` raises instead of silently changing the record a report or a
replay reads; a key of one's own can be added (``df.attrs["note"] = ...``) and changed.
pandas gives a frame it derives from another (``df[mask]``, ``df.copy()``, a column) a
plain ``dict`` copy of ``attrs`` (its ``attrs`` setter makes one; pandas 2 and 3): the
values in it are still frozen, its top level is the derived frame's own to change, and the
run's frame is untouched either way.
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

    def __copy__(self) -> FrozenDict:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> FrozenDict:
        return self

    def __reduce__(self) -> tuple[type, tuple[dict[Any, Any]]]:
        return FrozenDict, (dict(self),)


class FrozenList(list):
    """A ``list`` that cannot change: its copies and deep copies are itself."""

    __slots__ = ()
    __setitem__ = __delitem__ = __iadd__ = __imul__ = append = extend = insert = pop = remove = clear = sort = (
        reverse
    ) = _read_only

    def __copy__(self) -> FrozenList:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> FrozenList:
        return self

    def __reduce__(self) -> tuple[type, tuple[list[Any]]]:
        return FrozenList, (list(self),)


#: The message of the TypeError a change of a run's key in a results frame's ``attrs`` raises.
RUN_KEY_READ_ONLY = (
    "df.attrs[{key!r}] belongs to the record of the run and is read-only; add keys of your own "
    "(df.attrs['note'] = ...), or reentry_mc.frozen.thaw(df.attrs) gives a copy to change"
)


class RunMetadata(dict):
    """The top level of a results frame's ``attrs``: the run's keys read-only, keys of
    one's own free (module documentation)."""

    __slots__ = ("_run_keys",)

    def __init__(self, meta: Any = (), *, run_keys: Any = None):
        super().__init__(meta)
        self._run_keys = frozenset(self if run_keys is None else run_keys)

    def _refuse(self, key: Any) -> None:
        if key in self._run_keys:
            raise TypeError(RUN_KEY_READ_ONLY.format(key=key))

    def __setitem__(self, key: Any, value: Any) -> None:
        self._refuse(key)
        super().__setitem__(key, value)

    def __delitem__(self, key: Any) -> None:
        self._refuse(key)
        super().__delitem__(key)

    def pop(self, key: Any, *default: Any) -> Any:
        self._refuse(key)
        return super().pop(key, *default)

    def popitem(self) -> NoReturn:
        raise TypeError(RUN_KEY_READ_ONLY.format(key="..."))

    def clear(self) -> NoReturn:
        raise TypeError(RUN_KEY_READ_ONLY.format(key="..."))

    def setdefault(self, key: Any, default: Any = None) -> Any:
        if key in self:
            return self[key]
        self[key] = default
        return default

    def update(self, *args: Any, **kwargs: Any) -> None:
        for k, v in dict(*args, **kwargs).items():
            self[k] = v

    # dict's own |= bypasses update(), so the run keys' check needs this override; mypy accepts
    # an __ior__ beside dict's overloaded __or__ only if it repeats those overloads with
    # dict's own type variables, which a subclass cannot name.
    def __ior__(self, other: Any) -> RunMetadata:  # type: ignore[misc]
        self.update(other)
        return self

    def __copy__(self) -> RunMetadata:
        return RunMetadata(self, run_keys=self._run_keys)

    def __deepcopy__(self, memo: dict[int, Any]) -> RunMetadata:
        import copy

        return RunMetadata({k: copy.deepcopy(v, memo) for k, v in self.items()}, run_keys=self._run_keys)

    def __reduce__(self) -> Any:
        return _run_metadata, (dict(self), sorted(self._run_keys, key=str))


def _run_metadata(meta: dict[Any, Any], run_keys: list[Any]) -> RunMetadata:
    return RunMetadata(meta, run_keys=run_keys)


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
