"""The engine: the one call into the compiled core's batch runner.

Drivers (:mod:`~reentry_mc.simulation`, :mod:`~reentry_mc.montecarlo`,
:mod:`~reentry_mc.distributed`) give it a vehicle and the samples' inputs in the core's
units (SI, radians; :func:`reentry_mc.dispersions.to_core_columns`); it returns the
outcome of every sample, in order, as a DataFrame in the units of a results file
(degrees, deg/s), plus the raw histories that were asked for. The core runs the samples
in parallel (rayon) with the GIL released; a failed sample keeps its row, with a
``status`` and a ``status_detail`` that say why.

The steps' defaults and allowed ranges come from the core (``_core.limits()``), their
one home, and so do the numerical schemes (:data:`SCHEMES`): ``"scheduled"``, the default
(fixed-step RK4 with a longer step in the near-vacuum entry and, where the vehicle says so,
in the slow descent; docs/convergence.md), and
``"legacy"``, the uniform-step scheme of reentry-mc 0.1.0 (one step throughout) with this
version's elementary functions, which reproduces the rows of a 0.1.0 results file from its
steps within the tolerance of ``tests/test_reference_rows.py``. Either gives the same bits
on every x86-64 machine.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from . import _core
from .errors import invalid
from .results import OUTPUT_COLUMNS

__all__ = [
    "run_batch",
    "run_core_batch",
    "run_core_batches",
    "trajectory_fingerprint",
    "time_stages",
    "outcome_frame",
    "outcome_columns",
    "check_step",
    "check_steps",
    "check_scheme",
    "check_model",
    "MODELS",
    "VERIFICATION_MODELS",
    "DEFAULT_MODEL",
    "LIMITS",
    "DEFAULT_DT_S",
    "DEFAULT_TRAJECTORY_DT_S",
    "STATE_NAMES",
    "STATUS_NAMES",
    "SAMPLE_COLUMNS",
    "SCHEMES",
    "DEFAULT_SCHEME",
    "FILE_SCHEME_BEFORE_0_2",
]

#: Named defaults and limits of the core: ``{name: {default, low, high, unit, doc}}``.
LIMITS: dict[str, Mapping[str, Any]] = dict(_core.limits())
#: Default attitude RK4 step, s (convergence study: docs/convergence.md).
DEFAULT_DT_S: float = float(LIMITS["dt_s"]["default"])
#: Default trajectory RK4 step, s.
DEFAULT_TRAJECTORY_DT_S: float = float(LIMITS["trajectory_dt_s"]["default"])
#: The seven attitude states, in core order.
STATE_NAMES = ("p", "q", "r", "phi", "theta", "psi", "phib")
#: Status names by code (``ok`` first).
STATUS_NAMES: tuple[str, ...] = tuple(_core.status_names())
#: The core's per-sample input columns (SI, radians).
SAMPLE_COLUMNS: tuple[str, ...] = tuple(_core.sample_columns())
#: The numerical schemes, the default first.
SCHEMES: tuple[str, ...] = tuple(_core.scheme_names())
#: The default scheme.
DEFAULT_SCHEME: str = SCHEMES[0]
#: The scheme of a results file whose metadata names none (written before schemes existed).
FILE_SCHEME_BEFORE_0_2 = "legacy"


def check_scheme(value: str | None) -> str:
    """The scheme ``value`` (:data:`DEFAULT_SCHEME` for None), one of :data:`SCHEMES`
    (:class:`~reentry_mc.errors.InvalidParameterError` otherwise)."""
    if value is None:
        return DEFAULT_SCHEME
    if not isinstance(value, str) or value not in SCHEMES:
        raise invalid("scheme", repr(value), " or ".join(repr(s) for s in SCHEMES))
    return value


#: The models of record: the paper's 7-state aeroballistic model (the default) and the
#: coupled quaternion 6-DOF model (docs/six_dof.md).
MODELS = ("7state", "6dof")
#: The verification configurations of the 6-DOF model (docs/six_dof.md, step 2): its
#: attitude equations with the velocity direction held fixed on the sample's point-mass
#: flight, moments in the plane of alpha ("6dof-fixed") or in the paper's frame
#: ("6dof-fixed-paper"). For checks, not for results of record.
VERIFICATION_MODELS = ("6dof-fixed", "6dof-fixed-paper")
#: The default model.
DEFAULT_MODEL = "7state"


def check_model(model) -> str:
    """``model`` if it is one of :data:`MODELS` (else an :class:`~reentry_mc.errors.InvalidParameterError`)."""
    if model not in MODELS + VERIFICATION_MODELS:
        raise invalid(
            "model",
            repr(model),
            "'7state' (the paper's 7-state model, the default) or '6dof' (the coupled 6-DOF model)",
        )
    return str(model)


def check_step(name: str, value: float | None, default: float | None = None) -> float:
    """The step ``name`` (``dt_s`` or ``trajectory_dt_s``); for None ``default`` (None: the
    engine's default); checked against the core's allowed range
    (:class:`~reentry_mc.errors.InvalidParameterError`)."""
    lim = LIMITS[name]
    if value is None:
        return float(lim["default"] if default is None else default)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise invalid(name, repr(value), f"a step in [{lim['low']:g}, {lim['high']:g}] {lim['unit']}") from None
    if not (np.isfinite(v) and lim["low"] <= v <= lim["high"]):
        raise invalid(name, value, f"a step in [{lim['low']:g}, {lim['high']:g}] {lim['unit']}")
    return v


def check_steps(vehicle, dt_s: float | None, trajectory_dt_s: float | None, scheme: str) -> tuple[float, float]:
    """The steps ``(dt_s, trajectory_dt_s)`` of a run of ``vehicle`` under ``scheme`` (a
    checked scheme name): each given one checked, each None the vehicle's own (its
    ``[integration]`` section under the scheduled scheme, else the engine's defaults;
    docs/convergence.md, "A vehicle's steps")."""
    dt, tdt = vehicle.core.default_steps(scheme)
    return check_step("dt_s", dt_s, dt), check_step("trajectory_dt_s", trajectory_dt_s, tdt)


def _event_columns(out: Mapping[str, Any], event: str, t: np.ndarray, ok: np.ndarray) -> dict[str, np.ndarray]:
    """The columns of one event of the samples, ``event`` being ``deploy`` or ``line_stretch``
    (the state at line stretch is the deployment's without a [deployment] delay_s): its time
    (NaN for a failed sample), flight condition, rates, total rate, angle of attack and body
    roll angle."""
    d = np.degrees
    p, q, r = (np.asarray(out[f"{c}_{event}_rad_s"]) for c in "pqr")
    return {
        f"t_{event}_s": np.where(ok, t, np.nan),
        **{
            f"{k}_{event}{unit}": out[f"{k}_{event}{unit}"]
            for k, unit in (("altitude", "_m"), ("speed", "_m_s"), ("mach", ""), ("qbar", "_pa"))
        },
        f"p_{event}_dps": d(p),
        f"q_{event}_dps": d(q),
        f"r_{event}_dps": d(r),
        f"omega_{event}_dps": d(np.sqrt(p * p + q * q + r * r)),
        f"alpha_{event}_deg": 90.0 + d(np.asarray(out[f"theta_{event}_rad"])),
        f"phib_{event}_deg": d(out[f"phib_{event}_rad"]),
    }


def outcome_frame(out: Mapping[str, Any]) -> pd.DataFrame:
    """The outcome columns of a results file (:data:`reentry_mc.results.OUTPUT_COLUMNS`, in
    that order) from the core's batch output."""
    return pd.DataFrame(outcome_columns(out))


def outcome_columns(out: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """:func:`outcome_frame`'s columns as arrays, in its order (user units: degrees)."""
    names = np.asarray(STATUS_NAMES, dtype=object)
    d = np.degrees
    code = np.asarray(out["status_code"], dtype=np.int64)
    ok = code == 0
    t_end = np.asarray(out["t_end_s"])
    cols = {
        "status": names[code],
        "status_detail": np.asarray(out["status_detail"], dtype=object),
        **_event_columns(out, "deploy", t_end, ok),
        "phi_deploy_deg": d(out["phi_deploy_rad"]),
        "theta_deploy_deg": d(out["theta_deploy_rad"]),
        "psi_deploy_deg": d(out["psi_deploy_rad"]),
        "t_spin_stop_s": out["t_spin_stop_s"],
        "p_peak_maxq_dps": d(out["p_peak_maxq_rad_s"]),
        "r_peak_dps": d(out["r_peak_rad_s"]),
        "alpha_dev_peak_deg": d(out["alpha_dev_peak_rad"]),
        "t_maxq_s": out["t_maxq_s"],
        "qbar_max_pa": out["qbar_max_pa"],
        "t_subsonic_s": out["t_subsonic_s"],
        "t_end_s": t_end,
        **_event_columns(out, "line_stretch", np.asarray(out["t_line_stretch_s"]), ok),
    }
    return {k: np.asarray(cols[k]) for k in OUTPUT_COLUMNS}


def run_batch(
    vehicle,
    columns: Mapping[str, np.ndarray],
    *,
    history: np.ndarray | None = None,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    history_every: int = 1,
    threads: int | None = None,
    scheme: str | None = None,
    model: str = DEFAULT_MODEL,
    wind=None,
) -> tuple[pd.DataFrame, list]:
    """Run samples through the core.

    Parameters
    ----------
    vehicle : Vehicle
    columns : mapping
        Every name of :data:`SAMPLE_COLUMNS` -> float64 array (one value per sample).
    history : bool array, optional
        Samples whose history to keep (every ``history_every``-th step).
    dt_s, trajectory_dt_s : float, optional
        Attitude and trajectory RK4 steps, s (defaults from the core).
    threads : int, optional
        Worker threads (default: all cores); the results do not depend on it.
    scheme : str, optional
        Numerical scheme (:data:`SCHEMES`; default :data:`DEFAULT_SCHEME`).
    model : {"7state", "6dof"}
        The paper's 7-state model (default) or the coupled 6-DOF model.
    wind : WindProfile, optional
        The 6-DOF model's wind profile (:mod:`reentry_mc.wind`; None: calm). The 7-state
        model has no wind.

    Returns
    -------
    (pandas.DataFrame, list)
        The outcome of every sample in order (:func:`outcome_frame`) and the histories as
        ``(index, t_s, states (k, 7) in rad)`` tuples.
    """
    out, hist = run_core_batch(
        vehicle,
        columns,
        history=history,
        dt_s=dt_s,
        trajectory_dt_s=trajectory_dt_s,
        history_every=history_every,
        threads=threads,
        scheme=scheme,
        model=model,
        wind=wind,
    )
    return outcome_frame(out), hist


def run_core_batch(
    vehicle,
    columns: Mapping[str, np.ndarray],
    *,
    history: np.ndarray | None = None,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    history_every: int = 1,
    threads: int | None = None,
    scheme: str | None = None,
    model: str = DEFAULT_MODEL,
    wind=None,
) -> tuple[Mapping[str, Any], list]:
    """:func:`run_batch` without its frame: the core's output columns (for
    :func:`outcome_frame`) and the histories. A caller that runs the core in a worker thread
    builds the frame in its own thread, so that the worker starts the next batch at once."""
    cols = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in columns.items()}
    from .wind import as_wind

    return _core.run_batch(
        vehicle.core,
        cols,
        history,
        dt_s,
        trajectory_dt_s,
        int(history_every),
        threads,
        check_scheme(scheme),
        check_model(model),
        as_wind(wind).core_arrays(),
    )


def trajectory_fingerprint(vehicle) -> str:
    """A text that vehicles share when they fly the same point-mass trajectory for the same
    sample: their configurations with every field that the attitude motion alone reads
    (the c.g., the inertia, C_lp and C_nr, the side force, the fairing and the roll device,
    the initial attitude and rates, the parachute and the attitude's step) set alike, the
    core's rule (``reentry_core::shared_trajectories``). Grouping many vehicles by it takes
    linear time; :func:`run_core_batches` shares their trajectories."""
    return str(_core.trajectory_fingerprint(vehicle.core))


def run_core_batches(
    items,
    *,
    history_every: int = 1,
    threads: int | None = None,
    scheme: str | None = None,
) -> tuple[list[tuple[Mapping[str, Any], list]], int]:
    """Several :func:`run_core_batch` calls of the 7-state model in one, the trajectories
    shared between vehicles that fly the same one (:func:`trajectory_fingerprint`; a study's
    points on common random numbers give sample i the same trajectory inputs at every
    point, so each is integrated once for all of them). ``items`` lists
    ``(vehicle, columns, history, dt_s, trajectory_dt_s)``. Returns each item's
    ``(out, histories)``, bit for bit what :func:`run_core_batch` gives it alone, and the
    number of trajectories computed for all of them."""
    core_items = [
        (v.core, {k: np.ascontiguousarray(c, dtype=np.float64) for k, c in cols.items()}, h, dt, tdt)
        for v, cols, h, dt, tdt in items
    ]
    outs, trajectories = _core.run_batches(core_items, int(history_every), threads, check_scheme(scheme))
    return list(outs), int(trajectories)


def time_stages(
    vehicle,
    columns: Mapping[str, np.ndarray],
    *,
    dt_s: float | None = None,
    trajectory_dt_s: float | None = None,
    scheme: str | None = None,
) -> dict[str, float]:
    """For benchmarks: run the samples one after the other on the calling thread in the
    core and return the wall time of each stage, s: ``trajectory_s`` (validation and the
    trajectory), ``timeline_s`` (stations and the per-node coefficients), ``integration_s``
    (the attitude RK4 and the outcome), and ``samples`` (the valid ones, which ran)."""
    cols = {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in columns.items()}
    return dict(_core.time_stages(vehicle.core, cols, dt_s, trajectory_dt_s, check_scheme(scheme)))
