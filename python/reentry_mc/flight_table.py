"""Past-flights tables: the deployment observations of flown payloads, one row per flight,
read and validated for a calibration (docs/flights.md, "Calibrating the unknowns").

A past-flights table is CSV (or parquet, or a DataFrame) with units in its column names:

- ``flight``: a name per flight (unique);
- one or more **observed quantities**, the frame-free rates at deployment that ``compare``
  uses (:data:`reentry_mc.body_rates.FRAME_FREE`): ``p_dps`` (the spin, signed),
  ``abs_p_dps`` (|p|), ``transverse_dps`` (sqrt(q^2 + r^2)), ``omega_dps`` (the total rate);
- for each of them its **measurement uncertainty**, the standard deviation of the
  measurement error (the gyro's noise and its bias after calibration), deg/s, > 0:
  ``p_sigma_dps``, ``abs_p_sigma_dps``, ``transverse_sigma_dps``, ``omega_sigma_dps``;
- optionally ``altitude_m`` (the pressure altitude at deployment, checked against the
  study's), ``vehicle`` (a name) and ``mass_kg`` (the flown mass), checked against the
  study's vehicle.

The CSV follows the rules of the project's other data files: a header line naming the
columns, ``#`` comment lines and blank lines skipped, fields optionally in double quotes.

The total rate is sqrt(p^2 + transverse^2): a table may give it, or the spin and the
transverse rate, not all three (the same measurement would count twice); likewise ``p_dps``
or ``abs_p_dps``, not both. Every error is a :class:`~reentry_mc.errors.TableError` on one
line naming the file, the line and the column; an unknown column is refused with the
closest known one.

:func:`observation_row` turns a flight file (:func:`reentry_mc.flights.read_flight`) into
a row of such a table: its frame-free rates at deployment.
"""

from __future__ import annotations

import difflib
import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .body_rates import FRAME_FREE
from .errors import TableError
from .flights import csv_fields, read_text

__all__ = [
    "FlightTable",
    "read_flight_table",
    "observation_row",
    "NAME_COLUMN",
    "QUANTITIES",
    "SIGMA_COLUMNS",
    "OPTIONAL_COLUMNS",
    "TABLE_COLUMNS",
]

#: The column naming each flight.
NAME_COLUMN = "flight"
#: The quantities a flight may report (the frame-free rates at deployment, deg/s).
QUANTITIES = FRAME_FREE
#: The measurement uncertainty column of each quantity (one standard deviation, deg/s).
SIGMA_COLUMNS = {q: q.removesuffix("_dps") + "_sigma_dps" for q in QUANTITIES}
#: Optional columns: the deployment's pressure altitude and the flown vehicle.
OPTIONAL_COLUMNS = ("altitude_m", "vehicle", "mass_kg")
#: Every column a past-flights table may have.
TABLE_COLUMNS = (NAME_COLUMN, *QUANTITIES, *SIGMA_COLUMNS.values(), *OPTIONAL_COLUMNS)
#: Quantities that are functions of others: not given together.
_REDUNDANT = (
    (("p_dps", "abs_p_dps"), "|p| is the magnitude of p: give one of them"),
    (
        ("omega_dps", "transverse_dps", "p_dps"),
        "the total rate is sqrt(p^2 + transverse^2): give it, or the spin and the transverse rate, not all three",
    ),
    (
        ("omega_dps", "transverse_dps", "abs_p_dps"),
        "the total rate is sqrt(|p|^2 + transverse^2): give it, or the spin and the transverse rate, not all three",
    ),
)


def _error(source: str, reason: str, *, line: int | None = None, column: str | None = None) -> TableError:
    where = source + (f" line {line}" if line is not None else "") + (f", column {column}" if column else "")
    e = TableError(f"invalid past-flights table {where}: {reason}")
    for k, v in (("table", "flights"), ("reason", reason), ("path", source), ("line", line), ("column", column)):
        setattr(e, k, v)
    return e


@dataclass
class FlightTable:
    """A validated past-flights table.

    ``data``: one row per flight (``flight``, the quantities, their ``*_sigma_dps``, and the
    optional columns given); ``quantities``: the observed quantities, in the order of
    :data:`QUANTITIES`; ``source``: the file (or ``"flights frame"``); ``lines``: each row's
    line in a CSV file; ``comments``: its ``#`` lines."""

    data: pd.DataFrame
    quantities: tuple[str, ...]
    source: str
    lines: list[int] | None = None
    comments: list[str] = field(default_factory=list)

    @property
    def names(self) -> list[str]:
        return [str(x) for x in self.data[NAME_COLUMN]]

    def observations(self) -> np.ndarray:
        """(flights, quantities): the observed values."""
        return self.data[list(self.quantities)].to_numpy(dtype=np.float64)

    def sigmas(self) -> np.ndarray:
        """(flights, quantities): their measurement standard deviations."""
        return self.data[[SIGMA_COLUMNS[q] for q in self.quantities]].to_numpy(dtype=np.float64)

    def line_of(self, i: int) -> int | None:
        return None if self.lines is None else self.lines[i]

    def to_records(self) -> list[dict[str, Any]]:
        """The table as JSON-ready rows (the posterior file's metadata keeps them)."""
        out = []
        for rec in self.data.to_dict(orient="records"):
            out.append({k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in rec.items()})
        return out


def _read_csv(path: str) -> tuple[list[str], list[list[str]], list[int], int, list[str]]:
    text = read_text(path, _error)
    header: list[str] | None = None
    hline = 0
    rows: list[list[str]] = []
    lines: list[int] = []
    comments: list[str] = []
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            comments.append(s[1:].strip())
            continue
        if header is None:
            header, hline = csv_fields(line), n
        else:
            rows.append(csv_fields(line))
            lines.append(n)
    if header is None:
        raise _error(path, "has no header line (the first line that is not a # comment must name the columns)")
    return header, rows, lines, hline, comments


def _check_columns(source: str, names: list[str], line: int | None) -> tuple[str, ...]:
    for c in names:
        if names.count(c) > 1:
            raise _error(source, "appears more than once in the header", line=line, column=c)
        if c not in TABLE_COLUMNS:
            close = difflib.get_close_matches(c, TABLE_COLUMNS, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise _error(
                source,
                f"unknown column (allowed: {NAME_COLUMN}; the quantities {', '.join(QUANTITIES)}, each with its "
                f"measurement uncertainty {', '.join(SIGMA_COLUMNS.values())}; optionally "
                f"{', '.join(OPTIONAL_COLUMNS)}){hint}",
                line=line,
                column=c,
            )
    if NAME_COLUMN not in names:
        raise _error(source, "missing from the header (a name per flight)", line=line, column=NAME_COLUMN)
    quantities = tuple(q for q in QUANTITIES if q in names)
    if not quantities:
        raise _error(
            source,
            f"no observed quantity (give at least one of {', '.join(QUANTITIES)}, each with its *_sigma_dps column)",
            line=line,
        )
    for q in QUANTITIES:
        if q in names and SIGMA_COLUMNS[q] not in names:
            raise _error(
                source,
                f"missing from the header: the measurement uncertainty of {q} (one standard deviation, deg/s, > 0)",
                line=line,
                column=SIGMA_COLUMNS[q],
            )
        if SIGMA_COLUMNS[q] in names and q not in names:
            raise _error(source, f"an uncertainty without its quantity {q}", line=line, column=SIGMA_COLUMNS[q])
    for group, why in _REDUNDANT:
        if all(q in quantities for q in group):
            raise _error(source, f"columns {', '.join(group)} given together: {why}", line=line)
    return quantities


def read_flight_table(flights) -> FlightTable:
    """Read and validate a past-flights table (module documentation): a CSV or parquet
    file, or a DataFrame.

    Raises
    ------
    TableError
        An unknown or repeated column, a missing ``flight`` column, no observed quantity, a
        quantity without its uncertainty, redundant quantities, an empty or non-numeric or
        non-finite value, an uncertainty that is not > 0, a repeated flight name, no row.
    """
    comments: list[str] = []
    lines: list[int] | None = None
    if isinstance(flights, FlightTable):
        return flights
    if isinstance(flights, pd.DataFrame):
        source = "flights frame"
        names = [str(c) for c in flights.columns]
        quantities = _check_columns(source, names, None)
        raw = flights.copy()
        raw.columns = names
        records = [[row[c] for c in names] for _, row in raw.iterrows()]
    elif isinstance(flights, (str, os.PathLike)):
        source = os.fspath(flights)
        if os.path.splitext(source)[1].lower() in (".parquet", ".pq"):
            try:
                frame = pd.read_parquet(source)
            except FileNotFoundError:
                raise _error(source, f"does not exist (looked for {os.path.abspath(source)})") from None
            except (OSError, ValueError) as e:
                raise _error(source, f"is not a parquet file ({e})") from None
            names = [str(c) for c in frame.columns]
            quantities = _check_columns(source, names, None)
            records = [[row[c] for c in frame.columns] for _, row in frame.iterrows()]
        else:
            names, records, lines, hline, comments = _read_csv(source)
            quantities = _check_columns(source, names, hline)
    else:
        raise _error(
            str(flights), f"not a table ({type(flights).__name__}; allowed: a CSV or parquet file, or a DataFrame)"
        )
    if not records:
        raise _error(source, "has no flight (no data row)")
    cols: dict[str, list[Any]] = {c: [] for c in names}
    for i, rec in enumerate(records):
        line = None if lines is None else lines[i]
        if len(rec) != len(names):
            raise _error(source, f"has {len(rec)} fields but the header has {len(names)}", line=line)
        for c, v in zip(names, rec):
            if c in (NAME_COLUMN, "vehicle"):
                s = "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v).strip()
                if c == NAME_COLUMN and not s:
                    raise _error(source, "an empty flight name", line=line, column=c)
                cols[c].append(s or None)
                continue
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise _error(source, f"{v!r} is not a number", line=line, column=c) from None
            if not math.isfinite(x):
                what = "an empty value" if isinstance(v, str) and not v else f"{v!r}"
                raise _error(source, f"{what} (allowed: a finite number)", line=line, column=c)
            if c.endswith("_sigma_dps") and x <= 0:
                raise _error(
                    source,
                    f"{x:g} (allowed: a standard deviation > 0 deg/s: no measurement is exact, and the "
                    "likelihood needs its spread)",
                    line=line,
                    column=c,
                )
            if c == "mass_kg" and x <= 0:
                raise _error(source, f"{x:g} (allowed: > 0 kg)", line=line, column=c)
            cols[c].append(x)
    seen: dict[str, int] = {}
    for i, nm in enumerate(cols[NAME_COLUMN]):
        if nm in seen:
            raise _error(
                source,
                f"the flight name {nm!r} is given twice (rows {seen[nm] + 1} and {i + 1})",
                line=None if lines is None else lines[i],
                column=NAME_COLUMN,
            )
        seen[nm] = i
    data = pd.DataFrame({c: cols[c] for c in TABLE_COLUMNS if c in cols})
    return FlightTable(data=data, quantities=quantities, source=source, lines=lines, comments=comments)


def observation_row(
    flight, *, sigma_dps: float | dict[str, float], quantities=("p_dps", "transverse_dps"), name: str | None = None
) -> dict[str, Any]:
    """One row of a past-flights table from a flight file (:func:`reentry_mc.flights.read_flight`):
    its frame-free rates at deployment (:meth:`reentry_mc.flights.Flight.at_deployment`), the
    given measurement uncertainty (one value for every quantity, or one per quantity), its
    altitude at deployment when it has one, and its ``vehicle`` and ``mass_kg`` lines."""
    from .flights import read_flight

    fl = read_flight(flight)
    at = fl.at_deployment()
    row: dict[str, Any] = {NAME_COLUMN: name or os.path.splitext(fl.name)[0]}
    for q in quantities:
        if q not in QUANTITIES:
            from .errors import invalid

            raise invalid("quantities", repr(q), f"one of {', '.join(QUANTITIES)}")
        row[q] = at[q]
        row[SIGMA_COLUMNS[q]] = float(sigma_dps[q] if isinstance(sigma_dps, dict) else sigma_dps)
    if "altitude_m" in at:
        row["altitude_m"] = at["altitude_m"]
    for k in ("vehicle", "mass_kg"):
        if k in fl.metadata:
            row[k] = fl.metadata[k]
    return row
