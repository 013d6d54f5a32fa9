"""The unknowns calibrated from past flights: posterior weights of a study's epistemic points
(docs/flights.md, "Calibrating the unknowns").

A study (:mod:`reentry_mc.study`) runs every epistemic point (a combination of model-form
alternatives and interval values) on the same aleatory samples. Past flights
(:mod:`reentry_mc.flight_table`: per flight its frame-free rates at deployment and their
measurement uncertainty) say which epistemic points explain what was flown:

- **the likelihood** of flight f under epistemic point e is the density of its observation
  y_f under that point's samples at the flown design point, estimated by a Gaussian
  product kernel density over the point's ok samples x_i (d observed quantities) with the
  flight's measurement noise added to the kernel's variance:

      l_e(y_f) = (1 / n) sum_i prod_j N(y_fj; x_ij, h_ej^2 + s_fj^2)

  (the density of x + measurement error, x drawn from the kernel estimate). n counts every
  sample of the point, a failed one included: a failed sample never deploys, so a point
  whose samples fail more often explains a flown deployment less well (the sum runs over
  the ok samples only);
- **the bandwidth** per point and quantity is Scott's rule with a robust spread
  (:func:`bandwidths`): h_ej = min(sd_ej, IQR_ej / 1.349) n_ok^(-1 / (d + 4)) (Scott,
  *Multivariate Density Estimation*, 1992, eq. 6.42; the IQR guard is Silverman's, *Density
  Estimation*, 1986, eq. 3.30);
- **the flights are independent** draws of the aleatory variation under one unknown
  epistemic state (the same model form and spread parameters for every flight, each flight
  its own dispersed sample), so the log-likelihoods of the flights add;
- **the prior is uniform over the epistemic points**: for alternatives equal weight for
  each combination, for interval axes the study's Sobol' or LHS points are draws from the
  uniform prior on the interval, each of weight 1/E;
- **the posterior** w_e is proportional to the prior times the product of the flights'
  likelihoods; the **effective number of points** is 1 / sum w_e^2 (a warning when it is
  below :data:`MIN_EFFECTIVE_POINTS`: the study is too coarse for the data); the **credible
  set** of level L is the fewest points, by decreasing weight, whose weights sum to at
  least L.

The weights belong to the epistemic points and carry to every design point of the study
(the model form and the spreads do not change with the designer's choices): the verdict
under the posterior (:func:`posterior_verdict`) is, per design point, the posterior weight
of the epistemic points where it passes; :func:`posterior_pbox` the posterior-weighted CDF
with the envelopes over the credible set.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..body_rates import frame_free_rates
from ..errors import ResultsFileError, invalid
from ..flight_table import QUANTITIES, FlightTable, read_flight_table
from ..flights import FlightWarning
from .compare import ALTITUDE_TOLERANCE_M, MASS_TOLERANCE, mass_outside, other_vehicle, percentile_of, sampled_masses_kg

__all__ = [
    "Calibration",
    "calibrate",
    "bandwidths",
    "kde_log_likelihood",
    "credible_set",
    "weighted_quantile",
    "posterior_verdict",
    "posterior_pbox",
    "DEFAULT_LEVEL",
    "MIN_EFFECTIVE_POINTS",
    "HISTOGRAM_BINS",
    "METHOD",
    "BANDWIDTH_RULE",
    "STUDY_COLUMNS",
]

#: The level of the credible set and of each interval parameter's credible interval.
DEFAULT_LEVEL = 0.90
#: Below this effective number of epistemic points the posterior rests on (next to) one or
#: two points of the study: the points are too far apart for what the flights resolve.
MIN_EFFECTIVE_POINTS = 3.0
#: Bins of an interval parameter's posterior histogram (fewer when the study has fewer points).
HISTOGRAM_BINS = 10
#: The IQR of a normal distribution in standard deviations (2 x 0.6745: Silverman 1986, eq. 3.30).
_IQR_PER_SD = 1.349
_POINT = ["design_point", "epistemic_point"]
#: The method, as the posterior file's metadata states it.
METHOD = (
    "likelihood of each flight's frame-free rates at deployment under each epistemic point's samples at the flown "
    "design point: a Gaussian product kernel density over the point's ok samples, the flight's measurement variance "
    "added to each kernel's, normalised by all n samples of the point (a failed sample never deploys); flights "
    "independent draws of the aleatory variation under one epistemic state; prior uniform over the epistemic points "
    "(the interval axes' Sobol'/LHS points are draws from the uniform prior); posterior proportional to prior times "
    "likelihood"
)
#: The bandwidth rule, as the metadata states it.
BANDWIDTH_RULE = (
    "per point and quantity h = min(sd, IQR / 1.349) * n_ok^(-1/(d + 4)), d the number of observed quantities "
    "(Scott 1992 eq. 6.42, with Silverman's 1986 robust spread)"
)
#: The results columns a calibration reads.
STUDY_COLUMNS = (
    "design_point",
    "epistemic_point",
    "sample",
    "status",
    "p_deploy_dps",
    "q_deploy_dps",
    "r_deploy_dps",
    "omega_deploy_dps",
    "altitude_deploy_m",
    "mass_scale",
)


# ====================================================================== the kernel density
def bandwidths(samples: np.ndarray) -> np.ndarray:
    """The kernel bandwidth of each column of ``samples`` (n, d): Scott's factor
    n^(-1/(d + 4)) times the robust spread min(sd, IQR / 1.349) (the sd alone when the IQR
    is 0; 0 for a constant column)."""
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    n, d = x.shape
    if n < 2:
        raise invalid("samples", f"{n} sample(s)", "at least 2 samples for a kernel density")
    sd = x.std(axis=0, ddof=1)
    q75, q25 = np.percentile(x, [75.0, 25.0], axis=0)
    iqr = (q75 - q25) / _IQR_PER_SD
    spread = np.where(iqr > 0, np.minimum(sd, iqr), sd)
    return spread * float(n) ** (-1.0 / (d + 4))


def _logsumexp(a: np.ndarray, axis: int = 0) -> np.ndarray:
    m = np.max(a, axis=axis, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    with np.errstate(divide="ignore"):
        return np.squeeze(m, axis=axis) + np.log(np.sum(np.exp(a - m), axis=axis))


def kde_log_likelihood(
    samples: np.ndarray,
    observations: np.ndarray,
    sigma: np.ndarray,
    *,
    n_total: int | None = None,
    bandwidth: np.ndarray | None = None,
) -> np.ndarray:
    """The log-likelihood of each observation under the kernel density of ``samples``
    (n, d) with measurement noise: log((1/n_total) sum_i prod_j N(y_j; x_ij, h_j^2 + s_j^2)).

    ``observations`` (m, d) or (d,); ``sigma`` the measurement standard deviations, the same
    shape (or one row for all); ``n_total`` the samples of the point including failed ones
    (default: ``len(samples)``); ``bandwidth`` (d,) (default :func:`bandwidths`). Returns (m,)."""
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    y = np.atleast_2d(np.asarray(observations, dtype=np.float64))
    s = np.broadcast_to(np.atleast_2d(np.asarray(sigma, dtype=np.float64)), y.shape)
    n = x.shape[0] if n_total is None else int(n_total)
    if x.shape[0] == 0:
        return np.full(y.shape[0], -math.inf)
    h = bandwidths(x) if bandwidth is None else np.asarray(bandwidth, dtype=np.float64)
    out = np.empty(y.shape[0])
    for k in range(y.shape[0]):
        var = h * h + s[k] * s[k]  # (d,)
        z = (y[k][None, :] - x) ** 2 / var[None, :]  # (n, d)
        logk = -0.5 * z.sum(axis=1) - 0.5 * float(np.sum(np.log(2.0 * math.pi * var)))
        out[k] = float(_logsumexp(logk)) - math.log(n)
    return out


# ====================================================================== weights and summaries
def credible_set(weights: Sequence[float], level: float = DEFAULT_LEVEL) -> np.ndarray:
    """The credible set of ``level``: a boolean mask of the fewest points, taken by
    decreasing weight (ties by index), whose weights sum to at least ``level``."""
    w = np.asarray(weights, dtype=np.float64)
    order = np.lexsort((np.arange(w.size), -w))
    cum = np.cumsum(w[order])
    k = int(np.searchsorted(cum, level * cum[-1] - 1e-12)) + 1
    mask = np.zeros(w.size, dtype=bool)
    mask[order[: min(k, w.size)]] = True
    return mask


def weighted_quantile(values: Sequence[float] | np.ndarray, weights: Sequence[float] | np.ndarray, p: float) -> float:
    """The smallest value whose weighted empirical CDF reaches ``p`` (weights normalised)."""
    v, w = np.asarray(values, dtype=np.float64), np.asarray(weights, dtype=np.float64)
    order = np.argsort(v, kind="stable")
    cum = np.cumsum(w[order]) / w.sum()
    return float(v[order][min(int(np.searchsorted(cum, p - 1e-12)), v.size - 1)])


def _parameter_posteriors(st: Mapping[str, Any], w: np.ndarray, level: float) -> dict[str, Any]:
    points = st["epistemic_points"]
    prior = np.full(len(points), 1.0 / len(points))
    out: dict[str, Any] = {}
    for a in st["epistemic_axes"]:
        name = a["name"]
        labels = [p["labels"][name] for p in points]
        if a["kind"] != "interval":
            out[name] = {
                "kind": a["kind"],
                "probabilities": {
                    str(lab): float(sum(wi for wi, x in zip(w, labels) if x == lab)) for lab in a["labels"]
                },
                "prior": {str(lab): float(sum(pi for pi, x in zip(prior, labels) if x == lab)) for lab in a["labels"]},
            }
            continue
        x = np.asarray(labels, dtype=np.float64)
        lo, hi = float(a["min"]), float(a["max"])
        bins = max(1, min(HISTOGRAM_BINS, len(np.unique(x))))
        edges = np.linspace(lo, hi, bins + 1)
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
        mean = float(np.dot(w, x))
        tail = (1.0 - level) / 2.0
        out[name] = {
            "kind": "interval",
            "key": a["keys"][0],
            "min": lo,
            "max": hi,
            "mean": mean,
            "sd": float(math.sqrt(max(0.0, float(np.dot(w, (x - mean) ** 2))))),
            "median": weighted_quantile(x, w, 0.5),
            "credible_interval": [weighted_quantile(x, w, tail), weighted_quantile(x, w, 1.0 - tail)],
            "prior_mean": float(np.mean(x)),
            "prior_sd": float(np.std(x)),
            "histogram": {
                "edges": edges.tolist(),
                "posterior": np.bincount(which, weights=w, minlength=bins).tolist(),
                "prior": np.bincount(which, weights=prior, minlength=bins).tolist(),
            },
        }
    return out


# ====================================================================== the calibration
@dataclass
class Calibration:
    """The result of :func:`calibrate`.

    ``frame``: one row per epistemic point (``epistemic_point``, one column per epistemic
    axis, ``log_likelihood`` (all flights), ``prior``, ``posterior``, ``in_credible_set``),
    its ``attrs`` the metadata; ``log_likelihoods``: (epistemic points, flights), each
    flight's; ``metadata``: what the posterior file stores (method, bandwidth rule, study,
    design point, flights, quantities, effective number of points, credible set,
    ``parameters``: each epistemic parameter's posterior, warnings)."""

    frame: pd.DataFrame
    log_likelihoods: np.ndarray
    metadata: dict[str, Any]
    path: str | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def posterior(self) -> np.ndarray:
        return self.frame["posterior"].to_numpy(dtype=np.float64)

    @property
    def effective_points(self) -> float:
        return float(self.metadata["effective_points"])

    @property
    def parameters(self) -> dict[str, Any]:
        return self.metadata["parameters"]

    def text(self) -> str:
        """The calibration as ``reentry-mc calibrate`` prints it."""
        return calibration_text(self.frame, self.metadata)


def calibration_text(frame: pd.DataFrame, meta: Mapping[str, Any]) -> str:
    """The summary of a calibration (a :class:`Calibration`'s frame and metadata, or a
    posterior file read by :func:`reentry_mc.posterior.read_posterior`)."""
    st = meta["study"]
    level = float(meta["level"])
    lines = [
        f"calibration of {st['source'] or 'the study frame'} ({st['name']!r}: {st['epistemic_points']} epistemic "
        f"point(s), {st['n']} samples per point) against {meta['flights_source']} ({meta['n_flights']} flight(s): "
        f"{', '.join(f['flight'] for f in meta['flights'])})",
        f"flown design point {meta['design_point']} ({meta['design']}); observed: "
        f"{', '.join(meta['quantities'])} at deployment, with each flight's measurement uncertainty",
        "method: kernel density likelihood per epistemic point (bandwidth "
        + BANDWIDTH_RULE.split("per point and quantity ", 1)[-1]
        + "; the measurement variance added to the kernel's), flights independent, prior uniform over the points",
    ]
    axes = [a["name"] for a in meta["axes"]]
    rows = []
    for r in frame.itertuples(index=False):
        d = r._asdict()
        row = {"point": f"e{int(d['epistemic_point'])}"}
        for a in axes:
            v = d.get(a)
            row[a] = f"{v:.4g}" if isinstance(v, float) else str(v)
        row["log-likelihood"] = f"{d['log_likelihood']:.2f}"
        row["prior"] = f"{d['prior']:.3f}"
        row["posterior"] = f"{d['posterior']:.3f}"
        row[f"in {100 * level:g} % set"] = "yes" if d["in_credible_set"] else ""
        rows.append(row)
    lines.append("posterior over the epistemic points:")
    lines.append(pd.DataFrame(rows).to_string(index=False))
    n_eff = float(meta["effective_points"])
    lines.append(
        f"effective number of points: {n_eff:.3g} of {st['epistemic_points']} (1 / sum w^2); "
        f"{100 * level:g} % credible set: {len(meta['credible_set'])} point(s) "
        f"({', '.join('e' + str(e) for e in meta['credible_set'])})"
    )
    for name, p in meta["parameters"].items():
        if p["kind"] != "interval":
            probs = ", ".join(f"{k} {v:.3f}" for k, v in p["probabilities"].items())
            priors = ", ".join(f"{v:.3g}" for v in p["prior"].values())
            lines.append(f"{name}: posterior probability {probs} (prior {priors})")
        else:
            lo, hi = p["credible_interval"]
            lines.append(
                f"{name} ({p['key']}): posterior mean {p['mean']:.4g}, sd {p['sd']:.3g}, {100 * level:g} % credible "
                f"interval {lo:.4g}-{hi:.4g} (prior: uniform {p['min']:.4g}-{p['max']:.4g}, the study's points: mean "
                f"{p['prior_mean']:.4g}, sd {p['prior_sd']:.3g})"
            )
            h = p["histogram"]
            edges = h["edges"]
            cells = [
                f"{edges[i]:.3g}-{edges[i + 1]:.3g}: {h['posterior'][i]:.2f}"
                for i in range(len(h["posterior"]))
                if h["prior"][i] > 0
            ]
            lines.append(f"  posterior by bin: {'; '.join(cells)}")
    return "\n".join(lines) + "\n"


def _is_study_frame(df) -> bool:
    return isinstance(df, pd.DataFrame) and all(c in df.columns for c in _POINT) and "study" in df.attrs


def _points(df: pd.DataFrame):
    """``((design_point, epistemic_point), rows)`` for every point of a study's frame."""
    plain = df.copy(deep=False)
    plain.attrs = {}
    for key, g in plain.groupby(_POINT, sort=True):
        yield (int(key[0]), int(key[1])), g


def _study_frame(study) -> tuple[pd.DataFrame, str | None]:
    if isinstance(study, (str, os.PathLike)):
        from ..results import is_study, read_metadata, read_results

        path = os.fspath(study)
        if not is_study(read_metadata(path)):
            raise ResultsFileError(
                f"invalid study {path!r}: a results file of one run, not a study (reentry-mc study writes one; a "
                "calibration weighs a study's epistemic points)",
                path=path,
                reason="not_study",
            )
        return read_results(path, columns=list(STUDY_COLUMNS)), path
    if _is_study_frame(study):
        return study, None
    raise invalid(
        "study",
        type(study).__name__,
        "a study dataset folder (reentry-mc study) or its frame (rm.run_study, rm.read_results)",
    )


def _epistemic_values(st: Mapping[str, Any]) -> pd.DataFrame:
    rows = []
    for p in st["epistemic_points"]:
        row: dict[str, Any] = {"epistemic_point": int(p["index"])}
        for a in st["epistemic_axes"]:
            v = p["labels"][a["name"]]
            row[a["name"]] = float(v) if a["kind"] == "interval" else str(v)
        rows.append(row)
    return pd.DataFrame(rows)


def _point_values(g: pd.DataFrame, quantities: Sequence[str]) -> tuple[np.ndarray, int]:
    ok = g[g["status"].eq("ok").fillna(False).to_numpy(dtype=bool)]
    v = frame_free_rates(*(ok[f"{c}_deploy_dps"].to_numpy(dtype=np.float64) for c in "pqr"))
    v["omega_dps"] = ok["omega_deploy_dps"].to_numpy(dtype=np.float64)
    x = np.column_stack([v[q] for q in quantities]) if len(ok) else np.empty((0, len(quantities)))
    return x[np.isfinite(x).all(axis=1)], len(g)


def calibrate(
    study,
    flights,
    *,
    design_point: int | None = None,
    quantities: Sequence[str] | None = None,
    level: float = DEFAULT_LEVEL,
    out=None,
    force: bool = False,
) -> Calibration:
    """Weigh a study's epistemic points by how well each explains past flights (module
    documentation).

    Parameters
    ----------
    study : path or DataFrame
        A study dataset folder (``reentry-mc study``) or its frame (``rm.run_study``,
        ``rm.read_results``); it must have an epistemic axis.
    flights : path, DataFrame or FlightTable
        The past-flights table (:func:`reentry_mc.flight_table.read_flight_table`).
    design_point : int, optional
        The design point that was flown (default: 0; the only one for a study of one).
    quantities : list of str, optional
        The observed quantities to use (default: every one the table gives).
    level : float
        The level of the credible set and of the interval parameters' credible intervals.
    out : path, optional
        Write the posterior file (:func:`reentry_mc.posterior.write_posterior`); never over
        an existing file without ``force``, never over the study or the flights table.

    Returns
    -------
    Calibration

    Raises
    ------
    TableError
        A flights table that is not valid.
    InvalidParameterError
        A study without an epistemic axis, a design point outside the study, a flight that
        deployed outside the design point's deployment altitudes, a quantity the table does
        not give, a level outside (0, 1).
    ResultsFileError
        A study path that is not a study dataset.

    Warns
    -----
    FlightWarning
        A flight of another vehicle (its ``vehicle`` name, or its ``mass_kg`` outside the
        study's sampled masses), a flight outside the central 99 % of every epistemic point,
        an effective number of points below :data:`MIN_EFFECTIVE_POINTS`.
    """
    from ..results import Output, check_outputs

    if not (isinstance(level, (int, float)) and 0.0 < float(level) < 1.0):
        raise invalid("level", level, "a level in (0, 1), e.g. 0.9")
    table: FlightTable = read_flight_table(flights)
    flights_source = table.source
    if out is not None:  # before any work
        check_outputs(
            [Output(os.fspath(out), "out")],
            force=force,
            inputs=[os.fspath(study) if isinstance(study, (str, os.PathLike)) else None]
            + [os.fspath(flights) if isinstance(flights, (str, os.PathLike)) else None],
        )
    df, path = _study_frame(study)
    st = df.attrs["study"]
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    if not st["epistemic_axes"]:
        raise invalid(
            "study",
            f"{path or 'the study frame'} (no epistemic axis)",
            "a study with at least one [epistemic.AXIS] (alternatives or an interval): a calibration weighs the "
            "epistemic points by the flights",
        )
    if design_point is None:
        design_point = 0
    if isinstance(design_point, bool) or not isinstance(design_point, (int, np.integer)) or not 0 <= design_point < D:
        raise invalid("design_point", design_point, f"the flown design point of the study, 0..{D - 1}")
    d = int(design_point)
    if quantities is None:
        use = table.quantities
    else:
        use = tuple(quantities)
        bad = [q for q in use if q not in table.quantities]
        if bad or not use:
            raise invalid(
                "quantities", bad or list(use), f"quantities the flights table gives: {', '.join(table.quantities)}"
            )
        use = tuple(q for q in QUANTITIES if q in use)
    cols = list(table.quantities)
    idx = [cols.index(q) for q in use]
    y = table.observations()[:, idx]
    s = table.sigmas()[:, idx]
    names = table.names
    messages: list[str] = []

    def warn(text: str) -> None:
        messages.append(text)

    rows_d = df[df["design_point"] == d]
    per_e: dict[int, tuple[np.ndarray, int]] = {}
    for (_, e), g in _points(rows_d):
        per_e[e] = _point_values(g, use)
    if len(per_e) != E:
        raise invalid(
            "study", f"design point {d} with {len(per_e)} of {E} epistemic points", "every point of the study"
        )

    # ------------------------------------------------------------ is it this design's flight?
    from ..study import labels_of, point_label

    design_text = point_label(labels_of(st, "design", d))
    ok_d = rows_d[rows_d["status"].eq("ok").fillna(False).to_numpy(dtype=bool)]
    if "altitude_m" in table.data:
        alt = ok_d["altitude_deploy_m"].to_numpy(dtype=np.float64)
        a_lo, a_hi = float(np.nanmin(alt)), float(np.nanmax(alt))
        for i, h in enumerate(table.data["altitude_m"]):
            if h is None or not math.isfinite(float(h)):
                continue
            if not a_lo - ALTITUDE_TOLERANCE_M <= float(h) <= a_hi + ALTITUDE_TOLERANCE_M:
                others = []
                for dd in range(D):
                    g = df[(df["design_point"] == dd) & df["status"].eq("ok").fillna(False)]["altitude_deploy_m"]
                    if len(g) and g.min() - ALTITUDE_TOLERANCE_M <= float(h) <= g.max() + ALTITUDE_TOLERANCE_M:
                        others.append(str(dd))
                hint = f"; design point(s) {', '.join(others)} deploy there (design_point=)" if others else ""
                raise invalid(
                    "flights",
                    f"flight {names[i]!r} deployed at {float(h):.0f} m",
                    f"a deployment within {ALTITUDE_TOLERANCE_M:g} m of the study's deployment altitudes at design "
                    f"point {d}, {a_lo:.0f}-{a_hi:.0f} m{hint}",
                )
    from ..study_run import point_run_metadata

    vehicle_cfg = point_run_metadata(df.attrs, d, 0)["vehicle"]
    vname = str(vehicle_cfg.get("name", ""))
    if "vehicle" in table.data:
        for i, fv in enumerate(table.data["vehicle"]):
            if other_vehicle(fv, vname):
                warn(f"{flights_source}: flight {names[i]!r} is of vehicle {fv!r}, the study's is {vname!r}")
    if "mass_kg" in table.data:
        m_lo, m_hi = sampled_masses_kg(vehicle_cfg, rows_d["mass_scale"].to_numpy())
        for i, m in enumerate(table.data["mass_kg"]):
            if m is None or not math.isfinite(float(m)):
                continue
            if mass_outside(float(m), m_lo, m_hi):
                warn(
                    f"{flights_source}: flight {names[i]!r} has mass_kg {float(m):g} kg, outside the study's masses "
                    f"{m_lo:.1f}-{m_hi:.1f} kg (vehicle {vname!r}, +-{100 * MASS_TOLERANCE:g} %): another vehicle, "
                    "or another configuration of it"
                )
    for i in range(len(names)):
        for j, q in enumerate(use):
            outside = True
            for x, _ in per_e.values():
                if x.shape[0] and 0.5 <= percentile_of(x[:, j], float(y[i, j])) <= 99.5:
                    outside = False
                    break
            if outside:
                warn(
                    f"{flights_source}: flight {names[i]!r}: its {q} {y[i, j]:.4g} deg/s lies outside the central "
                    "99 % of every epistemic point: no point of the study explains it well (another vehicle, or an "
                    "unknown the study does not span)"
                )

    # ------------------------------------------------------------ likelihoods and the posterior
    ll = np.full((E, len(names)), -math.inf)
    for e, (x, n_all) in per_e.items():
        if x.shape[0] >= 2:
            ll[e] = kde_log_likelihood(x, y, s, n_total=n_all)
    total = ll.sum(axis=1)
    if not np.isfinite(total).any():
        raise invalid(
            "study", f"design point {d}", "a design point with at least two deployed (ok) samples at an epistemic point"
        )
    prior = np.full(E, 1.0 / E)
    logpost = np.log(prior) + total
    w = np.exp(logpost - float(_logsumexp(logpost)))
    w = w / w.sum()
    n_eff = float(1.0 / np.sum(w * w))
    mask = credible_set(w, level)
    if n_eff < MIN_EFFECTIVE_POINTS and E > 1:
        warn(
            f"the posterior rests on {n_eff:.3g} effective epistemic point(s) of {E} (1 / sum w^2 < "
            f"{MIN_EFFECTIVE_POINTS:g}): the study is too coarse for the data; add points where the weight is "
            "(more interval points, or a narrower interval)"
        )

    frame = _epistemic_values(st)
    for a in st["epistemic_axes"]:
        if a["kind"] != "interval":
            continue
        x = frame[a["name"]].to_numpy(dtype=np.float64)
        values = np.unique(x)
        if values.size < 3:
            continue
        marginal = np.array([w[x == v].sum() for v in values])
        for edge, side, bound in ((0, "smallest", "min"), (-1, "largest", "max")):
            if int(np.argmax(marginal)) == edge % values.size:
                warn(
                    f"{a['name']}: the posterior is largest ({marginal[edge]:.3g}) at the study's {side} point "
                    f"{values[edge]:.4g}: the truth may lie beyond the interval's {bound} {a[bound]:.4g}; widen it"
                )
    frame["log_likelihood"] = total
    frame["prior"] = prior
    frame["posterior"] = w
    frame["in_credible_set"] = mask
    from .. import __version__

    meta: dict[str, Any] = {
        "version": __version__,
        "method": METHOD,
        "bandwidth_rule": BANDWIDTH_RULE,
        "level": float(level),
        "study": {
            "source": path,
            "name": st.get("name"),
            "identity": st.get("identity"),
            "n": int(st["n"]),
            "seed": st.get("seed"),
            "design_points": D,
            "epistemic_points": E,
        },
        "design_point": d,
        "design": design_text,
        "axes": [{k: a[k] for k in ("name", "kind", "keys")} for a in st["epistemic_axes"]],
        "quantities": list(use),
        "flights_source": flights_source,
        "flights": table.to_records(),
        "n_flights": len(names),
        "log_likelihoods": {names[i]: ll[:, i].tolist() for i in range(len(names))},
        "effective_points": n_eff,
        "credible_set": [int(e) for e in np.flatnonzero(mask)],
        "parameters": _parameter_posteriors(st, w, float(level)),
        "warnings": list(messages),
    }
    frame.attrs.update(meta)
    result = Calibration(frame=frame, log_likelihoods=ll, metadata=meta, warnings=list(messages))
    for text in messages:
        warnings.warn(text, FlightWarning, stacklevel=2)
    if out is not None:
        from ..posterior import write_posterior

        inputs = [path, os.fspath(flights) if isinstance(flights, (str, os.PathLike)) else None]
        result.path = write_posterior(frame, meta, out, force=force, inputs=inputs)
    return result


# ====================================================================== under the posterior
def _posterior_of(posterior) -> pd.DataFrame:
    if isinstance(posterior, Calibration):
        return posterior.frame
    if isinstance(posterior, pd.DataFrame):
        return posterior
    from ..posterior import read_posterior

    return read_posterior(posterior)


def _check_same_study(post: pd.DataFrame, st: Mapping[str, Any]) -> np.ndarray:
    E = len(st["epistemic_points"])
    pst = post.attrs.get("study", {})
    ident, theirs = st.get("identity"), pst.get("identity")
    where = post.attrs.get("path", "the posterior")
    if ident is not None and theirs is not None and ident != theirs:
        raise invalid(
            "posterior",
            f"{where} (of study {pst.get('name')!r}, identity {theirs})",
            f"a posterior of this study (identity {ident}): calibrate this study against the flights",
        )
    if len(post) != E or sorted(post["epistemic_point"].astype(int)) != list(range(E)):
        raise invalid("posterior", f"{where} ({len(post)} epistemic points)", f"the study's {E} epistemic points")
    return post.sort_values("epistemic_point")["posterior"].to_numpy(dtype=np.float64)


def posterior_verdict(verdict, posterior, study: Mapping[str, Any] | None = None) -> pd.DataFrame:
    """Per design point of a :class:`~reentry_mc.stats.study.StudyVerdict`, the posterior
    probability that it passes: the posterior weight of the epistemic points where its verify
    verdict is PASS (``posterior``: a :class:`Calibration`, its frame or a posterior file;
    ``study``: the study's metadata, ``df.attrs["study"]``, to check that the posterior is
    this study's).

    Columns: ``design_point``, ``design``, ``robust`` (the robust verdict over all points),
    ``p_pass``, ``p_fail``, ``p_not_enough`` (posterior weights)."""
    from .verdict import FAIL, NOT_ENOUGH, PASS

    post = _posterior_of(posterior)
    pts = verdict.points
    E = int(pts["epistemic_point"].max()) + 1
    st = dict(study) if study is not None else {"epistemic_points": list(range(E))}
    w = _check_same_study(post, st)
    rows = []
    for r in verdict.designs.itertuples():
        g = pts[pts["design_point"] == r.design_point].sort_values("epistemic_point")
        v = g["verdict"].to_numpy()
        rows.append(
            {
                "design_point": int(r.design_point),
                "design": r.design,
                "robust": r.verdict,
                "p_pass": float(w[v == PASS].sum()),
                "p_fail": float(w[v == FAIL].sum()),
                "p_not_enough": float(w[v == NOT_ENOUGH].sum()),
            }
        )
    out = pd.DataFrame(rows)
    out.attrs.update(
        posterior=post.attrs.get("path"),
        flights=[f["flight"] for f in post.attrs.get("flights", [])],
        design_point=post.attrs.get("design_point"),
        effective_points=post.attrs.get("effective_points"),
    )
    return out


def posterior_pbox(
    df: pd.DataFrame, posterior, quantity: str = "r_deploy_dps", *, design_point: int = 0, upper: bool = True
) -> pd.DataFrame:
    """The p-box of ``quantity`` at one design point under the posterior: one row per
    distinct finite value ``x`` of the quantity at that design point (as the verdict judges
    it: rates in magnitude, a failed sample +inf when ``upper``), ``F_<e>`` the empirical CDF
    of every epistemic point, ``lower`` and ``upper`` their envelopes over every point (the
    p-box of :func:`reentry_mc.stats.study.pbox`), ``credible_lower`` and ``credible_upper``
    the envelopes over the points of the credible set only, and ``posterior_cdf`` =
    sum_e w_e F_e(x), the posterior-weighted CDF (the prediction for the next flight)."""
    from .verdict import limit_values

    if not _is_study_frame(df):
        raise invalid("df", type(df).__name__, "a study's frame (rm.run_study, rm.read_results of a study dataset)")
    st = df.attrs["study"]
    post = _posterior_of(posterior)
    w = _check_same_study(post, st)
    mask = post.sort_values("epistemic_point")["in_credible_set"].to_numpy(dtype=bool)
    fill = math.inf if upper else -math.inf
    per = {
        e: np.sort(limit_values(g.sort_values("sample"), quantity, fill=fill))
        for (_, e), g in _points(df[df["design_point"] == design_point])
    }
    if len(per) != len(w):
        raise invalid("design_point", design_point, f"a design point of the study, 0..{len(st['design_points']) - 1}")
    grid = np.unique(np.concatenate([x[np.isfinite(x)] for x in per.values()]))
    F = np.vstack([np.searchsorted(per[e], grid, side="right") / per[e].size for e in range(len(w))])
    out = pd.DataFrame({"x": grid, "lower": F.min(axis=0), "upper": F.max(axis=0)})
    out["credible_lower"] = F[mask].min(axis=0)
    out["credible_upper"] = F[mask].max(axis=0)
    out["posterior_cdf"] = w @ F
    for e in range(len(w)):
        out[f"F_{e}"] = F[e]
    out.attrs.update(
        quantity=quantity,
        design_point=int(design_point),
        posterior=post.attrs.get("path"),
        credible_set=[int(e) for e in np.flatnonzero(mask)],
    )
    return out
