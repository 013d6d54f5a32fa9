"""One flight against the prediction of a run: where the flown rates fall among the run's
samples, at the deployment and along the flight (docs/flights.md).

The comparison is made in the quantities that do not depend on the frame the rates are
resolved in (:mod:`reentry_mc.body_rates`): the spin p and |p|, the transverse rate
sqrt(q^2 + r^2) and the total rate sqrt(p^2 + q^2 + r^2). The models' q, r are not a gyro's
(the 7-state model's frame does not roll with the body), but these are the same in both.

**At the deployment**, for each quantity: the flight's value, its percentile among the
run's ok samples (the mid-rank empirical CDF, 100 (#below + #equal / 2) / n_ok), whether it
lies in the run's central band (P0.5-P99.5 by default, :data:`BAND_PERCENTILES`), and the
run's P50. Failed samples have no deployment state: they are left out of the percentile
and the band, counted in ``attrs["n_failed"]``, and ``attrs["percentile_with_failed"]``
gives the range the percentile would span had every failed sample deployed below or above
the flight. With an altitude in the flight also the pressure altitude, the time since the
entry interface (when the flight's clock can be tied to it) and the Mach number from the
descent rate.

**Along the flight**, when the run kept histories (``run --histories K``,
``<results>.histories/``): the band of the kept samples' frame-free magnitudes against the
time to deployment (:func:`reentry_mc.stats.histories.history_bands`, each sample aligned
at its own deployment), evaluated at the flight's rows, and the intervals where the
flight leaves it (``attrs["exits"]``).
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from ..body_rates import FRAME_FREE, frame_free_rates
from ..errors import ResultsFileError, invalid
from ..flights import ALTITUDE_COLUMN, Flight, FlightWarning, read_flight
from .histories import FRAME_FREE_MAGNITUDES, history_bands

__all__ = [
    "compare",
    "percentile_of",
    "find_exits",
    "other_vehicle",
    "sampled_masses_kg",
    "mass_outside",
    "BAND_PERCENTILES",
    "ALTITUDE_TOLERANCE_M",
    "MASS_TOLERANCE",
    "DESCENT_RATE_WINDOW_S",
    "EXIT_MERGE_GAP_S",
    "RUN_COLUMNS",
    "TABLE_COLUMNS",
]

#: The run's central band a flight is judged against, percentiles (the central 99 %).
BAND_PERCENTILES = (0.5, 99.5)
#: How far outside the run's deployment altitudes a flight's deployment may lie before it is
#: reported, m: a pressure-altitude trigger puts every sample at the same altitude, and a
#: barometric switch's tolerance of about 1 % of the pressure is 75 m at 4.6 km.
ALTITUDE_TOLERANCE_M = 100.0
#: How far outside the run's sampled masses a flight's ``mass_kg`` may lie before it is
#: reported (relative): the scale of a payload's weighing and of its expendables.
MASS_TOLERANCE = 0.01
#: The flight's descent rate at deployment is the slope at the deployment of a parabola
#: through its altitude over this time before it, s (the parachute's deceleration after it is
#: left out).
DESCENT_RATE_WINDOW_S = 2.0
#: Excursions out of the band on the same side closer than this are one (gyro noise at the
#: band's edge would otherwise split one excursion into many), s.
EXIT_MERGE_GAP_S = 1.0
#: The results columns the comparison reads.
RUN_COLUMNS = (
    "sample",
    "status",
    "t_deploy_s",
    "altitude_deploy_m",
    "mach_deploy",
    "p_deploy_dps",
    "q_deploy_dps",
    "r_deploy_dps",
    "omega_deploy_dps",
    "mass_scale",
)
#: The columns of the comparison table.
TABLE_COLUMNS = ("quantity", "unit", "flight", "percentile", "inside", "band_lo", "run_p50", "band_hi", "n", "note")
#: What each row of the table is.
_ROWS = {
    "p_dps": ("deg/s", "spin about the body axis (signed)"),
    "abs_p_dps": ("deg/s", "|spin|"),
    "transverse_dps": ("deg/s", "transverse rate sqrt(q^2 + r^2)"),
    "omega_dps": ("deg/s", "total rate sqrt(p^2 + q^2 + r^2)"),
    "altitude_m": ("m", "pressure altitude at deployment"),
    "t_since_entry_s": ("s", "time from the entry interface to deployment"),
    "mach": ("-", "Mach number from the descent rate (vertical descent)"),
}


def other_vehicle(flight_vehicle: Any, vehicle_name: str) -> bool:
    """Whether a flight's ``vehicle`` names another vehicle than ``vehicle_name`` (case and
    surrounding spaces ignored; unknown on either side: no)."""
    return (
        flight_vehicle is not None
        and bool(vehicle_name)
        and str(flight_vehicle).strip().casefold() != vehicle_name.strip().casefold()
    )


def sampled_masses_kg(vehicle_cfg: Mapping[str, Any], mass_scale: np.ndarray) -> tuple[float, float]:
    """The smallest and largest mass the samples flew, kg: the vehicle's ``mass.mass_kg``
    times the smallest and largest ``mass_scale``."""
    m0 = float((vehicle_cfg.get("mass") or {}).get("mass_kg", math.nan))
    scales = np.asarray(mass_scale, dtype=np.float64)
    return m0 * float(np.nanmin(scales)), m0 * float(np.nanmax(scales))


def mass_outside(mass_kg: float, lo: float, hi: float) -> bool:
    """Whether a flight's mass lies outside the sampled masses ``lo``-``hi`` by more than
    :data:`MASS_TOLERANCE`."""
    return not lo * (1 - MASS_TOLERANCE) <= mass_kg <= hi * (1 + MASS_TOLERANCE)


def percentile_of(values: np.ndarray, x: float) -> float:
    """The mid-rank percentile of ``x`` among ``values``: 100 (#(v < x) + #(v == x) / 2) / n
    (``scipy.stats.percentileofscore(values, x, kind="mean")``)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0 or not math.isfinite(x):
        return math.nan
    below, equal = np.count_nonzero(v < x), np.count_nonzero(v == x)
    return 100.0 * (below + 0.5 * equal) / v.size


def _run_frame(run) -> tuple[pd.DataFrame, dict[str, Any], str | None]:
    from ..results import read_results

    path = None
    if isinstance(run, (str, os.PathLike)):
        path = os.fspath(run)
        df = read_results(path)  # ResultsFileError: missing, not parquet, not reentry-mc's, missing columns
    elif isinstance(run, pd.DataFrame):
        df = run
    else:
        raise invalid(
            "run", type(run).__name__, "a results file or dataset folder, or a results frame (rm.read_results)"
        )
    meta = dict(df.attrs)
    where = path or "the run frame"
    if not isinstance(meta.get("vehicle"), dict):
        raise ResultsFileError(
            f"invalid results {where!r}: no run metadata (vehicle) - not a results file of reentry-mc run",
            path=path or "",
            reason="metadata",
        )
    missing = [c for c in RUN_COLUMNS if c not in df.columns]
    if missing:
        raise ResultsFileError(
            f"invalid results {where!r}: missing columns {missing} (a results file of reentry-mc run has them)",
            path=path or "",
            reason="columns",
        )
    return df, meta, path


def _deployment_values(ok: pd.DataFrame) -> dict[str, np.ndarray]:
    out = frame_free_rates(*(ok[f"{c}_deploy_dps"].to_numpy(dtype=np.float64) for c in "pqr"))
    out["omega_dps"] = ok["omega_deploy_dps"].to_numpy(dtype=np.float64)
    out["altitude_m"] = ok["altitude_deploy_m"].to_numpy(dtype=np.float64)
    out["t_since_entry_s"] = ok["t_deploy_s"].to_numpy(dtype=np.float64)  # the entry time is subtracted later
    out["mach"] = ok["mach_deploy"].to_numpy(dtype=np.float64)
    return out


def _descent_mach(fl: Flight) -> tuple[float, str]:
    """Mach at deployment from the flight's descent rate, assuming a vertical descent."""
    from ..atmosphere import atmosphere

    d = fl.data
    t, h = d["time_s"].to_numpy(), d[ALTITUDE_COLUMN].to_numpy()
    td = fl.deploy_time_s
    sel = (t >= td - DESCENT_RATE_WINDOW_S) & (t <= td)
    if np.count_nonzero(sel) < 2:
        before = np.flatnonzero(t <= td)[-2:]
        if before.size < 2:
            return math.nan, "not compared: fewer than two altitude rows up to the deployment"
        sel = np.zeros(t.size, dtype=bool)
        sel[before] = True
    deg = 2 if np.count_nonzero(sel) >= 4 else 1  # the descent decelerates: a parabola's slope at the end
    slope = float(np.polyfit(t[sel] - td, h[sel], deg)[-2])
    h_d = float(np.interp(td, t, h))
    a = atmosphere(h_d)["speed_of_sound_m_s"]
    fit = "a parabola" if deg == 2 else "a straight line"
    return -slope / a, (
        f"descent rate {-slope:.4g} m/s ({fit} through the altitude of the last {DESCENT_RATE_WINDOW_S:g} s, its slope "
        f"at deployment) over the USSA-1976 speed of sound at {h_d:.0f} m; assumes a vertical descent (reads low by "
        f"the factor sin|gamma| at a flight-path angle gamma)"
    )


def _entry_time(fl: Flight, entry_altitude_m: float) -> tuple[float | None, str]:
    if "entry_time_s" in fl.metadata:
        return float(fl.metadata["entry_time_s"]), "the flight's entry_time_s"
    if fl.has_altitude:
        t, h = fl.data["time_s"].to_numpy(), fl.data[ALTITUDE_COLUMN].to_numpy()
        above = np.flatnonzero(h >= entry_altitude_m)
        if above.size and above[-1] + 1 < h.size:
            i = int(above[-1])  # the last row above the entry altitude, then the crossing
            f = (h[i] - entry_altitude_m) / (h[i] - h[i + 1])
            return float(
                t[i] + f * (t[i + 1] - t[i])
            ), f"the flight's crossing of the entry altitude {entry_altitude_m:g} m"
    return None, (
        f"not compared: the flight's clock is not tied to the entry interface (give '# entry_time_s = T' in the flight "
        f"file, or an altitude history through the entry altitude {entry_altitude_m:g} m)"
    )


def find_exits(
    t_to_deploy_s: np.ndarray,
    values: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    time_s: np.ndarray | None = None,
    altitude_m: np.ndarray | None = None,
    merge_gap_s: float = EXIT_MERGE_GAP_S,
) -> list[dict[str, Any]]:
    """The intervals where ``values`` lie outside [``lo``, ``hi``] (NaN bounds: not judged):
    maximal runs of rows on one side, merged when closer than ``merge_gap_s``. Each: ``side``
    ("above"/"below"), ``start_to_deploy_s``, ``end_to_deploy_s``, ``duration_s``, ``rows``,
    ``peak_excess`` (the largest distance outside the band), and the flight's ``start_time_s``,
    ``end_time_s`` and ``start_altitude_m``, ``end_altitude_m`` when given."""
    t = np.asarray(t_to_deploy_s, dtype=np.float64)
    v, lo, hi = (np.asarray(x, dtype=np.float64) for x in (values, lo, hi))
    judged = np.isfinite(lo) & np.isfinite(hi)
    side = np.zeros(t.size, dtype=np.int8)
    side[judged & (v > hi)] = 1
    side[judged & (v < lo)] = -1
    runs: list[list[int]] = []
    k = 0
    while k < t.size:
        if side[k] == 0:
            k += 1
            continue
        j = k
        while j + 1 < t.size and side[j + 1] == side[k]:
            j += 1
        if runs and side[runs[-1][0]] == side[k] and t[k] - t[runs[-1][1]] < merge_gap_s:
            runs[-1][1] = j
        else:
            runs.append([k, j])
        k = j + 1
    out = []
    for a, b in runs:
        s = int(side[a])
        seg = slice(a, b + 1)
        sel = side[seg] == s
        excess = (v[seg] - hi[seg]) if s > 0 else (lo[seg] - v[seg])
        e = {
            "side": "above" if s > 0 else "below",
            "start_to_deploy_s": float(t[a]),
            "end_to_deploy_s": float(t[b]),
            "duration_s": float(t[b] - t[a]),
            "rows": int(np.count_nonzero(sel)),
            "peak_excess": float(np.nanmax(np.where(sel, excess, np.nan))),
        }
        if time_s is not None:
            e["start_time_s"], e["end_time_s"] = float(time_s[a]), float(time_s[b])
        if altitude_m is not None:
            e["start_altitude_m"], e["end_altitude_m"] = float(altitude_m[a]), float(altitude_m[b])
        out.append(e)
    return out


def _band_at(bands: pd.DataFrame, col: str, t: np.ndarray) -> np.ndarray:
    """A band column at times ``t`` (linear between grid points; NaN where the band is not drawn)."""
    g = bands["t_to_deploy_s"].to_numpy()
    y = bands[col].to_numpy()
    ok = np.isfinite(y)
    out = np.full(t.size, np.nan)
    if ok.sum() < 2:
        return out
    inside = (t >= g[ok][0]) & (t <= g[ok][-1])
    vals = np.interp(t[inside], g, np.where(ok, y, 0.0))
    # a time between a drawn and an undrawn grid point is not judged
    left = np.clip(np.searchsorted(g, t[inside], side="right") - 1, 0, g.size - 1)
    right = np.clip(left + 1, 0, g.size - 1)
    good = ok[left] & ok[right]
    vals[~good] = np.nan
    out[inside] = vals
    return out


def _histories(run, histories, path):
    from ..results import read_histories

    if histories is None:
        if path is None:
            return None, None
        hp = path.rstrip("/\\") + ".histories"
        if not os.path.isdir(hp):
            return None, hp
        return read_histories(hp), hp
    if isinstance(histories, pd.DataFrame):
        return histories, "the histories frame"
    hp = os.fspath(histories)
    return read_histories(hp), hp


def compare(run, flight, *, deploy_time_s: float | None = None, histories=None, band=BAND_PERCENTILES) -> pd.DataFrame:
    """Compare one flight with the prediction of a run (module documentation).

    Parameters
    ----------
    run : path or DataFrame
        A results file or dataset folder of ``reentry-mc run`` (its histories are read from
        ``<results>.histories/`` when they exist), or a results frame (``rm.read_results``).
    flight : path, DataFrame or Flight
        A flight file (:mod:`reentry_mc.flights`) or its frame.
    deploy_time_s : float, optional
        The deployment on the flight's clock, in place of the file's.
    histories : path or DataFrame, optional
        A histories dataset (``rm.read_histories``) in place of ``<results>.histories/``.
    band : (float, float)
        The run's band, percentiles (default the central 99 %, P0.5-P99.5).

    Returns
    -------
    DataFrame
        One row per compared quantity (:data:`TABLE_COLUMNS`): ``quantity``, ``unit``,
        ``flight`` (its value at deployment), ``percentile`` (among the run's ok samples),
        ``inside`` (in the band), ``band_lo``, ``run_p50``, ``band_hi``, ``n`` (the ok samples),
        ``note``. ``.attrs``: ``flight``, ``run``, ``deploy_time_s``, ``deploy_source``,
        ``band``, ``n``, ``n_ok``, ``n_failed``, ``failed`` (how failed samples count),
        ``percentile_with_failed``, ``model``, ``vehicle``, ``warnings``, ``histories``
        (``available``, ``samples``, ``excluded``, ``source``, ``hint``), ``bands`` (the
        history bands or None), ``flight_rates`` (the flight's frame-free quantities against
        ``t_to_deploy_s``, with the band at its rows), ``exits`` (a DataFrame: ``quantity``
        and the fields of :func:`find_exits`), ``history_summary`` (per quantity: the time
        judged, the time outside, the first exit).

    Raises
    ------
    TableError
        A flight file that is not valid (:func:`reentry_mc.flights.read_flight`).
    ResultsFileError
        A run that is not a results file, or one with no ok sample.

    Warns
    -----
    FlightWarning
        A flight deployed outside the run's deployment altitudes, a flight of another
        vehicle (its ``vehicle`` name, or its ``mass_kg`` outside the run's masses), an
        ignored flight column, a run without histories.
    """
    lo_pct, hi_pct = (float(x) for x in band)
    if not 0.0 <= lo_pct < hi_pct <= 100.0:
        raise invalid("band", band, "two percentiles 0 <= lo < hi <= 100")
    df, meta, path = _run_frame(run)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FlightWarning)
        fl = read_flight(flight, deploy_time_s=deploy_time_s)
    messages = list(fl.warnings)
    for w in caught:  # re-issued for the caller
        if not issubclass(w.category, FlightWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    def warn(text: str) -> None:
        messages.append(text)

    run_name = path or "the run frame"
    ok_mask = df["status"].eq("ok").fillna(False).to_numpy(dtype=bool)
    ok = df[ok_mask]
    n, n_ok = len(df), int(ok_mask.sum())
    n_failed = n - n_ok
    if n_ok == 0:
        raise ResultsFileError(
            f"invalid results {run_name!r}: no sample deployed (status ok): nothing to compare with",
            path=path or "",
            reason="no_ok",
        )
    vehicle_cfg = meta["vehicle"]
    entry = vehicle_cfg.get("entry", {}) or {}
    entry_time = float(entry.get("time_s", 0.0) or 0.0)
    values = _deployment_values(ok)
    values["t_since_entry_s"] = values["t_since_entry_s"] - entry_time

    # ------------------------------------------------------------ the flight at deployment
    at = fl.at_deployment()
    flight_values: dict[str, float] = {k: at[k] for k in FRAME_FREE}
    notes: dict[str, str] = {}
    if fl.has_altitude:
        flight_values["altitude_m"] = at[ALTITUDE_COLUMN]
        notes["altitude_m"] = f"pressure altitude, from {fl.altitude_source}"
    if fl.has_altitude or "entry_time_s" in fl.metadata:
        t_entry, how = _entry_time(fl, float(entry.get("altitude_m", math.nan)))
        flight_values["t_since_entry_s"] = math.nan if t_entry is None else fl.deploy_time_s - t_entry
        notes["t_since_entry_s"] = how if t_entry is None else f"the entry interface from {how}"
    if fl.has_altitude:
        flight_values["mach"], notes["mach"] = _descent_mach(fl)
    rows = []
    with_failed: dict[str, tuple[float, float]] = {}
    for q, x in flight_values.items():
        v = values[q]
        v = v[np.isfinite(v)]
        blo, p50, bhi = (float(y) for y in np.percentile(v, [lo_pct, 50.0, hi_pct])) if v.size else (math.nan,) * 3
        pct = percentile_of(v, x)
        inside = None if not math.isfinite(x) else bool(blo <= x <= bhi)
        if q == "altitude_m" and math.isfinite(x):  # a trigger at an altitude leaves (next to) no spread
            inside = bool(blo - ALTITUDE_TOLERANCE_M <= x <= bhi + ALTITUDE_TOLERANCE_M)
            notes[q] += f"; judged in the band +-{ALTITUDE_TOLERANCE_M:g} m"
            if bhi - blo < ALTITUDE_TOLERANCE_M:
                pct = math.nan
                notes[q] += f" (the run's deployment altitudes span {bhi - blo:.3g} m: no percentile)"
        rows.append(
            {
                "quantity": q,
                "unit": _ROWS[q][0],
                "flight": x,
                "percentile": pct,
                "inside": inside,
                "band_lo": blo,
                "run_p50": p50,
                "band_hi": bhi,
                "n": int(v.size),
                "note": notes.get(q, _ROWS[q][1]),
            }
        )
        if n_failed and math.isfinite(x):
            below = np.count_nonzero(v < x) + 0.5 * np.count_nonzero(v == x)
            with_failed[q] = (100.0 * below / n, 100.0 * (below + n_failed) / n)
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    table["inside"] = table["inside"].astype("boolean")

    # ------------------------------------------------------------ is it this run's flight?
    if fl.has_altitude:
        h_d = flight_values["altitude_m"]
        a_lo, a_hi = float(np.nanmin(values["altitude_m"])), float(np.nanmax(values["altitude_m"]))
        if not a_lo - ALTITUDE_TOLERANCE_M <= h_d <= a_hi + ALTITUDE_TOLERANCE_M:
            warn(
                f"{fl.source}: the flight deployed at {h_d:.0f} m, outside the run's deployment altitudes "
                f"{a_lo:.0f}-{a_hi:.0f} m (+-{ALTITUDE_TOLERANCE_M:g} m): it deployed {'above' if h_d > a_hi else 'below'} "
                "where the run did; its rates at deployment are not the run's deployment condition"
            )
    name = str(vehicle_cfg.get("name", ""))
    fv = fl.metadata.get("vehicle")
    if other_vehicle(fv, name):
        warn(f"{fl.source}: a flight of vehicle {fv!r}, the run is of vehicle {name!r}")
    if "mass_kg" in fl.metadata:
        m_lo, m_hi = sampled_masses_kg(vehicle_cfg, df["mass_scale"].to_numpy())
        m = float(fl.metadata["mass_kg"])
        if mass_outside(m, m_lo, m_hi):
            warn(
                f"{fl.source}: the flight's mass_kg {m:g} kg is outside the run's masses {m_lo:.1f}-{m_hi:.1f} kg "
                f"(vehicle {name!r}, +-{100 * MASS_TOLERANCE:g} %): another vehicle, or another configuration of it"
            )

    # ------------------------------------------------------------ along the flight
    hist, hist_source = _histories(run, histories, path)
    rates = fl.rates()
    rates = rates[rates["t_to_deploy_s"] <= 0].reset_index(drop=True)
    bands = None
    hist_info: dict[str, Any] = {"available": False, "samples": 0, "excluded": 0, "source": hist_source}
    if hist is not None and len(hist):
        td = ok.set_index("sample")["t_deploy_s"]
        try:
            bands = history_bands(hist, deploy_times=td, lo=lo_pct, hi=hi_pct, quantities=FRAME_FREE_MAGNITUDES)
        except ValueError:
            bands = None
        else:
            hist_info.update(available=True, samples=int(bands.attrs["samples"]), excluded=int(bands.attrs["excluded"]))
    cmd = f"reentry-mc run ... --histories K -o {os.path.basename(path) if path else 'RESULTS'}"
    hist_info["hint"] = (
        None
        if bands is not None
        else (
            f"the run kept no histories ({'no ' + os.path.basename(hist_source) + '/' if hist_source else 'none given'}); "
            f"rerun it with the same seed keeping K of them ({cmd}) to compare the flight's history with the dispersed "
            "envelope"
        )
    )
    exits = []
    summary = []
    if bands is not None:
        tt = rates["t_to_deploy_s"].to_numpy()
        alt = rates[ALTITUDE_COLUMN].to_numpy() if ALTITUDE_COLUMN in rates else None
        for q in FRAME_FREE_MAGNITUDES:
            band_lo, band_hi = _band_at(bands, f"{q}_lo", tt), _band_at(bands, f"{q}_hi", tt)
            rates[f"{q}_lo"], rates[f"{q}_hi"] = band_lo, band_hi
            rates[f"{q}_median"] = _band_at(bands, f"{q}_median", tt)
            ex = find_exits(
                tt, rates[q].to_numpy(), band_lo, band_hi, time_s=rates["time_s"].to_numpy(), altitude_m=alt
            )
            exits += [{"quantity": q, **e} for e in ex]
            judged = np.isfinite(band_lo) & np.isfinite(band_hi)
            dt = np.diff(tt, append=tt[-1]) if tt.size else tt
            outside = judged & ((rates[q].to_numpy() < band_lo) | (rates[q].to_numpy() > band_hi))
            summary.append(
                {
                    "quantity": q,
                    "judged_from_s": float(tt[judged][0]) if judged.any() else math.nan,
                    "judged_s": float(dt[judged].sum()),
                    "outside_s": float(dt[outside].sum()),
                    "exits": len(ex),
                    "first_exit_to_deploy_s": ex[0]["start_to_deploy_s"] if ex else math.nan,
                }
            )
    exit_cols = ["quantity", "side", "start_to_deploy_s", "end_to_deploy_s", "duration_s", "rows", "peak_excess"]
    exits_df = pd.DataFrame(exits, columns=exit_cols + [k for k in (exits[0] if exits else {}) if k not in exit_cols])

    for text in messages:
        warnings.warn(text, FlightWarning, stacklevel=2)
    table.attrs.update(
        flight=fl.source,
        run=run_name,
        deploy_time_s=fl.deploy_time_s,
        deploy_source=fl.deploy_source,
        band=(lo_pct, hi_pct),
        n=n,
        n_ok=n_ok,
        n_failed=n_failed,
        failed=(
            f"the {n_failed} failed sample(s) (no deployment state) are left out of the percentiles and the band; "
            "percentile_with_failed gives the range had they all deployed below or above the flight"
            if n_failed
            else "no failed sample"
        ),
        percentile_with_failed=with_failed,
        model=str(meta.get("model") or "7state"),
        vehicle=name,
        seed=meta.get("seed"),
        entry_time_s=entry_time,
        warnings=messages,
        histories=hist_info,
        bands=bands,
        flight_rates=rates,
        exits=exits_df,
        history_summary=pd.DataFrame(summary),
    )
    return table
