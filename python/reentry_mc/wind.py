"""Wind profiles for the 6-DOF model: the day's environment, not the vehicle.

A profile is a CSV file with the columns ``altitude_m, wind_east_m_s, wind_north_m_s``
(geometric altitude, strictly increasing; the components of the air's velocity, i.e. the
direction it blows *toward*), or the built-in ``"calm"`` (still air). The core
interpolates it linearly in altitude and holds the end rows' values beyond them (end a
profile with a zero row if the wind should stop). Lines starting with ``#`` are comments.

A sample scales the profile by ``wind_scale`` and rotates it by ``wind_direction_deg``
about the local vertical, clockwise seen from above (both dispersion parameters, nominal 1
and 0). The 7-state model has no wind: a run with it refuses a wind profile other than
calm and a dispersed wind parameter (:func:`reentry_mc.run_dispersions`).

A run stores the profile itself in its metadata (:meth:`WindProfile.to_dict`), so it can be
reproduced without the CSV file.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import invalid

__all__ = ["WindProfile", "as_wind", "COLUMNS", "CALM"]

#: The columns of a wind profile file.
COLUMNS = ("altitude_m", "wind_east_m_s", "wind_north_m_s")
#: Name of the built-in still-air profile.
CALM = "calm"


@dataclass(frozen=True)
class WindProfile:
    """A wind profile (see the module documentation). ``source`` says where it came from."""

    altitude_m: tuple[float, ...] = ()
    wind_east_m_s: tuple[float, ...] = ()
    wind_north_m_s: tuple[float, ...] = ()
    source: str = field(default=CALM, compare=False)

    def __post_init__(self) -> None:
        cols = (self.altitude_m, self.wind_east_m_s, self.wind_north_m_s)
        if len({len(c) for c in cols}) != 1:
            raise invalid(
                "wind", f"columns of lengths {', '.join(str(len(c)) for c in cols)}", "three columns of equal length"
            )
        for name, c in zip(COLUMNS, cols):
            for k, x in enumerate(c):
                if not math.isfinite(x):
                    raise invalid(f"wind.{name}", f"{x} in row {k + 1}", "finite numbers")
        a = self.altitude_m
        for k in range(1, len(a)):
            if a[k] <= a[k - 1]:
                raise invalid(
                    "wind.altitude_m", f"{a[k]} after {a[k - 1]} in row {k + 1}", "strictly increasing altitudes"
                )

    @classmethod
    def calm(cls) -> WindProfile:
        """Still air."""
        return cls()

    @property
    def is_calm(self) -> bool:
        """True when the air is still at every altitude."""
        return all(x == 0.0 for x in self.wind_east_m_s + self.wind_north_m_s)

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> WindProfile:
        """Read a profile file (columns :data:`COLUMNS`, a header row, ``#`` comments)."""
        p = os.fspath(path)
        try:
            with open(p, newline="", encoding="utf-8-sig") as f:
                numbered = [
                    (n, line) for n, line in enumerate(f, start=1) if line.strip() and not line.lstrip().startswith("#")
                ]
        except OSError as e:
            raise invalid("wind", f"{p!r}, which cannot be read ({e.strerror or e})", "a readable CSV file") from None
        rows = [next(csv.reader([line])) for _, line in numbered]
        lines = [n for n, _ in numbered]
        if not rows:
            raise invalid("wind", p, f"a CSV file with the header {', '.join(COLUMNS)} and at least one row")
        header = [h.strip() for h in rows[0]]
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise invalid(
                "wind",
                f"{p!r} without the column(s) {', '.join(missing)}",
                f"a CSV file with the columns {', '.join(COLUMNS)}",
            )
        idx = [header.index(c) for c in COLUMNS]
        cols: list[list[float]] = [[], [], []]
        for n, r in enumerate(rows[1:], start=2):
            if len(r) != len(header):  # one rule for every row: exactly the header's fields
                raise invalid(
                    "wind",
                    f"{p!r} line {lines[n - 1]} (data row {n - 1}) with {len(r)} fields",
                    f"every row with the header's {len(header)} fields ({', '.join(header)})",
                )
            for j, k in enumerate(idx):
                try:
                    cols[j].append(float(r[k]))
                except (ValueError, IndexError):
                    raise invalid(
                        f"wind.{COLUMNS[j]}",
                        f"{r[k] if k < len(r) else 'nothing'!r} in data row {n - 1} of {p!r}",
                        "a number",
                    ) from None
        if not cols[0]:
            raise invalid("wind", f"{p!r} with no data row", "at least one row")
        return cls(tuple(cols[0]), tuple(cols[1]), tuple(cols[2]), source=p)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> WindProfile:
        """The profile of :meth:`to_dict` (as a results file's metadata stores it)."""
        altitude_m, wind_east_m_s, wind_north_m_s = (tuple(float(x) for x in d.get(c, ())) for c in COLUMNS)
        return cls(altitude_m, wind_east_m_s, wind_north_m_s, source=str(d.get("source", CALM)))

    def to_dict(self) -> dict[str, Any]:
        """The profile as plain data: its columns and its source."""
        return {
            "source": self.source,
            **{c: list(v) for c, v in zip(COLUMNS, (self.altitude_m, self.wind_east_m_s, self.wind_north_m_s))},
        }

    def core_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The core's form: three float64 arrays, or None for calm air."""
        if not self.altitude_m:
            return None
        return tuple(
            np.asarray(c, dtype=np.float64) for c in (self.altitude_m, self.wind_east_m_s, self.wind_north_m_s)
        )  # type: ignore[return-value]

    def at(self, altitude_m: float) -> tuple[float, float]:
        """(east, north) at ``altitude_m`` (linear, ends held), m/s."""
        if not self.altitude_m:
            return 0.0, 0.0
        return (
            float(np.interp(altitude_m, self.altitude_m, self.wind_east_m_s)),
            float(np.interp(altitude_m, self.altitude_m, self.wind_north_m_s)),
        )


def as_wind(wind) -> WindProfile:
    """A :class:`WindProfile` from None or ``"calm"`` (still air), a CSV path, a mapping of the
    three columns (or :meth:`WindProfile.to_dict`), or a profile."""
    if wind is None or (isinstance(wind, str) and wind == CALM):
        return WindProfile.calm()
    if isinstance(wind, WindProfile):
        return wind
    if isinstance(wind, (str, os.PathLike)):
        return WindProfile.from_csv(wind)
    if isinstance(wind, Mapping):
        missing = [c for c in COLUMNS if c not in wind]
        if missing:
            raise invalid("wind", f"a mapping without {', '.join(missing)}", f"the columns {', '.join(COLUMNS)}")
        return WindProfile.from_dict(wind)
    raise invalid(
        "wind", type(wind).__name__, "None or 'calm', a CSV file path, a mapping of the columns, or a WindProfile"
    )
