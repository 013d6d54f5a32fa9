"""Flight files: the telemetry of a flown payload, read and validated, and synthetic flights
made from a run's own samples (docs/flights.md).

A flight file is CSV (or parquet) with units in its column names:

- ``time_s``: the flight's clock, strictly increasing (any origin; see ``entry_time_s``);
- ``p_dps, q_dps, r_dps``: the rates a strapdown gyro measures in the body axes (x along the
  body axis from the nose aft, as the model's; docs/model.md section 1), deg/s;
- optionally ``altitude_m`` (pressure altitude) or ``pressure_pa`` (static pressure, turned
  into the pressure altitude by the project's USSA-1976,
  :func:`reentry_mc.atmosphere.pressure_altitude`); with both, ``pressure_pa`` is used;
- optionally ``deploy``: 0 before the deployment, 1 from it on (the first 1 is the event).

The CSV is read by the rules of every other data file of the project (the core's
``csv_text``: a header line naming the columns, ``#`` comment lines and blank lines
skipped, an optional byte-order mark, fields optionally in double quotes). A comment line
``# key = value`` with one of the keys of :data:`METADATA_KEYS` is metadata: ``vehicle``
(a name) and ``mass_kg`` (the flown mass, checked against the run's vehicle),
``deploy_time_s`` (the deployment on the file's clock, when there is no ``deploy`` column)
and ``entry_time_s`` (the clock's time at the entry interface, to compare the deployment
time with the run's). A parquet file holds them as JSON under the schema metadata key
:data:`PARQUET_METADATA_KEY`.

Every error is a :class:`~reentry_mc.errors.TableError` on one line naming the file, the line
(and data row) and the column: ``flight.csv line 9 (data row 7), column q_dps: 'abc' is
not a number``. Refused: a missing or repeated column, a row with more fields than the
header, an empty or non-numeric or non-finite value (a telemetry drop-out: remove the row,
the comparison interpolates between rows), a time that does not increase, a rate beyond
:data:`MAX_RATE_DPS`, an altitude or pressure outside the atmosphere model, a ``deploy``
value other than 0 or 1, and a flight whose deployment is not given. Columns that are not
flight columns (a telemetry file's accelerations, temperatures, ...) are ignored with a
:class:`FlightWarning` naming them: a misspelt rate column is then also reported missing.

:func:`synthesize` makes the flight a body-fixed gyro would have recorded on a sample of a
run (its full history replayed from the results file, the model's rates turned into body
axes, gyro noise and bias added); :func:`write_flight` writes a flight file.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from .body_rates import FRAME_FREE, frame_free_rates
from .errors import TableError

__all__ = [
    "Flight",
    "FlightWarning",
    "read_flight",
    "synthesize",
    "write_flight",
    "flight_error",
    "TIME_COLUMN",
    "RATE_COLUMNS",
    "ALTITUDE_COLUMN",
    "PRESSURE_COLUMN",
    "DEPLOY_COLUMN",
    "COLUMNS",
    "METADATA_KEYS",
    "PARQUET_METADATA_KEY",
    "MAX_RATE_DPS",
    "MIN_ROWS",
    "GYRO_NOISE_DENSITY_DPS_RTHZ",
    "GYRO_BANDWIDTH_HZ",
    "GYRO_ZERO_RATE_OFFSET_DPS",
]

#: The flight's clock column.
TIME_COLUMN = "time_s"
#: The gyro's body-axis rates.
RATE_COLUMNS = ("p_dps", "q_dps", "r_dps")
#: Pressure altitude, m.
ALTITUDE_COLUMN = "altitude_m"
#: Static pressure, Pa.
PRESSURE_COLUMN = "pressure_pa"
#: The deployment flag: 0 before, 1 from the deployment on.
DEPLOY_COLUMN = "deploy"
#: Every column a flight file may have.
COLUMNS = (TIME_COLUMN, *RATE_COLUMNS, ALTITUDE_COLUMN, PRESSURE_COLUMN, DEPLOY_COLUMN)
#: The metadata keys of a flight file (``# key = value`` comment lines of a CSV) and their types.
METADATA_KEYS = {"vehicle": str, "mass_kg": float, "deploy_time_s": float, "entry_time_s": float}
#: Schema metadata key of a parquet flight file's metadata (JSON of :data:`METADATA_KEYS`).
PARQUET_METADATA_KEY = b"reentry_mc_flight"
#: The largest rate magnitude a flight file may hold, deg/s: the range of the widest-range
#: gyros sold (Analog Devices ADXRS649, +-20,000 deg/s; the usual MEMS parts end at
#: +-2000 deg/s). Beyond it a value is not a reading but a unit or scaling error (raw counts,
#: millidegrees) and is refused. A re-entering payload turns at a few hundred deg/s at most.
MAX_RATE_DPS = 20_000.0
#: Fewest rows of a flight file.
MIN_ROWS = 2

#: Rate noise density of the synthetic gyro, deg/s/sqrt(Hz): a MEMS gyro's (Bosch BMI088
#: datasheet, gyroscope output noise 0.014 deg/s/sqrt(Hz)).
GYRO_NOISE_DENSITY_DPS_RTHZ = 0.014
#: Its output filter bandwidth, Hz (the BMI088's 32 Hz filter at its 100 Hz output data
#: rate): the white noise of one sample is the density times sqrt(bandwidth), 0.08 deg/s,
#: whatever rate the file is then sampled at.
GYRO_BANDWIDTH_HZ = 32.0
#: Bound of its zero-rate offset (bias) per axis, deg/s (BMI088 datasheet: +-1 deg/s). Each
#: synthetic flight draws a constant bias per axis uniformly within it.
GYRO_ZERO_RATE_OFFSET_DPS = 1.0
#: Header lines of a synthetic flight file start with this text (docs, tests and readers key on it).
SYNTHETIC_LABEL = "SYNTHETIC flight"


class FlightWarning(UserWarning):
    """Something about a flight or its comparison that the user must read (an ignored column,
    a deployment outside the run's altitudes, another vehicle, ...)."""


def flight_error(
    source: str, reason: str, *, line: int | None = None, row: int | None = None, column: str | None = None
) -> TableError:
    """A :class:`~reentry_mc.errors.TableError` on one line: ``<source> line L (data row R),
    column C: reason`` (the parts that are known); attributes ``table`` ("flight"),
    ``reason``, ``path``, ``line``, ``row``, ``column``."""
    where = source
    if line is not None:
        where += f" line {line}" + (f" (data row {row})" if row is not None else "")
    elif row is not None:
        where += f" data row {row}"
    if column is not None:
        where += f", column {column}"
    e = TableError(f"invalid flight file {where}: {reason}")
    e.table, e.reason, e.path, e.line, e.row, e.column = "flight", reason, source, line, row, column
    return e


def _warn(messages: list[str], text: str) -> None:
    messages.append(text)
    warnings.warn(text, FlightWarning, stacklevel=3)


# ====================================================================== the flight
@dataclass
class Flight:
    """A validated flight.

    ``data``: ``time_s``, ``p_dps``, ``q_dps``, ``r_dps`` and, when the file has an altitude,
    ``altitude_m`` (the pressure altitude; from ``pressure_pa`` when given, which is kept);
    ``deploy_time_s``: the deployment on the file's clock and ``deploy_source`` where it came
    from; ``metadata``: the file's :data:`METADATA_KEYS`; ``source``: the file (or
    ``"flight frame"``); ``lines``: each row's line in the file (None for a frame or parquet);
    ``warnings``: what was reported while reading.
    """

    data: pd.DataFrame
    deploy_time_s: float
    deploy_source: str
    source: str
    metadata: dict[str, Any] = field(default_factory=dict)
    altitude_source: str | None = None
    lines: np.ndarray | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        """The file's name (without its folder)."""
        return os.path.basename(self.source)

    @property
    def has_altitude(self) -> bool:
        return ALTITUDE_COLUMN in self.data.columns

    def rates(self) -> pd.DataFrame:
        """The frame-free quantities at every row (:data:`reentry_mc.body_rates.FRAME_FREE`)
        with ``time_s``, ``t_to_deploy_s`` and ``altitude_m`` (when the flight has one)."""
        d = self.data
        out = {TIME_COLUMN: d[TIME_COLUMN].to_numpy(), "t_to_deploy_s": d[TIME_COLUMN].to_numpy() - self.deploy_time_s}
        out.update(frame_free_rates(*(d[c].to_numpy() for c in RATE_COLUMNS)))
        if self.has_altitude:
            out[ALTITUDE_COLUMN] = d[ALTITUDE_COLUMN].to_numpy()
        return pd.DataFrame(out)

    def at_deployment(self) -> dict[str, float]:
        """The frame-free quantities and the altitude at the deployment: the deployment row's
        values, or between two rows the linear interpolation of each quantity (of the
        magnitudes, not of the rotating components)."""
        r = self.rates()
        t = r[TIME_COLUMN].to_numpy()
        out = {k: float(np.interp(self.deploy_time_s, t, r[k].to_numpy())) for k in FRAME_FREE}
        if self.has_altitude:
            out[ALTITUDE_COLUMN] = float(np.interp(self.deploy_time_s, t, r[ALTITUDE_COLUMN].to_numpy()))
        return out


# ====================================================================== reading
def csv_fields(line: str) -> list[str]:
    """The fields of a CSV line (csv_text::fields: split at commas, whitespace and double quotes stripped)."""
    out = []
    for f in line.split(","):
        f = f.strip()
        if len(f) >= 2 and f[0] == '"' and f[-1] == '"':
            f = f[1:-1]
        out.append(f.strip())
    return out


def _metadata_line(text: str) -> tuple[str, str] | None:
    body = text.lstrip()[1:].strip()
    key, eq, value = body.partition("=")
    key = key.strip()
    if not eq or key not in METADATA_KEYS:
        return None
    value = value.strip()
    if len(value) >= 2 and value[0] == value[-1] and value[0] in "\"'":
        value = value[1:-1]
    return key, value


def read_text(path: str, error: Callable[[str, str], Exception]) -> str:
    """The text of the UTF-8 file ``path`` (a byte-order mark dropped); ``error(path,
    reason)`` is the exception raised for a file that does not exist, is a folder, cannot be
    read or is not UTF-8 text."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise error(path, f"does not exist (looked for {os.path.abspath(path)})") from None
    except IsADirectoryError:
        raise error(path, "is a folder, not a CSV file") from None
    except OSError as e:
        raise error(path, f"cannot be read ({e.strerror or e})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(path, f"is not a UTF-8 text file (invalid byte at offset {e.start})") from None
    return text.removeprefix("\ufeff")


def _read_csv(path: str):
    text = read_text(path, flight_error)
    header: tuple[int, list[str]] | None = None
    rows: list[tuple[int, list[str]]] = []
    meta_text: dict[str, tuple[int, str]] = {}
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            kv = _metadata_line(s)
            if kv is not None:
                if kv[0] in meta_text:
                    raise flight_error(path, f"{kv[0]} is given twice (also on line {meta_text[kv[0]][0]})", line=n)
                meta_text[kv[0]] = (n, kv[1])
            continue
        if header is None:
            header = (n, csv_fields(line))
        else:
            rows.append((n, csv_fields(line)))
    if header is None:
        raise flight_error(path, "has no header line (the first line that is not a # comment must name the columns)")
    return header, rows, meta_text


def _metadata_values(source: str, meta_text: Mapping[str, tuple[int | None, Any]]) -> dict[str, Any]:
    meta: dict[str, Any] = {}
    for k, (line, v) in meta_text.items():
        if METADATA_KEYS[k] is float:
            try:
                x = float(v)
            except (TypeError, ValueError):
                raise flight_error(source, f"{k} = {v!r} is not a number", line=line) from None
            if not math.isfinite(x) or (k == "mass_kg" and x <= 0):
                raise flight_error(
                    source, f"{k} = {v!r} (allowed: {'> 0 kg' if k == 'mass_kg' else 'a finite number'})", line=line
                )
            meta[k] = x
        else:
            meta[k] = str(v)
    return meta


def _columns_of_csv(source: str, header, rows) -> tuple[dict[str, np.ndarray], list[str], np.ndarray]:
    hline, names = header
    _check_names(source, names, hline)
    known = [c for c in COLUMNS if c in names]
    idx = {c: names.index(c) for c in known}
    cols = {c: np.empty(len(rows)) for c in known}
    for i, (n, f) in enumerate(rows):
        if len(f) > len(names):
            raise flight_error(
                source,
                f"has {len(f)} fields but the header has {len(names)} (a decimal comma or a thousands separator? "
                "write 0.5 and 1000)",
                line=n,
                row=i + 1,
            )
        for c in known:
            s = f[idx[c]] if idx[c] < len(f) else ""
            if s == "":
                raise flight_error(
                    source, "missing value (a telemetry drop-out? remove the row)", line=n, row=i + 1, column=c
                )
            try:
                x = float(s)
            except ValueError:
                raise flight_error(source, f"{s!r} is not a number", line=n, row=i + 1, column=c) from None
            cols[c][i] = x
    return cols, names, np.array([n for n, _ in rows], dtype=np.int64)


def _check_names(source: str, names: list[str], line: int | None) -> None:
    for c in COLUMNS:
        if names.count(c) > 1:
            raise flight_error(source, "appears more than once in the header", line=line, column=c)
    for c in (TIME_COLUMN, *RATE_COLUMNS):
        if c not in names:
            raise flight_error(
                source,
                f"missing from the header (its columns: {', '.join(names)}; required: "
                f"{', '.join((TIME_COLUMN, *RATE_COLUMNS))}, in deg/s about the body axes)",
                line=line,
                column=c,
            )


def _columns_of_frame(source: str, df: pd.DataFrame) -> tuple[dict[str, np.ndarray], list[str]]:
    names = [str(c) for c in df.columns]
    _check_names(source, names, None)
    cols = {}
    for c in COLUMNS:
        if c not in names:
            continue
        try:
            cols[c] = pd.to_numeric(df[c], errors="raise").to_numpy(dtype=np.float64, na_value=np.nan)
        except (TypeError, ValueError):
            bad = next(
                i for i, v in enumerate(df[c]) if not isinstance(v, (int, float, np.number)) or isinstance(v, bool)
            )
            raise flight_error(source, f"{df[c].iloc[bad]!r} is not a number", row=bad + 1, column=c) from None
    return cols, names


def _read_parquet(path: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except FileNotFoundError:
        raise flight_error(path, f"does not exist (looked for {os.path.abspath(path)})") from None
    except (pa.ArrowInvalid, OSError) as e:
        raise flight_error(path, f"is not a parquet file ({e})") from None
    md = table.schema.metadata or {}
    meta = {}
    if PARQUET_METADATA_KEY in md:
        try:
            meta = json.loads(md[PARQUET_METADATA_KEY])
        except ValueError:
            raise flight_error(path, f"its {PARQUET_METADATA_KEY.decode()} metadata is not JSON") from None
        if not isinstance(meta, dict):
            raise flight_error(path, f"its {PARQUET_METADATA_KEY.decode()} metadata is not a JSON object")
    return table.to_pandas(), meta


def read_flight(flight, *, deploy_time_s: float | None = None) -> Flight:
    """Read and validate a flight (module documentation).

    Parameters
    ----------
    flight : path or DataFrame
        A CSV or parquet flight file (``.parquet``/``.pq``), or a frame of its columns (its
        ``attrs`` may hold the :data:`METADATA_KEYS`).
    deploy_time_s : float, optional
        The deployment on the flight's clock; it takes the place of the file's ``deploy``
        column or ``deploy_time_s`` metadata (a :class:`FlightWarning` when they differ).

    Returns
    -------
    Flight

    Raises
    ------
    TableError
        Any of the refusals of the module documentation, naming the file, the line and row
        and the column.

    Examples
    --------
    >>> import pandas as pd, reentry_mc as rm
    >>> f = rm.flights.read_flight(pd.DataFrame({"time_s": [0.0, 0.1], "p_dps": [90.0, 89.0],
    ...     "q_dps": [3.0, 0.0], "r_dps": [4.0, 5.0], "deploy": [0, 1]}))
    >>> f.deploy_time_s, f.at_deployment()["transverse_dps"]
    (0.1, 5.0)
    """
    if isinstance(flight, Flight):
        if deploy_time_s is None:
            return flight
        again = flight.data.drop(columns=[ALTITUDE_COLUMN] if flight.altitude_source == PRESSURE_COLUMN else [])
        again.attrs = {**flight.metadata, "source": flight.source}
        return read_flight(again, deploy_time_s=deploy_time_s)
    lines = None
    if isinstance(flight, pd.DataFrame):
        source = str(flight.attrs.get("source", "flight frame"))
        cols, names = _columns_of_frame(source, flight)
        meta_raw = {k: (None, flight.attrs[k]) for k in METADATA_KEYS if k in flight.attrs}
    elif isinstance(flight, (str, os.PathLike)):
        source = os.fspath(flight)
        if os.path.splitext(source)[1].lower() in (".parquet", ".pq"):
            df, meta = _read_parquet(source)
            cols, names = _columns_of_frame(source, df)
            unknown_meta = [k for k in meta if k not in METADATA_KEYS]
            if unknown_meta:
                raise flight_error(
                    source, f"unknown metadata key(s) {unknown_meta} (allowed: {', '.join(METADATA_KEYS)})"
                )
            meta_raw = {k: (None, v) for k, v in meta.items()}
        else:
            header, rows, meta_text = _read_csv(source)
            cols, names, lines = _columns_of_csv(source, header, rows)
            meta_raw = dict(meta_text)
    else:
        raise flight_error(
            "flight", f"a {type(flight).__name__} (allowed: a CSV or parquet file path, or a DataFrame of its columns)"
        )
    meta = _metadata_values(source, meta_raw)
    messages: list[str] = []
    unknown = [c for c in names if c not in COLUMNS]
    if unknown:
        _warn(
            messages,
            f"{source}: column(s) {', '.join(unknown)} are not flight columns and are ignored (flight columns: "
            f"{', '.join(COLUMNS)})",
        )
    at = (lambda i: {"line": int(lines[i]), "row": i + 1}) if lines is not None else (lambda i: {"row": i + 1})
    n = len(cols[TIME_COLUMN])
    if n < MIN_ROWS:
        raise flight_error(source, f"has {n} data row(s): a flight needs at least {MIN_ROWS}")
    for c, v in cols.items():
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            i = int(bad[0])
            raise flight_error(
                source,
                f"{v[i]} is not a finite number (a telemetry drop-out? remove the row)",
                column=c,
                **at(i),
            )
    t = cols[TIME_COLUMN]
    steps = np.flatnonzero(np.diff(t) <= 0)
    if steps.size:
        i = int(steps[0]) + 1
        raise flight_error(
            source,
            f"{t[i]:g} s does not increase from the row before ({t[i - 1]:g} s); the time must increase strictly",
            column=TIME_COLUMN,
            **at(i),
        )
    for c in RATE_COLUMNS:
        big = np.flatnonzero(np.abs(cols[c]) > MAX_RATE_DPS)
        if big.size:
            i = int(big[0])
            raise flight_error(
                source,
                f"{cols[c][i]:g} deg/s is beyond any gyro's range (allowed: |rate| <= {MAX_RATE_DPS:g} deg/s; a unit or "
                "scaling error? the rates are deg/s)",
                column=c,
                **at(i),
            )
    data = {TIME_COLUMN: t, **{c: cols[c] for c in RATE_COLUMNS}}
    altitude_source = None
    if PRESSURE_COLUMN in cols:
        from .atmosphere import pressure_altitude

        pr = cols[PRESSURE_COLUMN]
        p_lo, p_hi = _pressure_range()
        out = np.flatnonzero((pr < p_lo) | (pr > p_hi))
        if out.size:
            i = int(out[0])
            raise flight_error(
                source,
                f"{pr[i]:g} Pa is outside the atmosphere model ({p_lo:.4g} to {p_hi:.6g} Pa, USSA-1976 from 150 km "
                "down to -5 km)",
                column=PRESSURE_COLUMN,
                **at(i),
            )
        data[ALTITUDE_COLUMN] = pressure_altitude(pr)
        data[PRESSURE_COLUMN] = pr
        altitude_source = PRESSURE_COLUMN
        if ALTITUDE_COLUMN in cols:
            _warn(
                messages,
                f"{source}: both {ALTITUDE_COLUMN} and {PRESSURE_COLUMN}: the pressure altitude of {PRESSURE_COLUMN} is "
                f"used (the deployment switch's measure), {ALTITUDE_COLUMN} is ignored",
            )
    elif ALTITUDE_COLUMN in cols:
        from .atmosphere import MAX_ALTITUDE_M, MIN_ALTITUDE_M

        h = cols[ALTITUDE_COLUMN]
        out = np.flatnonzero((h < MIN_ALTITUDE_M) | (h > MAX_ALTITUDE_M))
        if out.size:
            i = int(out[0])
            raise flight_error(
                source,
                f"{h[i]:g} m is outside the atmosphere model [{MIN_ALTITUDE_M:g}, {MAX_ALTITUDE_M:g}] m",
                column=ALTITUDE_COLUMN,
                **at(i),
            )
        data[ALTITUDE_COLUMN] = h
        altitude_source = ALTITUDE_COLUMN
    frame = pd.DataFrame(data)

    # ------------------------------------------------------------ the deployment
    from_column = None
    if DEPLOY_COLUMN in cols:
        d = cols[DEPLOY_COLUMN]
        bad = np.flatnonzero((d != 0) & (d != 1))
        if bad.size:
            i = int(bad[0])
            raise flight_error(
                source, f"{d[i]:g} (allowed: 0 before the deployment, 1 from it on)", column=DEPLOY_COLUMN, **at(i)
            )
        ones = np.flatnonzero(d == 1)
        if not ones.size:
            raise flight_error(
                source,
                "no row is 1: the deployment is the first row with deploy = 1 (or give deploy_time_s=T)",
                column=DEPLOY_COLUMN,
            )
        k = int(ones[0])
        where = at(k)
        place = f"line {where['line']} (data row {k + 1})" if "line" in where else f"data row {k + 1}"
        from_column = (float(t[k]), f"column {DEPLOY_COLUMN}, {place}")
    candidates = []
    if deploy_time_s is not None:
        try:
            td = float(deploy_time_s)
        except (TypeError, ValueError):
            td = math.nan
        if not math.isfinite(td):
            raise flight_error(source, f"deploy_time_s={deploy_time_s!r} (allowed: a time on the flight's clock, s)")
        candidates.append((td, "deploy_time_s argument"))
    if "deploy_time_s" in meta:
        line = meta_raw["deploy_time_s"][0]
        candidates.append((meta["deploy_time_s"], "deploy_time_s metadata" + (f" (line {line})" if line else "")))
    if from_column is not None:
        candidates.append(from_column)
    if not candidates:
        raise flight_error(
            source,
            f"no deployment given: add a column {DEPLOY_COLUMN} (0 before, 1 from the deployment on), a header line "
            "'# deploy_time_s = T', or give deploy_time_s=T",
        )
    td, how = candidates[0]
    for other, other_how in candidates[1:]:
        if other != td:
            _warn(
                messages,
                f"{source}: the deployment of the {how} ({td:g} s) and of the {other_how} ({other:g} s) differ; the "
                f"{how} is used",
            )
    if not t[0] <= td <= t[-1]:
        raise flight_error(
            source,
            f"the deployment at {td:g} s ({how}) is outside the flight's time span [{t[0]:g}, {t[-1]:g}] s",
            column=DEPLOY_COLUMN if how.startswith("column") else None,
        )
    return Flight(
        data=frame,
        deploy_time_s=td,
        deploy_source=how,
        source=source,
        metadata=meta,
        altitude_source=altitude_source,
        lines=lines,
        warnings=messages,
    )


def _pressure_range() -> tuple[float, float]:
    from .atmosphere import MAX_ALTITUDE_M, MIN_ALTITUDE_M, atmosphere

    return atmosphere(MAX_ALTITUDE_M)["pressure_pa"], atmosphere(MIN_ALTITUDE_M)["pressure_pa"]


# ====================================================================== synthetic flights
def synthesize(
    run,
    sample: int,
    *,
    rate_hz: float | None = None,
    start_time_s: float | None = None,
    noise_density_dps_rthz: float = GYRO_NOISE_DENSITY_DPS_RTHZ,
    bandwidth_hz: float = GYRO_BANDWIDTH_HZ,
    bias_dps=None,
    altitude: str | None = PRESSURE_COLUMN,
    deploy: str = "column",
    seed: int = 0,
) -> pd.DataFrame:
    """The flight a strapdown gyro would have recorded on sample ``sample`` of a run.

    The sample is replayed from the results file with its full history
    (:func:`reentry_mc.replay`: every step, checked bit for bit against its row); its rates,
    resolved in the model's frame (the 7-state model's non-rolling aeroballistic frame, the
    6-DOF model's plane of alpha), are turned into body axes by the frame's roll
    (:func:`reentry_mc.body_rates.body_rates`: phi_b, or phi + phi_b), the gyro's noise and
    bias are added, and the altitude is that of the sample's own point-mass trajectory
    (:func:`reentry_mc.trajectory` with its mass, drag, density and flight-path inputs; the
    6-DOF model's coupled flight differs from it by the coupling, docs/six_dof.md).

    Parameters
    ----------
    run : path
        A results file (or dataset folder) written by ``run_dispersions``.
    sample : int
        The sample to fly; it must have deployed (status ok).
    rate_hz : float, optional
        The file's sampling rate: rows every 1 / rate_hz s ending exactly at the
        deployment, the model's p, q, r (in its frame) and the frame's roll linearly
        interpolated between the model's steps. None (default): the model's own steps
        (0.08 s, 0.16 s in the near-vacuum entry and the slow descent for the paper
        vehicle), with no interpolation.
    start_time_s : float, optional
        Keep only the rows from this time on (a telemetry that starts late).
    noise_density_dps_rthz, bandwidth_hz : float
        The gyro's white noise: each row gets normal noise of standard deviation
        ``noise_density * sqrt(bandwidth)`` per axis (defaults: a MEMS gyro's,
        :data:`GYRO_NOISE_DENSITY_DPS_RTHZ`, :data:`GYRO_BANDWIDTH_HZ`); 0 for none.
    bias_dps : float or 3 floats, optional
        The gyro's constant bias per axis (p, q, r), deg/s. None: drawn uniformly within
        +-:data:`GYRO_ZERO_RATE_OFFSET_DPS` per axis; 0 for none.
    altitude : {"pressure_pa", "altitude_m", None}
        Record the static pressure (the standard pressure of the trajectory's altitude,
        without noise), the altitude, or neither.
    deploy : {"column", "metadata"}
        Mark the deployment by the ``deploy`` column or by ``deploy_time_s`` in the metadata.
    seed : int
        Seed of the noise and of the drawn bias.

    Returns
    -------
    DataFrame
        The flight's columns; ``.attrs``: the :data:`METADATA_KEYS` (``vehicle``, ``mass_kg``
        the sample's mass, ``entry_time_s`` the model clock's entry interface,
        ``deploy_time_s`` with ``deploy="metadata"``), ``comments`` (the header lines that
        label it synthetic and say how it was made), ``sample``, ``truth`` (the noise-free
        frame-free quantities at deployment: the sample's row).

    Examples
    --------
    >>> import reentry_mc as rm, tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "runs.parquet")
    >>> _ = rm.run_dispersions(n=4, seed=3, out=f, progress=False, return_frame=False)
    >>> fl = rm.flights.synthesize(f, 2, rate_hz=10.0, seed=1)
    >>> list(fl.columns)
    ['time_s', 'p_dps', 'q_dps', 'r_dps', 'pressure_pa', 'deploy']
    """
    from .body_rates import FRAME_ROLL, body_rates, frame_roll_deg
    from .errors import invalid
    from .replays import engine_options, replay
    from .results import read_metadata
    from .simulation import trajectory
    from .vehicle import Vehicle

    if altitude not in (PRESSURE_COLUMN, ALTITUDE_COLUMN, None):
        raise invalid("altitude", repr(altitude), f"{PRESSURE_COLUMN!r}, {ALTITUDE_COLUMN!r} or None")
    if deploy not in ("column", "metadata"):
        raise invalid("deploy", repr(deploy), "'column' or 'metadata'")
    if rate_hz is not None and not (isinstance(rate_hz, (int, float)) and math.isfinite(rate_hz) and rate_hz > 0):
        raise invalid("rate_hz", rate_hz, "a rate > 0 Hz, or None for the model's own steps")
    for name, x in (("noise_density_dps_rthz", noise_density_dps_rthz), ("bandwidth_hz", bandwidth_hz)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= 0):
            raise invalid(name, x, ">= 0")
    rep = replay(run, int(sample))
    row = rep.row.iloc[0]
    if row["status"] != "ok":
        raise invalid("sample", sample, f"a sample that deployed (status ok); sample {sample} is {row['status']!r}")
    meta = read_metadata(run)
    model = str(meta.get("model") or "7state")
    if model not in FRAME_ROLL:
        raise invalid("run", model, f"a run of one of the models {', '.join(FRAME_ROLL)}")
    h = rep.history
    t = h["t_s"].to_numpy(dtype=np.float64)
    td = float(row["t_deploy_s"])
    if t.size < 2 or t[-1] != td:
        raise invalid("sample", sample, "a replay whose history ends at its deployment time")
    roll = np.unwrap(np.radians(frame_roll_deg(h, model)))
    pqr = [h[c].to_numpy(dtype=np.float64) for c in RATE_COLUMNS]
    if rate_hz is None:
        grid = t
    else:
        k = int(math.floor((td - t[0]) * float(rate_hz) + 1e-9))
        grid = td - np.arange(k, -1, -1, dtype=np.float64) / float(rate_hz)
        grid[-1] = td
        pqr = [np.interp(grid, t, x) for x in pqr]
        roll = np.interp(grid, t, roll)
    p, q_m, r_m = pqr
    q_b, r_b = body_rates(q_m, r_m, roll)
    keep = np.ones(grid.size, dtype=bool) if start_time_s is None else grid >= float(start_time_s)
    if keep.sum() < MIN_ROWS:
        raise invalid("start_time_s", start_time_s, f"a time at least two rows before the deployment at {td:g} s")
    grid, p, q_b, r_b = grid[keep], p[keep], q_b[keep], r_b[keep]

    rng = np.random.default_rng(int(seed))
    bias = (
        rng.uniform(-GYRO_ZERO_RATE_OFFSET_DPS, GYRO_ZERO_RATE_OFFSET_DPS, 3)
        if bias_dps is None
        else np.broadcast_to(np.asarray(bias_dps, dtype=np.float64), (3,)).copy()
    )
    sigma = float(noise_density_dps_rthz) * math.sqrt(float(bandwidth_hz))
    noise = rng.normal(0.0, sigma, (grid.size, 3)) if sigma > 0 else np.zeros((grid.size, 3))
    out = {TIME_COLUMN: grid}
    for j, (c, x) in enumerate(zip(RATE_COLUMNS, (p, q_b, r_b))):
        out[c] = x + bias[j] + noise[:, j]

    vehicle = Vehicle(meta["vehicle"])
    if altitude is not None:
        opts = engine_options(meta)
        tr = trajectory(
            vehicle,
            mass_scale=float(row["mass_scale"]),
            drag_scale=float(row["drag_scale"]),
            density_scale=float(row["density_scale"]),
            flight_path_deg=float(row["flight_path_deg"]),
            dt_s=opts["trajectory_dt_s"],
            scheme=opts["scheme"],
        )
        t_tr = tr["t_s"].to_numpy()
        if altitude == PRESSURE_COLUMN:  # ln p between the nodes, as the core's pressure switch
            out[PRESSURE_COLUMN] = np.exp(np.interp(grid, t_tr, np.log(tr["pressure_pa"].to_numpy())))
        else:
            out[ALTITUDE_COLUMN] = np.interp(grid, t_tr, tr["altitude_m"].to_numpy())
    if deploy == "column":
        out[DEPLOY_COLUMN] = (grid >= td).astype(np.int64)
    frame = pd.DataFrame(out)

    cfg = meta["vehicle"]
    mass = float(cfg["mass"]["mass_kg"]) * float(row["mass_scale"])
    name = os.path.basename(os.fspath(run).rstrip("/\\"))
    frame_text = (
        "the non-rolling aeroballistic frame's q, r rotated by phi_b"
        if FRAME_ROLL[model] == "phib"
        else ("the plane-of-alpha frame's q, r rotated by phi + phi_b")
    )
    rows_text = (
        "the model's own steps"
        if rate_hz is None
        else f"{float(rate_hz):g} Hz, ending at the deployment (the model's rates interpolated between its steps)"
    )
    comments = [
        f"{SYNTHETIC_LABEL}, not a measured one: made by reentry_mc.flights.synthesize from sample {int(sample)} of "
        f"{name} (seed {meta.get('seed')}, model {model}, reentry-mc {meta.get('version')})",
        f"body rates: {frame_text} (a strapdown gyro's axes); rows: {rows_text}",
        f"gyro: white noise {sigma:.3g} deg/s per axis ({float(noise_density_dps_rthz):g} deg/s/sqrt(Hz) over "
        f"{float(bandwidth_hz):g} Hz), bias p, q, r = {bias[0]:+.3f}, {bias[1]:+.3f}, {bias[2]:+.3f} deg/s, noise seed {int(seed)}",
    ]
    if altitude is not None:
        comments.append(
            f"{altitude}: the sample's point-mass trajectory"
            + (" (the standard pressure at its altitude, no sensor noise)" if altitude == PRESSURE_COLUMN else "")
        )
    truth = {
        k: float(v) for k, v in frame_free_rates(row["p_deploy_dps"], row["q_deploy_dps"], row["r_deploy_dps"]).items()
    }
    frame.attrs.update(
        vehicle=str(cfg.get("name", "")),
        mass_kg=mass,
        entry_time_s=float(t[0]),
        comments=comments,
        sample=int(sample),
        truth=truth,
    )
    if deploy == "metadata":
        frame.attrs["deploy_time_s"] = td
    return frame


#: The format of each column in a written CSV flight file: 0.1 ms, 1e-4 deg/s (below any
#: gyro's noise), 1 mm, 7 significant digits of the pressure (which spans 6 decades).
_CSV_FORMATS = {
    TIME_COLUMN: ".4f",
    "p_dps": ".4f",
    "q_dps": ".4f",
    "r_dps": ".4f",
    ALTITUDE_COLUMN: ".3f",
    PRESSURE_COLUMN: ".7g",
}


#: The format of the numbers among a written CSV's metadata: times as the time column (so that a
#: deployment time is one of its rows), the mass to the gram.
_METADATA_FORMATS = {
    "deploy_time_s": _CSV_FORMATS[TIME_COLUMN],
    "entry_time_s": _CSV_FORMATS[TIME_COLUMN],
    "mass_kg": ".3f",
}


def write_flight(frame: pd.DataFrame, path, *, force: bool = False) -> str:
    """Write a flight (a frame of its columns, e.g. :func:`synthesize`'s) as CSV, or as parquet
    for a ``.parquet``/``.pq`` path. The ``comments`` of its ``attrs`` become ``#`` header lines
    (a parquet file's ``reentry_mc_flight_comments`` metadata) and its :data:`METADATA_KEYS`
    the ``# key = value`` lines (a parquet file's :data:`PARQUET_METADATA_KEY`). Written
    through :mod:`reentry_mc.results` (never over an existing file without ``force``,
    temporary name, renamed when complete); returns the path."""
    from .results import Output, atomic_path, check_outputs

    path = os.fspath(path)
    check_outputs([Output(path, "out")], force=force)
    cols = [c for c in COLUMNS if c in frame.columns]
    meta = {k: frame.attrs[k] for k in METADATA_KEYS if k in frame.attrs}
    comments = [str(c) for c in frame.attrs.get("comments", [])]
    if os.path.splitext(path)[1].lower() in (".parquet", ".pq"):
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(frame[cols].reset_index(drop=True), preserve_index=False)
        md = dict(table.schema.metadata or {})
        md[PARQUET_METADATA_KEY] = json.dumps(meta).encode()
        md[b"reentry_mc_flight_comments"] = json.dumps(comments).encode()
        with atomic_path(path) as tmp:
            pq.write_table(table.replace_schema_metadata(md), tmp)
        return path
    lines = [f"# {c}" for c in comments]
    lines += [f"# {k} = {format(v, _METADATA_FORMATS[k]) if k in _METADATA_FORMATS else v}" for k, v in meta.items()]
    lines.append(",".join(cols))
    formatted = [
        frame[c].map(lambda x, fmt=_CSV_FORMATS[c]: format(x, fmt)) if c in _CSV_FORMATS else frame[c].astype(str)
        for c in cols
    ]
    body = [",".join(vals) for vals in zip(*formatted)]
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write("\n".join(lines + body) + "\n")
    return path
