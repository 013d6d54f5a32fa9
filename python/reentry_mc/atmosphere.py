"""U.S. Standard Atmosphere 1976 (-5 to 150 km), computed by the Rust core (docs/model.md section 2)."""

from __future__ import annotations

from typing import Union

import numpy as np

from . import _core

__all__ = ["atmosphere", "ATMOSPHERE_KEYS"]

ATMOSPHERE_KEYS = ("temperature_k", "pressure_pa", "density_kg_m3", "speed_of_sound_m_s", "dynamic_viscosity_pa_s")

Number = Union[float, int, np.floating, np.integer]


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
