"""The nominal trajectory and the nominal attitude simulation (paper Figs. 2 and 16): a driver
(the model: docs/model.md sections 2 and 7).

:func:`trajectory` is the point-mass re-entry of the core; :func:`run_nominal` runs the
vehicle's nominal case through :mod:`~reentry_mc.engine` (the same call as a Monte Carlo
sample) and adds the trajectory quantities to its history. :func:`nominal_outcome` is
the compact form that a results file's metadata stores, so that a report shows the
nominal case without running the engine again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import _core
from .engine import (
    DEFAULT_DT_S,
    DEFAULT_MODEL,
    DEFAULT_TRAJECTORY_DT_S,
    STATE_NAMES,
    check_model,
    check_scheme,
    check_steps,
    outcome_columns,
    run_core_batch,
)
from .errors import invalid
from .vehicle import as_vehicle as _vehicle

__all__ = [
    "trajectory",
    "run_nominal",
    "nominal_outcome",
    "NominalResult",
    "DEFAULT_DT_S",
    "DEFAULT_TRAJECTORY_DT_S",
    "STATE_NAMES",
    "NOMINAL_HISTORY_EVERY",
]

#: Decimation of the nominal history stored in a results file's metadata (every 5th
#: step: 0.5 s at the default step, 1 s in the entry phase, ~230 rows).
NOMINAL_HISTORY_EVERY = 5
#: Columns of a nominal history.
HISTORY_COLUMNS = (
    "t_s",
    "altitude_m",
    "mach",
    "qbar_pa",
    "speed_m_s",
    "p_dps",
    "q_dps",
    "r_dps",
    "phi_deg",
    "theta_deg",
    "psi_deg",
    "phib_deg",
    "alpha_deg",
)


def trajectory(
    vehicle=None,
    *,
    mass_scale=1.0,
    drag_scale=1.0,
    density_scale=1.0,
    flight_path_deg=None,
    dt_s=None,
    stop_altitude_m=0.0,
    scheme=None,
) -> pd.DataFrame:
    """Point-mass re-entry trajectory from the entry interface (paper Fig. 2).

    Drag from the trim (alpha = 90 deg) normal force; gravity varying with altitude;
    spherical non-rotating Earth. ``scheme`` (default ``"scheduled"``) picks the
    atmosphere's evaluation: its tabulation below 86 km (within 3e-10 of the closed
    form), or the closed form with ``"legacy"``.

    Returns
    -------
    pandas.DataFrame
        ``t_s, altitude_m, speed_m_s, flight_path_deg, range_m, mach, qbar_pa,
        density_kg_m3, viscosity_pa_s, pressure_pa, reynolds_per_m, drag_coefficient``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> tr = rm.trajectory(rm.Vehicle.paper())
    >>> int(tr.altitude_m.iloc[0])
    91000
    """
    v = _vehicle(vehicle)
    d = _core.trajectory(
        v.core,
        float(mass_scale),
        float(drag_scale),
        float(density_scale),
        None if flight_path_deg is None else float(flight_path_deg),
        None if dt_s is None else float(dt_s),
        float(stop_altitude_m),
        check_scheme(scheme),
    )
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
        return (
            f"NominalResult(status={d['status']!r}, t_deploy_s={d['t_deploy_s']:.2f}, "
            f"r_deploy_dps={d['r_deploy_dps']:.2f}, p_deploy_dps={d['p_deploy_dps']:.2f})"
        )


def _history_columns(t: np.ndarray, y: np.ndarray, tr: pd.DataFrame) -> dict[str, np.ndarray]:
    """The nominal history's :data:`HISTORY_COLUMNS`: the states at times ``t`` (rad) in
    degrees, with the trajectory's flight condition interpolated to them."""
    deg = np.degrees
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64).reshape(-1, 7)
    h = {"t_s": t}
    for col in ("altitude_m", "mach", "qbar_pa", "speed_m_s"):
        h[col] = np.interp(t, tr.t_s.to_numpy(), tr[col].to_numpy())
    h["p_dps"], h["q_dps"], h["r_dps"] = deg(y[:, 0]), deg(y[:, 1]), deg(y[:, 2])
    h["phi_deg"], h["theta_deg"], h["psi_deg"], h["phib_deg"] = deg(y[:, 3]), deg(y[:, 4]), deg(y[:, 5]), deg(y[:, 6])
    h["alpha_deg"] = 90.0 + h["theta_deg"]
    return {c: h[c] for c in HISTORY_COLUMNS}


_SUMMARY = (
    "t_spin_stop_s",
    "t_maxq_s",
    "qbar_max_pa",
    "t_subsonic_s",
    "p_peak_maxq_dps",
    "r_peak_dps",
    "alpha_dev_peak_deg",
)


def run_nominal(
    vehicle=None,
    dt_s=None,
    *,
    separation_side=1,
    history_every=1,
    trajectory_dt_s=None,
    scheme=None,
    model: str = DEFAULT_MODEL,
    wind=None,
    **overrides,
) -> NominalResult:
    """Simulate the vehicle's nominal case from the entry interface to parachute deployment.

    Parameters
    ----------
    vehicle : Vehicle, optional
        Default: the paper vehicle (its ``[initial]`` section is the paper's case).
    dt_s : float, optional
        Attitude RK4 step, s. Default: the vehicle's own (its ``[integration]`` section, 0.08 s
        for the paper vehicle, from the convergence study) under the scheduled scheme, else
        0.05 s; with the default scheme twice it in the near-vacuum entry and in the slow
        descent while |r| is below the vehicle's ``descent_long_step_below_r_dps`` (100 deg/s
        for the paper vehicle; docs/convergence.md).
    separation_side : {+1, -1, 0}
        Separation side of the worst-case flat spin (0: symmetric flow).
    history_every : int
        Keep every k-th step in the history.
    trajectory_dt_s : float, optional
        Trajectory RK4 step, s (default: the vehicle's own, else 0.2 s).
    scheme : str, optional
        Numerical scheme, ``"scheduled"`` (default) or ``"legacy"`` (reentry-mc 0.1.0's).
    model : {"7state", "6dof"}
        The paper's 7-state model (default) or the coupled 6-DOF model (docs/six_dof.md).
        With "6dof", ``deployment`` holds the 6-DOF state in the same terms (p the spin,
        q and r the rates in the plane of the total angle of attack, alpha the total angle
        of attack; psi NaN, phi the angle between the paper's frame and the plane of alpha),
        and the history's altitude, Mach, qbar and speed columns are those of the
        point-mass trajectory (the 6-DOF flight differs from it by the coupling).
    wind : WindProfile, path or "calm", optional
        Wind profile of the 6-DOF model (:mod:`reentry_mc.wind`); the 7-state model refuses
        any other than calm.
    overrides
        Any sample column of :func:`reentry_mc.sample_columns` (SI/radians), e.g.
        ``p0_rad_s=0.0`` or ``cg_dy_m=0.01``.

    Returns
    -------
    NominalResult
        ``history`` (``t_s, altitude_m, mach, qbar_pa, speed_m_s, p_dps, q_dps, r_dps,
        phi_deg, theta_deg, psi_deg, phib_deg, alpha_deg``), ``deployment`` (state at the
        pressure switch, with ``status`` and ``status_detail``), ``trajectory`` and ``summary``.

    Examples
    --------
    >>> import reentry_mc as rm
    >>> res = rm.run_nominal()
    >>> res.deployment["status"]
    'ok'
    """
    v, dt, tdt, scheme, model, row, history, tr = _nominal_parts(
        vehicle, dt_s, separation_side, history_every, trajectory_dt_s, scheme, model, wind, overrides
    )
    return NominalResult(
        history=pd.DataFrame(history),
        deployment=_deployment(v, row),
        trajectory=tr,
        summary=_summary(row, dt, tdt, scheme, model),
    )


def _nominal_parts(vehicle, dt_s, separation_side, history_every, trajectory_dt_s, scheme, model, wind, overrides):
    """:func:`run_nominal`'s checks and run, without frames around the core's output: the
    vehicle, steps, scheme and model, the outcome row (the first row of
    :func:`reentry_mc.engine.outcome_columns`), the history columns and the trajectory."""
    from .wind import as_wind

    v = _vehicle(vehicle)
    model = check_model(model)
    w = as_wind(wind)
    if model != "6dof" and not w.is_calm:
        raise invalid(
            "wind", w.source, f"calm air with model={model!r} (only the 6-DOF model has wind); use model='6dof'"
        )
    scheme = check_scheme(scheme)
    dt, tdt = check_steps(v, dt_s, trajectory_dt_s, scheme)
    cols = dict(_core.nominal_sample(v.core))
    if separation_side not in (-1, 0, 1):
        raise invalid("separation_side", separation_side, "+1, -1 or 0")
    cols["separation_side"] = float(separation_side)
    for k, val in overrides.items():
        if k not in cols:
            raise invalid("override", repr(k), ", ".join(sorted(cols)))
        cols[k] = float(val)
    if isinstance(history_every, bool) or not isinstance(history_every, (int, np.integer)) or history_every < 1:
        raise invalid("history_every", history_every, "an integer >= 1")
    arrays = {k: np.array([val], dtype=np.float64) for k, val in cols.items()}
    out, hist = run_core_batch(
        v,
        arrays,
        history=np.array([True]),
        dt_s=dt,
        trajectory_dt_s=tdt,
        history_every=int(history_every),
        threads=1,
        scheme=scheme,
        model=model,
        wind=w,
    )
    row = {k: col[0] for k, col in outcome_columns(out).items()}
    tr = trajectory(
        v,
        mass_scale=cols["mass_scale"],
        drag_scale=cols["drag_scale"],
        density_scale=cols["density_scale"],
        flight_path_deg=math.degrees(cols["flight_path_rad"]),
        dt_s=tdt,
        scheme=scheme,
    )
    t, y = (hist[0][1], hist[0][2]) if hist else (np.zeros(0), np.zeros((0, 7)))
    return v, dt, tdt, scheme, model, row, _history_columns(t, y, tr), tr


def _summary(row: dict[str, Any], dt: float, tdt: float, scheme: str, model: str) -> dict[str, Any]:
    summary = {k: row[k] for k in _SUMMARY}
    summary.update(dt_s=dt, trajectory_dt_s=tdt, scheme=scheme, model=model)
    return summary


def _deployment(v, row: dict[str, Any]) -> dict[str, Any]:
    deployment = {k: val for k, val in row.items() if "_deploy" in k or "_line_stretch" in k}
    deployment["trigger"] = v.deployment["trigger"]
    deployment["status"] = row["status"]
    deployment["status_detail"] = row["status_detail"]
    return deployment


def nominal_outcome(
    vehicle=None,
    dt_s=None,
    trajectory_dt_s=None,
    history_every: int = NOMINAL_HISTORY_EVERY,
    model: str = DEFAULT_MODEL,
    wind=None,
    scheme=None,
) -> dict[str, Any]:
    """The nominal case in the compact form a results file's metadata stores:
    ``{"deployment": {...}, "summary": {...}, "history": {column: [values]}}`` (the
    history decimated to every ``history_every``-th step)."""
    # (run_nominal's values without its frames: this runs with every Monte Carlo run)
    v, dt, tdt, scheme, model, row, history, _ = _nominal_parts(
        vehicle, dt_s, 1, history_every, trajectory_dt_s, scheme, model, wind, {}
    )
    return {
        "deployment": {k: (x if isinstance(x, str) else float(x)) for k, x in _deployment(v, row).items()},
        "summary": {
            k: (x if isinstance(x, str) else float(x)) for k, x in _summary(row, dt, tdt, scheme, model).items()
        },
        "history_every": int(history_every),
        "history": {c: history[c].astype(float).tolist() for c in HISTORY_COLUMNS},
    }


def nominal_history_frame(nominal: dict[str, Any]) -> pd.DataFrame:
    """The history DataFrame of a stored :func:`nominal_outcome`."""
    return pd.DataFrame(nominal.get("history", {}))
