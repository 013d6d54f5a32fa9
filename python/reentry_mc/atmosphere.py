"""U.S. Standard Atmosphere 1976 (-5 to 150 km), computed by the Rust core (docs/model.md section 2),
and its inverse in pressure: the pressure altitude (:func:`pressure_altitude`)."""

from __future__ import annotations

from typing import Union

import numpy as np

from . import _core

__all__ = ["atmosphere", "pressure_altitude", "ATMOSPHERE_KEYS", "MIN_ALTITUDE_M", "MAX_ALTITUDE_M"]

ATMOSPHERE_KEYS = ("temperature_k", "pressure_pa", "density_kg_m3", "speed_of_sound_m_s", "dynamic_viscosity_pa_s")

Number = Union[float, int, np.floating, np.integer]

#: The altitude range of the model, m (the core's ``limits::MIN_ALTITUDE_M``, ``MAX_ALTITUDE_M``).
MIN_ALTITUDE_M, MAX_ALTITUDE_M = (float(_core.limits()["altitude_m"][k]) for k in ("low", "high"))
#: Spacing of the ln p table that starts the inversion, m (Newton steps then refine it).
_PRESSURE_TABLE_STEP_M = 500.0
#: Newton steps of the inversion: from the table's linear interpolation of ln p (error
#: below ~1 m) each step squares the relative error; three reach round-off.
_PRESSURE_NEWTON_STEPS = 3
_TABLE: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None


def atmosphere(h_m):
    """USSA-1976 properties at geometric altitude(s) ``h_m``.

    Parameters
    ----------
    h_m : float or array_like
        Geometric altitude, m, in [-5000, 150000].

    Returns
    -------
    dict
        ``temperature_k`` (kinetic), ``pressure_pa``, ``density_kg_m3``,
        ``speed_of_sound_m_s``, ``dynamic_viscosity_pa_s``: floats for a scalar input,
        arrays of the input's shape otherwise.

    Raises
    ------
    ValueError
        For NaN or an altitude outside the model, naming ``altitude_m``.

    Examples
    --------
    >>> from reentry_mc import atmosphere
    >>> round(atmosphere(0.0)["pressure_pa"])
    101325
    >>> atmosphere([0.0, 11019.0])["temperature_k"].shape
    (2,)
    """
    scalar = np.ndim(h_m) == 0
    try:
        h = np.asarray(h_m, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"invalid altitude_m: {h_m!r} (allowed: finite numbers in [-5000, 150000] m)") from None
    flat = np.ascontiguousarray(h.ravel())
    cols = _core.atmosphere_arrays(flat)
    out = {k: c.reshape(h.shape) for k, c in zip(ATMOSPHERE_KEYS, cols)}
    if scalar:
        return {k: float(v) for k, v in out.items()}
    return out


def pressure_altitude(pressure_pa):
    """The pressure altitude of ``pressure_pa``: the geometric altitude at which USSA-1976
    (:func:`atmosphere`) has that pressure, m (what a barometric altimeter or a pressure
    switch reads).

    Parameters
    ----------
    pressure_pa : float or array_like
        Static pressure, Pa, between the model's pressures at 150 km and at -5 km.

    Returns
    -------
    float or ndarray
        Altitude, m, of the input's shape; equal to the altitude whose :func:`atmosphere`
        pressure it is to round-off (a Newton iteration on ln p).

    Raises
    ------
    ValueError
        For NaN or a pressure outside the model, naming ``pressure_pa``.

    Examples
    --------
    >>> from reentry_mc.atmosphere import atmosphere, pressure_altitude
    >>> round(pressure_altitude(atmosphere(4572.0)["pressure_pa"]), 6)
    4572.0
    """
    global _TABLE
    scalar = np.ndim(pressure_pa) == 0
    try:
        p = np.asarray(pressure_pa, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"invalid pressure_pa: {pressure_pa!r} (allowed: finite numbers, Pa)") from None
    if _TABLE is None:
        h = np.arange(MIN_ALTITUDE_M, MAX_ALTITUDE_M + 1.0, _PRESSURE_TABLE_STEP_M)
        p_tab = atmosphere(h)["pressure_pa"]
        _TABLE = (h, np.log(p_tab), p_tab)
    h_tab, lnp_tab, p_tab = _TABLE
    p_lo, p_hi = float(p_tab[-1]), float(p_tab[0])
    bad = ~(np.isfinite(p) & (p >= p_lo) & (p <= p_hi))
    if bad.any():
        v = float(p.ravel()[np.flatnonzero(bad.ravel())[0]])
        raise ValueError(
            f"invalid pressure_pa: {v!r} (allowed: {p_lo:.4g} to {p_hi:.6g} Pa, the USSA-1976 pressures from "
            f"{MAX_ALTITUDE_M:g} m down to {MIN_ALTITUDE_M:g} m)"
        )
    lnp = np.log(p.ravel())
    h = np.interp(-lnp, -lnp_tab, h_tab)  # ln p decreases with altitude
    dh = 1.0
    for _ in range(_PRESSURE_NEWTON_STEPS):
        lo, hi = np.clip(h - dh, MIN_ALTITUDE_M, MAX_ALTITUDE_M), np.clip(h + dh, MIN_ALTITUDE_M, MAX_ALTITUDE_M)
        f = np.log(atmosphere(h)["pressure_pa"]) - lnp
        slope = (np.log(atmosphere(hi)["pressure_pa"]) - np.log(atmosphere(lo)["pressure_pa"])) / (hi - lo)
        h = np.clip(h - f / slope, MIN_ALTITUDE_M, MAX_ALTITUDE_M)
    h = h.reshape(p.shape)
    return float(h) if scalar else h
