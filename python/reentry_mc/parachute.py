"""The parachute's side of deployment: handbook estimates of the opening load, the canopy
fill time and the payload's turns during the fill, per sample (a driver step after the
engine, before the results are written).

For a vehicle with a ``[parachute]`` section (``cds_m2``, ``d0_m``, ``cx``, ``x1``,
``fill_constant``; the four factors are also the dispersion parameters
``parachute_cds_m2``, ``parachute_cx``, ``parachute_x1``, ``parachute_fill_constant``),
from the state at line stretch (``*_line_stretch_*``: ``delay_s`` after the deployment
trigger of a ``[deployment]``, the state at the trigger without a delay) of each sample
that reached it:

- peak opening force ``F = (C_D S) q C_x X_1``, N (Knacke, *Parachute Recovery Systems
  Design Manual*, NWC TP 6575, 1991, sec. 5.5: the opening-force coefficient C_x of
  the canopy at infinite mass, reduced by X_1 for a finite payload mass);
- the payload's deceleration ``F / (m g0)``, in standard gravities (m the payload's
  mass, ``mass_kg * mass_scale``; the parachute's own mass and the weight component
  are neglected);
- canopy fill time ``t_f = n D_0 / V``, s (Knacke: the constant-distance fill of a
  canopy of nominal diameter D_0 and fill constant n at the line-stretch speed V);
- the turns about each body axis during the fill, ``|omega| t_f / 360 deg`` (the rate
  held at its deployment value: the line-twist and swivel-sizing figure);
- the mass ratio ``R_m = rho (C_D S)^(3/2) / m``, ``rho = 2 q / V^2``: the abscissa of
  Knacke's X_1 curve, so that the X_1 given can be checked against the regime (X_1 near
  1 at small R_m, the "infinite mass" case).

These are handbook estimates for preliminary design, not a model of the inflation: the
factors come from the user (Knacke Table 5-1 and sec. 5.5 give typical C_x, n and the
X_1 curve by canopy type). docs/parachute.md gives the formulas with their sources.

A sample whose parachute inputs lie outside their allowed ranges (e.g. a normal spread
that reaches a negative C_D S) is flagged ``invalid_input`` with a ``status_detail``
naming the input and its range, like an invalid core input; its parachute columns are
NaN, as are those of every sample that did not deploy.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from . import _core
from .results import PARACHUTE_COLUMNS, PARACHUTE_INPUT_COLUMNS

__all__ = [
    "parachute_outcome",
    "opening_force_n",
    "fill_time_s",
    "turns_during_fill",
    "mass_ratio",
    "STANDARD_GRAVITY_M_S2",
    "DEGREES_PER_TURN",
]

#: Standard gravity g0, m/s^2 (CGPM 1901; the unit of ``deceleration_g``).
STANDARD_GRAVITY_M_S2 = 9.80665
#: Degrees in one turn (the turns during the fill are |rate| t_f / this).
DEGREES_PER_TURN = 360.0
#: Allowed ranges of the parachute's inputs, from the core (``limits.rs``): name -> (low, high, unit).
_RANGES = {
    p["name"]: (float(p["low"]), float(p["high"]), str(p["unit"]))
    for p in _core.parameters()
    if p["name"] in PARACHUTE_INPUT_COLUMNS
}


def opening_force_n(cds_m2, qbar_pa, cx, x1):
    """Peak opening force ``F = (C_D S) q C_x X_1``, N (Knacke sec. 5.5)."""
    return np.asarray(cds_m2) * np.asarray(qbar_pa) * np.asarray(cx) * np.asarray(x1)


def fill_time_s(fill_constant, d0_m, speed_m_s):
    """Canopy fill time ``t_f = n D_0 / V``, s (Knacke)."""
    return np.asarray(fill_constant) * float(d0_m) / np.asarray(speed_m_s)


def turns_during_fill(rate_dps, t_fill_s):
    """Turns about an axis during the fill at a constant rate: ``|rate| t_f / 360 deg``."""
    return np.abs(np.asarray(rate_dps)) * np.asarray(t_fill_s) / DEGREES_PER_TURN


def mass_ratio(cds_m2, qbar_pa, speed_m_s, mass_kg):
    """Knacke's mass ratio ``R_m = rho (C_D S)^(3/2) / m`` with ``rho = 2 q / V^2``.

    (C_D S)^(3/2) is C_D S sqrt(C_D S) and V^2 is V V: exact IEEE operations, the same
    bits on every machine (NumPy's ``power`` calls the C library's ``pow``, or its own
    AVX-512 kernel, whose last bits vary by CPU)."""
    cds, v = np.asarray(cds_m2, dtype=np.float64), np.asarray(speed_m_s, dtype=np.float64)
    rho = 2.0 * np.asarray(qbar_pa) / (v * v)
    return rho * (cds * np.sqrt(cds)) / np.asarray(mass_kg)


def _range_words(low: float, high: float, unit: str) -> str:
    return f"a finite number in [{low:g}, {high:g}]" + ("" if unit == "-" else f" {unit}")


def parachute_outcome(
    vehicle, inputs: Mapping[str, np.ndarray], outcome: pd.DataFrame | Mapping[str, np.ndarray]
) -> pd.DataFrame | Mapping[str, np.ndarray]:
    """``outcome`` with the parachute's columns (:data:`reentry_mc.results.PARACHUTE_COLUMNS`)
    appended (as a frame), for a vehicle with a ``[parachute]``; ``outcome`` itself for any other.

    ``inputs`` are the samples' inputs in parameter units (``parachute_cds_m2``, ...,
    ``mass_scale``), ``outcome`` their engine outcome (:func:`reentry_mc.engine.outcome_frame`,
    or its columns, :func:`reentry_mc.engine.outcome_columns`).
    A sample with a parachute input outside its range becomes ``invalid_input`` (its
    ``status_detail`` names the input); a sample that is not ``ok`` gets NaN columns.
    """
    chute = vehicle.parachute
    if chute is None:
        return outcome
    out = outcome.reset_index(drop=True).copy() if isinstance(outcome, pd.DataFrame) else pd.DataFrame(outcome)
    status = out["status"].to_numpy(dtype=object).copy()
    detail = out["status_detail"].to_numpy(dtype=object).copy()
    vals = {k: np.asarray(inputs[k], dtype=np.float64) for k in PARACHUTE_INPUT_COLUMNS}
    for k in PARACHUTE_INPUT_COLUMNS:  # in sampling order: the first failing input is named
        low, high, unit = _RANGES[k]
        x = vals[k]
        bad = (status == "ok") & ~(np.isfinite(x) & (x >= low) & (x <= high))
        for i in np.flatnonzero(bad):
            status[i] = "invalid_input"
            shown = f"{x[i]:.12g}" + ("" if unit == "-" else f" {unit}")
            detail[i] = f"invalid {k}: {shown} (allowed: {_range_words(low, high, unit)})"
    ok = status == "ok"
    nan = np.where(ok, 1.0, np.nan)  # NaN for every sample that is not ok
    q = out["qbar_line_stretch_pa"].to_numpy(dtype=np.float64)
    v = out["speed_line_stretch_m_s"].to_numpy(dtype=np.float64)
    mass = vehicle.mass_kg * np.asarray(inputs["mass_scale"], dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        force = opening_force_n(vals["parachute_cds_m2"], q, vals["parachute_cx"], vals["parachute_x1"]) * nan
        t_fill = fill_time_s(vals["parachute_fill_constant"], chute["d0_m"], v) * nan
        cols = {
            "opening_force_n": force,
            "deceleration_g": force / (mass * STANDARD_GRAVITY_M_S2),
            "fill_time_s": t_fill,
            "turns_fill_p": turns_during_fill(out["p_line_stretch_dps"].to_numpy(dtype=np.float64), t_fill),
            "turns_fill_q": turns_during_fill(out["q_line_stretch_dps"].to_numpy(dtype=np.float64), t_fill),
            "turns_fill_r": turns_during_fill(out["r_line_stretch_dps"].to_numpy(dtype=np.float64), t_fill),
            "parachute_mass_ratio": mass_ratio(vals["parachute_cds_m2"], q, v, mass) * nan,
        }
    out["status"] = status
    out["status_detail"] = detail
    for k in PARACHUTE_COLUMNS:
        out[k] = np.asarray(cols[k], dtype=np.float64)
    return out
