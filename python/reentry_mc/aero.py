"""Aerodynamic coefficients of a vehicle (docs/model.md sections 3-6, Eq. 1-5), from the Rust core.

Angles in degrees and rates in deg/s at this edge; the core works in radians.
Reference area A = pi d^2/4 and length d (the cylinder diameter); C_m positive nose-up.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .errors import invalid
from .vehicle import as_vehicle as _vehicle

__all__ = [
    "static",
    "pitch_damping",
    "yaw_moment",
    "roll_moment",
    "crossflow_drag",
    "coefficient_tables",
    "DEFAULT_ALPHA_DEG",
    "DEFAULT_MACH",
]

#: Angles of attack of the Figs. 3-8 tables, deg.
DEFAULT_ALPHA_DEG = np.arange(0.0, 180.0 + 1e-9, 5.0)
#: Mach numbers of the Figs. 3-8 tables.
DEFAULT_MACH = np.array([0.1, 0.5, 0.8, 1.2, 2.0, 3.0, 5.0, 10.0])


def _f64(name: str, x, lo: float = -np.inf, hi: float = np.inf) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise invalid(name, repr(x), f"numbers in [{lo}, {hi}]") from None
    if not np.all(np.isfinite(a)) or np.any(a < lo) or np.any(a > hi):
        bad = a[~(np.isfinite(a) & (a >= lo) & (a <= hi))].ravel()[0]
        raise invalid(name, bad, f"finite numbers in [{lo}, {hi}]")
    return a


def _grid(alpha_deg, mach):
    a = _f64("alpha_deg", alpha_deg, 0.0, 180.0).ravel()
    m = _f64("mach", mach, 0.0, 50.0).ravel()
    aa, mm = np.meshgrid(a, m, indexing="ij")
    return aa.ravel(), mm.ravel()


def static(
    vehicle=None, alpha_deg=DEFAULT_ALPHA_DEG, mach=DEFAULT_MACH, reynolds_per_m=None, x_ref_m=None
) -> pd.DataFrame:
    """Static coefficients C_A, C_N, C_m and x_cp (Figs. 3-6) on the grid alpha x Mach.

    Slender-body potential + viscous crossflow (Jorgensen's 0-180 deg form).

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default: the paper vehicle.
    alpha_deg, mach : float or array_like
        Angles of attack (0-180 deg) and Mach numbers; every pair is evaluated.
    reynolds_per_m : float, optional
        Unit Reynolds number rho V / mu (1/m) for the drag crisis of the crossflow;
        None: subcritical crossflow (Jorgensen's Fig. 1 curve), as the paper's figures.
    x_ref_m : float, optional
        Moment reference, m from the nose; default the vehicle's c.g.

    Returns
    -------
    pandas.DataFrame
        Columns ``alpha_deg, mach, ca, cn, cm, xcp_m``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> df = rm.aero.static(rm.Vehicle.paper(), [0, 90, 180], 2.0)
    >>> bool(abs(df.cm[1]) < 1e-12)   # trimmed at 90 deg
    True
    """
    v = _vehicle(vehicle)
    a, m = _grid(alpha_deg, mach)
    re = None if reynolds_per_m is None else np.full_like(a, float(_f64("reynolds_per_m", reynolds_per_m, 0.0)))
    x_ref = None if x_ref_m is None else float(_f64("x_ref_m", x_ref_m, 0.0, v.derived["length_m"]))
    out = v.core.static_coefficients(np.radians(a), m, re, x_ref)
    return pd.DataFrame({"alpha_deg": a, "mach": m, **{k: out[k] for k in ("ca", "cn", "cm", "xcp_m")}})


def pitch_damping(
    vehicle=None, alpha_deg=DEFAULT_ALPHA_DEG, mach=DEFAULT_MACH, reynolds_per_m=None, x_cg_m=None
) -> pd.DataFrame:
    """Pitch damping C_mq (Fig. 8) on the grid alpha x Mach, about the c.g.

    Eq. (2) strip quadrature at 90 deg with the local 2-D crossflow drag, merged
    with slender-body theory (subsonic) and gamma-corrected Newtonian theory
    (supersonic) near 0 and 180 deg. Nondimensional rate q d / (2 V).

    Returns
    -------
    pandas.DataFrame
        Columns ``alpha_deg, mach, cmq``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> bool((rm.aero.pitch_damping(None, 90, 0.3).cmq < 0).all())
    True
    """
    v = _vehicle(vehicle)
    a, m = _grid(alpha_deg, mach)
    re = None if reynolds_per_m is None else np.full_like(a, float(_f64("reynolds_per_m", reynolds_per_m, 0.0)))
    x = None if x_cg_m is None else float(_f64("x_cg_m", x_cg_m, 0.0, v.derived["length_m"]))
    return pd.DataFrame({"alpha_deg": a, "mach": m, "cmq": v.core.pitch_damping(np.radians(a), m, re, x)})


def yaw_moment(
    vehicle=None,
    alpha_deg=90.0,
    mach=0.3,
    reynolds_per_m=2.0e6,
    speed_m_s=150.0,
    r_dps=0.0,
    separation_side=1,
    cs_scale=1.0,
    x_cg_m=None,
):
    """Worst-case flat-spin yawing moment coefficient C_n of Eq. (3).

    All arguments broadcast against each other (numpy rules).

    Parameters
    ----------
    alpha_deg : angle of attack, deg. mach : freestream Mach number.
    reynolds_per_m : rho V / mu, 1/m (the local Re_L = this * d_L * sin(alpha)).
    speed_m_s : airspeed, m/s. r_dps : yaw rate, deg/s.
    separation_side : +1, -1 or 0 (symmetric flow). cs_scale : scale on C_s.

    Returns
    -------
    float or numpy.ndarray
        C_n (positive drives a positive yaw rate).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> rm.aero.yaw_moment(separation_side=0)
    0.0
    """
    v = _vehicle(vehicle)
    args = np.broadcast_arrays(
        _f64("alpha_deg", alpha_deg, 0.0, 180.0),
        _f64("mach", mach, 0.0, 50.0),
        _f64("reynolds_per_m", reynolds_per_m, 0.0),
        _f64("speed_m_s", speed_m_s, 1e-6),
        _f64("r_dps", r_dps),
        _f64("separation_side", separation_side, -1.0, 1.0),
        _f64("cs_scale", cs_scale, 0.0),
    )
    if np.any(~np.isin(args[5], (-1.0, 0.0, 1.0))):
        raise invalid("separation_side", args[5][~np.isin(args[5], (-1.0, 0.0, 1.0))].ravel()[0], "+1, -1 or 0")
    shape = args[0].shape
    flat = [np.ascontiguousarray(x.ravel(), dtype=np.float64) for x in args]
    flat[0] = np.radians(flat[0])
    flat[4] = np.radians(flat[4])
    x = None if x_cg_m is None else float(_f64("x_cg_m", x_cg_m, 0.0, v.derived["length_m"]))
    alpha_rad, mach_, re_per_m, speed, r_rad_s, side, cs = flat
    out = v.core.yaw_moment(alpha_rad, mach_, re_per_m, speed, r_rad_s, side, cs, x).reshape(shape)
    return float(out) if out.ndim == 0 else out


def roll_moment(vehicle=None, alpha_deg=90.0, phib_deg=0.0, mach=2.0, reynolds_per_m=None, cg_dy_m=None, cg_dz_m=None):
    """Rolling moment coefficient C_l of Eq. (4)-(5): c.g. offset, fairing and roll device.

    Parameters broadcast; ``cg_dy_m``, ``cg_dz_m`` (m) default to the vehicle's c.g.
    offsets (``[cg] dy_m, dz_m`` of its file).

    Examples
    --------
    >>> import reentry_mc as rm
    >>> c = rm.aero.roll_moment(None, 90.0, [0.0, 360.0])
    >>> bool(abs(c[0] - c[1]) < 1e-15)
    True
    """
    v = _vehicle(vehicle)
    cg = v.config["cg"]
    dy = cg["dy_m"] if cg_dy_m is None else cg_dy_m
    dz = cg["dz_m"] if cg_dz_m is None else cg_dz_m
    arrs = [
        _f64("alpha_deg", alpha_deg, 0.0, 180.0),
        _f64("phib_deg", phib_deg),
        _f64("mach", mach, 0.0, 50.0),
        _f64("cg_dy_m", dy),
        _f64("cg_dz_m", dz),
    ]
    if reynolds_per_m is not None:
        arrs.append(_f64("reynolds_per_m", reynolds_per_m, 0.0))
    b = np.broadcast_arrays(*arrs)
    shape = b[0].shape
    flat = [np.ascontiguousarray(x.ravel(), dtype=np.float64) for x in b]
    re = flat[5] if reynolds_per_m is not None else None
    out = v.core.roll_moment(np.radians(flat[0]), np.radians(flat[1]), flat[2], re, flat[3], flat[4]).reshape(shape)
    return float(out) if out.ndim == 0 else out


def crossflow_drag(vehicle=None, mach_c=0.3, reynolds_c=None):
    """Crossflow drag coefficient C_dc(M_c[, Re_c]) of a circular cylinder (table data + drag crisis)."""
    v = _vehicle(vehicle)
    m = _f64("mach_c", mach_c, 0.0, 50.0)
    if reynolds_c is None:
        out = v.core.crossflow_drag(np.ascontiguousarray(m.ravel()), None).reshape(m.shape)
    else:
        m, r = np.broadcast_arrays(m, _f64("reynolds_c", reynolds_c, 0.0))
        out = v.core.crossflow_drag(
            np.ascontiguousarray(m.ravel()), np.ascontiguousarray(r.ravel(), dtype=np.float64)
        ).reshape(m.shape)
    return float(out) if out.ndim == 0 else out


def coefficient_tables(vehicle=None, alpha_deg=DEFAULT_ALPHA_DEG, mach=DEFAULT_MACH) -> dict[str, pd.DataFrame]:
    """The tables of the paper's Figs. 3-6 and 8: wide DataFrames indexed by alpha_deg,
    one column per Mach number (``C_A``, ``C_N``, ``C_m``, ``x_cp_m``, ``C_mq``)."""
    v = _vehicle(vehicle)
    s = static(v, alpha_deg, mach)
    d = pitch_damping(v, alpha_deg, mach)
    out = {}
    for name, frame, col in [
        ("C_A", s, "ca"),
        ("C_N", s, "cn"),
        ("C_m", s, "cm"),
        ("x_cp_m", s, "xcp_m"),
        ("C_mq", d, "cmq"),
    ]:
        t = frame.pivot(index="alpha_deg", columns="mach", values=col)
        t.columns = [f"M={m:g}" for m in t.columns]
        out[name] = t
    return out
