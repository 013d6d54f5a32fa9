"""The nominal trajectory and the nominal attitude simulation (paper Figs. 2 and 16)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import _core
from .vehicle import Vehicle, as_vehicle as _vehicle

__all__ = ["trajectory", "run_nominal", "NominalResult", "DEFAULT_DT_S", "DEFAULT_TRAJECTORY_DT_S", "STATE_NAMES"]

#: Default attitude RK4 step, s (convergence study: docs/convergence.md).
DEFAULT_DT_S = 0.05
#: Default trajectory RK4 step, s.
DEFAULT_TRAJECTORY_DT_S = 0.2
#: The seven states, in core order.
STATE_NAMES = ("p", "q", "r", "phi", "theta", "psi", "phib")



def trajectory(vehicle=None, *, mass_scale=1.0, drag_scale=1.0, density_scale=1.0, flight_path_deg=None, dt_s=None, stop_altitude_m=0.0) -> pd.DataFrame:
    """Point-mass re-entry trajectory from the entry interface (paper Fig. 2).

    Drag from the trim (alpha = 90 deg) normal force; gravity varying with altitude;
    spherical non-rotating Earth.

    Returns
    -------
    pandas.DataFrame
        ``t_s, altitude_m, speed_m_s, flight_path_deg, range_m, mach, qbar_pa,
        density_kg_m3, viscosity_pa_s, pressure_pa, re_per_m, drag_coefficient``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> tr = rm.trajectory(rm.Vehicle.paper())
    >>> int(tr.altitude_m.iloc[0])
    91000
    """
    v = _vehicle(vehicle)
    d = _core.trajectory(v._core, float(mass_scale), float(drag_scale), float(density_scale), None if flight_path_deg is None else float(flight_path_deg), None if dt_s is None else float(dt_s), float(stop_altitude_m))
    return pd.DataFrame(d)


@dataclass
class NominalResult:
    """The nominal case: histories, deployment state, trajectory and summary."""

    history: pd.DataFrame
    deployment: dict[str, Any]
    trajectory: pd.DataFrame
    summary: dict[str, Any] = field(default_factory=dict)

    def __repr__(self) -> str:
        d = self.deployment
        return (f"NominalResult(status={d['status']!r}, t_deploy_s={d['t_deploy_s']:.2f}, "
                f"r_deploy_dps={d['r_deploy_dps']:.2f}, p_deploy_dps={d['p_deploy_dps']:.2f})")


def _history_frame(t: np.ndarray, y: np.ndarray, tr: pd.DataFrame) -> pd.DataFrame:
    deg = np.degrees
    h = pd.DataFrame({"t_s": t})
    for col, unit in [("altitude_m", None), ("mach", None), ("qbar_pa", None), ("speed_m_s", None)]:
        h[col] = np.interp(t, tr.t_s.to_numpy(), tr[col].to_numpy())
    h["p_dps"], h["q_dps"], h["r_dps"] = deg(y[:, 0]), deg(y[:, 1]), deg(y[:, 2])
    h["phi_deg"], h["theta_deg"], h["psi_deg"], h["phib_deg"] = deg(y[:, 3]), deg(y[:, 4]), deg(y[:, 5]), deg(y[:, 6])
    h["alpha_deg"] = 90.0 + h["theta_deg"]
    return h


def run_nominal(vehicle=None, dt=None, *, side=1, history_every=1, trajectory_dt=None, **overrides) -> NominalResult:
    """Simulate the vehicle's nominal case from the entry interface to parachute deployment.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default: the paper vehicle (its ``[initial]`` section is the paper's case).
    dt : float, optional
        RK4 step, s (default 0.05 s, from the convergence study).
    side : {+1, -1, 0}
        Separation side of the worst-case flat spin (0: symmetric flow).
    history_every : int
        Keep every k-th step in the history.
    overrides
        Any sample column of :func:`reentry_mc.sample_columns` (SI/radians), e.g.
        ``p0_rad_s=0.0`` or ``dy_m=0.01``.

    Returns
    -------
    NominalResult
        ``history`` (``t_s, altitude_m, mach, qbar_pa, speed_m_s, p_dps, q_dps, r_dps,
        phi_deg, theta_deg, psi_deg, phib_deg, alpha_deg``), ``deployment`` (state at the
        pressure switch), ``trajectory`` and ``summary``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> res = rm.run_nominal()
    >>> res.deployment["status"]
    'ok'
    """
    from .montecarlo import _outcome_frame

    v = _vehicle(vehicle)
    cols = dict(_core.nominal_sample(v._core))
    cols["side"] = float(side)
    for k, val in overrides.items():
        if k not in cols:
            raise ValueError(f"invalid override {k!r}: allowed {sorted(cols)}")
        cols[k] = float(val)
    if int(history_every) < 1:
        raise ValueError(f"invalid history_every: {history_every} (allowed: an integer >= 1)")
    arrays = {k: np.array([val], dtype=np.float64) for k, val in cols.items()}
    res, hist = _core.run_batch_py(v._core, arrays, np.array([True]), dt, trajectory_dt, int(history_every), 1)
    out = _outcome_frame(res)
    row = out.iloc[0].to_dict()
    tr = trajectory(v, mass_scale=cols["mass_scale"], drag_scale=cols["drag_scale"], density_scale=cols["density_scale"],
                    flight_path_deg=math.degrees(cols["flight_path_rad"]), dt_s=trajectory_dt)
    if hist:
        _, t, y = hist[0]
        history = _history_frame(np.asarray(t), np.asarray(y), tr)
    else:
        history = _history_frame(np.zeros(0), np.zeros((0, 7)), tr)
    summary = {
        "t_spin_stop_s": row["t_spin_stop_s"],
        "t_maxq_s": row["t_maxq_s"],
        "qbar_max_pa": row["qbar_max_pa"],
        "t_subsonic_s": row["t_subsonic_s"],
        "p_peak_maxq_dps": row["p_peak_maxq_dps"],
        "r_peak_dps": row["r_peak_dps"],
        "alpha_dev_peak_deg": row["alpha_dev_peak_deg"],
        "dt_s": DEFAULT_DT_S if dt is None else float(dt),
    }
    deployment = {k: row[k] for k in out.columns if "_deploy" in k}
    deployment["status"] = row["status"]
    return NominalResult(history=history, deployment=deployment, trajectory=tr, summary=summary)
