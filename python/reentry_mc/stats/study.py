"""Statistics of a study: the robust verdict, the p-box and the paired differences.

A study's frame (:func:`reentry_mc.run_study`, :func:`reentry_mc.read_results` of its
dataset) holds many points, each an ordinary run; its ``attrs`` hold the study
(``attrs["study"]``: axes, design and epistemic points).

- **The robust verdict** (:func:`verify_study`): every point is verified by
  :func:`reentry_mc.stats.verdict.verify` (its overall verdict, whatever rows that
  verdict holds); a design point is **ROBUST PASS** when it passes at every epistemic
  point, **FAIL** when it fails at one or more (they are named, and for interval axes the
  range of values where it fails), **NOT ENOUGH SAMPLES** when n cannot demonstrate the
  requirement at all.
- **The p-box** (:func:`pbox`): for one design point, the empirical CDFs of a quantity at
  every epistemic point (as the verdict judges it: rates in magnitude, a failed sample
  +inf, outside every limit) and their lower and upper envelopes, the family of CDFs
  that what nobody knows leaves open (Ferson et al., *Constructing probability boxes and
  Dempster-Shafer structures*, SAND2002-4015, 2003).
- **The quantile of every point** (:func:`point_quantiles`): the empirical quantile
  ``x_(ceil(p n))`` (the point where the empirical CDF reaches p: the p-box's own; numpy's
  interpolated percentile of ``reentry-mc stats`` can differ from it by a fraction of the
  spacing of the order statistics) with its distribution-free confidence interval
  (:func:`reentry_mc.stats.intervals.percentile_ci_ranks`), and the one-sided tolerance
  bound of the verdict (:func:`reentry_mc.stats.verdict.tolerance_bound`).
- **What drives the epistemic spread** (:func:`epistemic_drivers`): Spearman's rank
  correlation, over the epistemic points, of the quantile with each epistemic axis (an
  alternative coded by its index in the study file).
- **Paired differences between design points** (:func:`design_differences`,
  :func:`paired_difference`): two points of a study share their aleatory samples, so the
  change of the quantile (and of the tolerance bound) from one design point to another is
  measured on pairs. The quantile is the Harrell-Davis estimate (:func:`harrell_davis`, a
  smooth weighted sum of the order statistics); its confidence interval is a **paired
  nonparametric bootstrap** over the sample index, the percentile interval (Efron &
  Tibshirani, *An Introduction to the Bootstrap*, 1993, ch. 13; for quantiles of dependent
  groups Wilcox & Erceg-Hurn, *J. Appl. Stat.* 39(12), 2012): B resamples of the n sample
  indices with replacement, each applied to both points, the difference of the two
  estimates of each resample, and the (1 - ci)/2 and (1 + ci)/2 quantiles of the B
  differences. The tolerance bound's change gets the same bootstrap of its order
  statistics, which is conservative (the bootstrap distribution of a single order
  statistic is lumped on a few sample values). :func:`independent_difference` is the same
  interval for two independent runs (two seeds: each resampled on its own), the comparison
  the common samples improve on.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..errors import invalid
from .intervals import percentile_ci_ranks
from .sensitivity import spearman
from .verdict import FAIL, NOT_ENOUGH, PASS, as_limits, is_rate, limit_values, tolerance_bound, tolerance_rank, verify

__all__ = [
    "ROBUST_PASS",
    "STUDY_VERDICTS",
    "StudyVerdict",
    "verify_study",
    "verify_results",
    "is_study_frame",
    "study_of",
    "point_frames",
    "point_statistics",
    "quantile_rank",
    "point_quantiles",
    "pbox",
    "epistemic_drivers",
    "paired_difference",
    "independent_difference",
    "design_differences",
    "failure_region",
    "harrell_davis",
    "DEFAULT_BOOTSTRAP",
    "DEFAULT_CI",
]

#: A design point that passes at every epistemic point.
ROBUST_PASS = "ROBUST PASS"
#: The verdicts of a design point, best first.
STUDY_VERDICTS = (ROBUST_PASS, FAIL, NOT_ENOUGH)
#: Bootstrap resamples of a paired difference: the Monte Carlo error of a 95 % percentile
#: interval's ends is then a few percent of its width (Efron & Tibshirani 1993, sec. 19.3).
DEFAULT_BOOTSTRAP = 1000
#: Two-sided level of the intervals of a difference and of a quantile.
DEFAULT_CI = 0.95
#: Bootstrap resamples held in memory at once (B x n counts).
_BOOT_CHUNK = 200
_POINT = ["design_point", "epistemic_point"]


# ====================================================================== the study of a frame
def is_study_frame(df) -> bool:
    """Whether ``df`` is a study's frame (its points' columns and the study in its attrs)."""
    return isinstance(df, pd.DataFrame) and all(c in df.columns for c in _POINT) and "study" in df.attrs


def study_of(df) -> Mapping[str, Any]:
    """The study metadata of a study's frame (``df.attrs["study"]``)."""
    if not is_study_frame(df):
        raise invalid(
            "df",
            type(df).__name__,
            "a study's frame (rm.run_study or rm.read_results of a study dataset): design_point and epistemic_point "
            "columns and the study in df.attrs",
        )
    return df.attrs["study"]


def point_frames(df: pd.DataFrame) -> Iterator[tuple[tuple[int, int], pd.DataFrame]]:
    """``((design_point, epistemic_point), rows)`` for every point of a study's frame, in
    point order, each point's rows sorted by sample."""
    plain = df.copy(deep=False)
    plain.attrs = {}  # (pandas copies attrs into every group)
    for key, g in plain.groupby(_POINT, sort=True):
        rows = g.sort_values("sample", kind="stable")
        # what the verdict asks of a frame's metadata: every point is a random design of a
        # fixed n (a study has no stop rule)
        rows.attrs = {"design": "random"}
        yield (int(key[0]), int(key[1])), rows


def _labels(st: Mapping[str, Any], kind: str, i: int) -> dict[str, Any]:
    from ..study import labels_of

    return labels_of(st, kind, i)


def _label_text(labels: Mapping[str, Any]) -> str:
    from ..study import point_label

    return point_label(labels)


# ====================================================================== the robust verdict
@dataclass
class StudyVerdict:
    """The verdict of a study against a limits file.

    ``points``: one row per point (``design_point``, ``epistemic_point``, ``design`` and
    ``epistemic`` labels, ``verdict`` of :func:`~reentry_mc.stats.verdict.verify`,
    ``failing``: the limits that fail there, ``n``, ``n_failed``). ``designs``: one row per
    design point (``design_point``, ``design``, ``verdict``: ROBUST PASS / FAIL / NOT ENOUGH
    SAMPLES, ``n_fail``, ``n_epistemic``, ``failing_points``: the epistemic points where it
    fails, ``where``: them in words, with the interval region). ``tables``: the verify table
    of every point. ``verdict``: ROBUST PASS when every design point passes robustly, NOT
    ENOUGH SAMPLES when n is too small, else FAIL."""

    points: pd.DataFrame
    designs: pd.DataFrame
    tables: dict[tuple[int, int], pd.DataFrame] = field(repr=False)
    coverage: float
    confidence: float
    verdict: str
    limits_source: str | None = None
    n: int = 0
    required_n: int = 0
    #: Under a calibration's posterior (:func:`reentry_mc.stats.calibration.posterior_verdict`):
    #: per design point the posterior probability that it passes; None without one.
    posterior: pd.DataFrame | None = None

    @property
    def passing_designs(self) -> list[int]:
        """The design points that pass at every epistemic point."""
        return [int(d) for d, v in zip(self.designs["design_point"], self.designs["verdict"]) if v == ROBUST_PASS]

    def matrix(self) -> pd.DataFrame:
        """The verdicts as a table: one row per design point, one column per epistemic point."""
        return self.points.pivot(index="design_point", columns="epistemic_point", values="verdict")

    def text(self) -> str:
        """The verdict as the command line prints it: each design point's robust verdict
        (where it fails), the verdict table, the epistemic points' labels, the overall line."""
        lines = [
            f"requirement: each limit holds for at least {self.coverage:.4g} of the cases, at confidence "
            f"{self.confidence:.4g}, at every epistemic point; rates (*_dps) bounded in magnitude, a failed sample "
            "outside every limit",
        ]
        for r in self.designs.itertuples():
            head = f"design point {r.design_point} ({r.design}): {r.verdict}"
            if r.verdict == FAIL:
                head += f" at {r.n_fail} of {r.n_epistemic} epistemic points: {r.where}"
                fails = self.points[(self.points["design_point"] == r.design_point) & (self.points["verdict"] == FAIL)]
                limits = sorted({x for f in fails["failing"] for x in f.split(", ") if x})
                if limits:
                    head += f" (failing: {', '.join(limits)})"
            elif r.verdict == NOT_ENOUGH:
                head += f": {self.n} samples per point; at least {self.required_n} are needed"
            if self.posterior is not None:
                pr = self.posterior[self.posterior["design_point"] == r.design_point].iloc[0]
                head += f"; under the posterior: PASS with posterior probability {_probability(pr.p_pass)}"
                if pr.p_not_enough > 0:
                    head += f" (not enough samples at points of posterior weight {_probability(pr.p_not_enough)})"
            lines.append(head)
        m = self.matrix()
        short = {PASS: "P", FAIL: "F", NOT_ENOUGH: "-"}
        width = max(3, len(str(m.columns.max())) + 2)
        lines.append(
            "verdict table (rows: design points, columns: epistemic points; P pass, F fail, - not enough samples):"
        )
        lines.append("     " + "".join(f"e{e}".rjust(width) for e in m.columns))
        for d, row in m.iterrows():
            lines.append(f"d{d}".ljust(5) + "".join(short.get(v, "?").rjust(width) for v in row))
        eps = self.points.drop_duplicates("epistemic_point")
        lines.append(
            "epistemic points: " + "; ".join(f"e{r.epistemic_point} = {r.epistemic}" for r in eps.itertuples())
        )
        good = self.passing_designs
        bad = [int(d) for d, v in zip(self.designs["design_point"], self.designs["verdict"]) if v == FAIL]
        if self.verdict == NOT_ENOUGH:
            tail = f"{self.n} samples per point; at least {self.required_n} are needed"
        else:
            tail = f"robust pass: design point(s) {', '.join(map(str, good)) or 'none'}" + (
                f"; fail: {', '.join(map(str, bad))}" if bad else ""
            )
        lines.append(f"verdict: {self.verdict} ({tail})")
        if self.posterior is not None:
            at = self.posterior.attrs
            fl = at.get("flights") or []
            lines.append(
                f"posterior: {at.get('posterior') or 'given'} ({len(fl)} flight(s) at design point "
                f"{at.get('design_point')}, effective number of epistemic points {float(at.get('effective_points') or 0):.3g}): "
                "the posterior probability of PASS is the posterior weight of the epistemic points where the design "
                "point passes; the verdict above (and the exit code) is the robust one, over every point"
            )
        return "\n".join(lines) + "\n"


def _probability(p: float) -> str:
    """A posterior probability in three decimals, "< 0.001" and "> 0.999" at the ends."""
    if p < 0.0005:
        return "< 0.001" if p > 0 else "0"
    if p > 0.9995:
        return "> 0.999" if p < 1 else "1"
    return f"{p:.3f}"


def _failing_rows(t: pd.DataFrame) -> list[str]:
    return [str(r.statistic) + ("" if r.side == "max" else f" ({r.side})") for r in t.itertuples() if r.verdict == FAIL]


def failure_region(st: Mapping[str, Any], failing: list[int]) -> str:
    """The epistemic points in ``failing`` in words: per combination of the alternatives, how
    many of its interval points fail and, for each interval axis, the range of the failing
    values against the passing ones (``cs_spread 0.42-0.6 (passes at 0.25-0.39)``)."""
    points = st["epistemic_points"]
    axes = st["epistemic_axes"]
    alts = [a["name"] for a in axes if a["kind"] != "interval"]
    ivals = [a["name"] for a in axes if a["kind"] == "interval"]
    if not axes:
        return "at the base point"
    bad = set(failing)
    groups: dict[tuple, list[int]] = {}
    for p in points:
        groups.setdefault(tuple(p["labels"][a] for a in alts), []).append(int(p["index"]))
    parts = []
    for key, members in groups.items():
        f = [i for i in members if i in bad]
        if not f:
            continue
        head = ", ".join(f"{a} = {v}" for a, v in zip(alts, key))
        if not ivals:
            parts.append(head)
            continue
        ok = [i for i in members if i not in bad]
        ranges = []
        for a in ivals:
            fv = [float(points[i]["labels"][a]) for i in f]
            txt = f"{a} {min(fv):.4g}-{max(fv):.4g}" if len(fv) > 1 else f"{a} {fv[0]:.4g}"
            if ok:
                pv = [float(points[i]["labels"][a]) for i in ok]
                txt += f" (passes at {min(pv):.4g}-{max(pv):.4g})" if len(pv) > 1 else f" (passes at {pv[0]:.4g})"
            ranges.append(txt)
        count = f"{len(f)} of {len(members)} points" if len(members) > 1 else "its point"
        parts.append((head + ": " if head else "") + f"{count}, " + "; ".join(ranges))
    return "; ".join(parts)


def verify_study(df, limits, *, coverage: float | None = None, confidence: float | None = None) -> StudyVerdict:
    """Verify every point of a study and give each design point its robust verdict.

    Parameters
    ----------
    df : pandas.DataFrame or path
        A study's frame (:func:`reentry_mc.run_study`, :func:`reentry_mc.read_results`) or
        its dataset folder.
    limits : path, mapping or Limits
        The limits file (:func:`reentry_mc.read_limits`).
    coverage, confidence : float, optional
        Override the file's ``[requirement]``.

    Returns
    -------
    StudyVerdict
    """
    lim = as_limits(limits)
    if isinstance(df, (str, os.PathLike)):
        from ..results import read_results

        want = ["design_point", "epistemic_point", "sample", "status"] + list(
            dict.fromkeys(L.quantity for L in lim.limits)
        )
        df = read_results(df, columns=want)
    st = study_of(df)
    D, E = len(st["design_points"]), len(st["epistemic_points"])
    tables: dict[tuple[int, int], pd.DataFrame] = {}
    rows = []
    for (d, e), g in point_frames(df):
        t = verify(g, lim, coverage=coverage, confidence=confidence)
        tables[(d, e)] = t
        rows.append(
            {
                "design_point": d,
                "epistemic_point": e,
                "design": _label_text(_labels(st, "design", d)),
                "epistemic": _label_text(_labels(st, "epistemic", e)),
                "verdict": t.attrs["verdict"],
                "failing": ", ".join(_failing_rows(t)),
                "n": int(t.attrs["n"]),
                "n_failed": int(t.attrs["n_failed"]),
            }
        )
    if len(tables) != D * E:
        missing = [(d, e) for d in range(D) for e in range(E) if (d, e) not in tables]
        raise invalid("df", f"a study frame without point(s) {missing[:3]}", "every point of the study")
    pts = pd.DataFrame(rows)
    drows = []
    for d in range(D):
        g = pts[pts["design_point"] == d]
        verdicts = set(g["verdict"])
        failing = [int(e) for e, v in zip(g["epistemic_point"], g["verdict"]) if v == FAIL]
        if NOT_ENOUGH in verdicts:
            v = NOT_ENOUGH
        elif failing:
            v = FAIL
        else:
            v = ROBUST_PASS
        drows.append(
            {
                "design_point": d,
                "design": _label_text(_labels(st, "design", d)),
                "verdict": v,
                "n_fail": len(failing),
                "n_epistemic": E,
                "failing_points": failing,
                "where": failure_region(st, failing) if failing else "",
            }
        )
    designs = pd.DataFrame(drows)
    vs = set(designs["verdict"])
    overall = NOT_ENOUGH if NOT_ENOUGH in vs else FAIL if FAIL in vs else ROBUST_PASS
    any_t = next(iter(tables.values()))
    return StudyVerdict(
        points=pts,
        designs=designs,
        tables=tables,
        coverage=float(any_t.attrs["coverage"]),
        confidence=float(any_t.attrs["confidence"]),
        verdict=overall,
        limits_source=lim.source,
        n=int(any_t.attrs["n"]),
        required_n=int(any_t.attrs["required_n"]),
    )


def verify_results(df, limits, *, posterior=None, **kwargs):
    """The verdict of a run (:func:`reentry_mc.stats.verdict.verify`: one row per limit) or
    of a study (:func:`verify_study`: a :class:`StudyVerdict`), by what ``df`` (a frame or a
    results path) holds. This is ``rm.verify``. ``posterior`` (a study only): a calibration
    (:func:`reentry_mc.calibrate`, or its posterior file); the verdict then also holds, per
    design point, the posterior probability that it passes (``StudyVerdict.posterior``)."""
    study = None
    if isinstance(df, (str, os.PathLike)):
        from ..results import is_study, read_metadata

        md = read_metadata(df)
        if is_study(md):
            study = md["study"]
    elif is_study_frame(df):
        study = df.attrs["study"]
    if study is None:
        if posterior is not None:
            raise invalid(
                "posterior",
                "a posterior with a results file of one run",
                "a study (a posterior weighs a study's epistemic points)",
            )
        return verify(df, limits, **kwargs)
    v = verify_study(df, limits, **kwargs)
    if posterior is not None:
        from .calibration import posterior_verdict

        v.posterior = posterior_verdict(v, posterior, study)
    return v


def point_statistics(df: pd.DataFrame, column: str = "r_deploy_dps") -> pd.DataFrame:
    """The yaw-rate statistics of every point of a study (those of ``reentry-mc stats``,
    :func:`reentry_mc.stats.tables.yaw_rate_statistics`, over each point's ok samples):
    one row per point with ``n``, ``ok``, ``P50``, ``P99``, its 95 % interval, ``max``."""
    from .tables import yaw_rate_statistics

    st = study_of(df)
    rows = []
    for (d, e), g in point_frames(df):
        ok = int(g["status"].eq("ok").sum())
        row = {
            "design_point": d,
            "epistemic_point": e,
            "design": _label_text(_labels(st, "design", d)),
            "epistemic": _label_text(_labels(st, "epistemic", e)),
            "n": len(g),
            "ok": ok,
        }
        if ok:
            t = yaw_rate_statistics(g, column=column).set_index("statistic")
            row.update(
                P50=float(t.loc["P50", "value"]),
                P99=float(t.loc["P99", "value"]),
                P99_ci_low=float(t.loc["P99", "ci_low"]),
                P99_ci_high=float(t.loc["P99", "ci_high"]),
                max=float(t.loc["max", "value"]),
            )
        rows.append(row)
    return pd.DataFrame(rows)


# ====================================================================== quantiles and the p-box
def quantile_rank(n: int, p: float) -> int:
    """The 1-based rank of the empirical p-quantile of n values: ``ceil(p n)`` (the smallest
    x with empirical CDF >= p; Hyndman & Fan 1996, definition 1), within [1, n]."""
    return int(min(max(math.ceil(p * n - 1e-9), 1), n))


def _values(g: pd.DataFrame, quantity: str, fill: float) -> np.ndarray:
    return limit_values(g, quantity, fill=fill)


def point_quantiles(
    df: pd.DataFrame,
    quantity: str = "r_deploy_dps",
    *,
    p: float = 0.99,
    coverage: float = 0.99,
    confidence: float = 0.90,
    ci: float = DEFAULT_CI,
    upper: bool = True,
) -> pd.DataFrame:
    """The p-quantile of ``quantity`` at every point of a study, as the verdict judges the
    quantity (rates in magnitude; a failed sample +inf for ``upper``, -inf otherwise).

    Columns: ``design_point``, ``epistemic_point``, ``n``, ``n_failed``, ``estimate``
    (``x_(ceil(p n))``, :func:`quantile_rank`), ``ci_low``, ``ci_high`` (its
    distribution-free ``ci`` interval, NaN where n is too small for a bound), ``bound`` (the
    one-sided order-statistic tolerance bound for ``coverage`` at ``confidence``, NaN when
    n is too small) and ``rank`` (its rank)."""
    study_of(df)
    fill = math.inf if upper else -math.inf
    rows = []
    for (d, e), g in point_frames(df):
        x = np.sort(_values(g, quantity, fill))
        n = x.size
        k = quantile_rank(n, p)
        lo, hi = percentile_ci_ranks(n, 100.0 * p, ci)
        b, r = tolerance_bound(x, coverage, confidence, upper=upper)
        rows.append(
            {
                "design_point": d,
                "epistemic_point": e,
                "n": n,
                "n_failed": int((~g["status"].eq("ok")).sum()),
                "estimate": float(x[k - 1]),
                "ci_low": float(x[lo - 1]) if lo is not None else math.nan,
                "ci_high": float(x[hi - 1]) if hi is not None else math.nan,
                "bound": b,
                "rank": r,
            }
        )
    out = pd.DataFrame(rows)
    out.attrs.update(quantity=quantity, p=p, coverage=coverage, confidence=confidence, ci=ci, upper=upper)
    return out


def pbox(
    df: pd.DataFrame, quantity: str = "r_deploy_dps", *, design_point: int = 0, upper: bool = True
) -> pd.DataFrame:
    """The p-box of ``quantity`` at one design point: over its epistemic points, the lower
    and upper envelopes of the empirical CDFs.

    Returns one row per distinct finite value ``x`` of the quantity at this design point
    (sorted): ``x``, ``lower`` = min over the epistemic points of F_e(x), ``upper`` = max of
    F_e(x), with F_e(x) the fraction of point e's samples <= x (a failed sample, +inf when
    ``upper``, is never <= x: F_e then stays below 1), and one column ``F_<e>`` per epistemic
    point. Both envelopes are right-continuous step functions, exact at every ``x``."""
    st = study_of(df)
    fill = math.inf if upper else -math.inf
    per = {e: np.sort(_values(g, quantity, fill)) for (d, e), g in point_frames(df[df["design_point"] == design_point])}
    if not per:
        raise invalid("design_point", design_point, f"a design point of the study, 0..{len(st['design_points']) - 1}")
    grid = np.unique(np.concatenate([x[np.isfinite(x)] for x in per.values()]))
    cdfs = {e: np.searchsorted(x, grid, side="right") / x.size for e, x in per.items()}
    mat = np.vstack(list(cdfs.values()))
    out = pd.DataFrame({"x": grid, "lower": mat.min(axis=0), "upper": mat.max(axis=0)})
    for e, F in cdfs.items():
        out[f"F_{e}"] = F
    out.attrs.update(
        quantity=quantity,
        design_point=int(design_point),
        magnitude=is_rate(quantity),
        n=int(next(iter(per.values())).size),
    )
    return out


def epistemic_drivers(quantiles: pd.DataFrame, study: Mapping[str, Any]) -> pd.DataFrame:
    """What drives the spread of the quantile over the epistemic points: for every design
    point and epistemic axis, Spearman's rho of the quantile (``quantiles``:
    :func:`point_quantiles`) with the axis's value over the epistemic points (an alternative
    coded by its index in the study file: for two alternatives the rank correlation with the
    choice), its p-value, for an interval axis ``rho_within``: the same correlation within
    each combination of the alternatives, averaged (an alternative's effect out of it), and
    for alternatives ``spread``: the range of the mean quantile over its alternatives. NaN
    where an axis takes one value, or the quantile is constant or not finite."""
    points = study["epistemic_points"]
    rows = []
    for d, g in quantiles.groupby("design_point", sort=True):
        g = g.sort_values("epistemic_point")
        y = g["estimate"].to_numpy(dtype=float)
        alts = [a["name"] for a in study["epistemic_axes"] if a["kind"] != "interval"]
        groups = [tuple(points[int(e)]["labels"][n] for n in alts) for e in g["epistemic_point"]]
        for a in study["epistemic_axes"]:
            labels = [points[int(e)]["labels"][a["name"]] for e in g["epistemic_point"]]
            x = (
                np.asarray([a["labels"].index(v) for v in labels], dtype=float)
                if a["kind"] != "interval"
                else np.asarray(labels, dtype=float)
            )
            rho = pval = math.nan
            if len(y) >= 3 and np.all(np.isfinite(y)) and np.ptp(x) > 0 and np.ptp(y) > 0:
                rho, pval = spearman(x, y)
            spread = math.nan
            if a["kind"] != "interval" and np.all(np.isfinite(y)):
                means = [float(np.mean(y[x == i])) for i in np.unique(x)]
                spread = max(means) - min(means)
            within = math.nan
            if a["kind"] == "interval" and len(alts) and np.all(np.isfinite(y)):
                # the same correlation within each combination of the alternatives, averaged
                rs = []
                for key in set(groups):
                    m = np.asarray([k == key for k in groups])
                    if m.sum() >= 3 and np.ptp(x[m]) > 0 and np.ptp(y[m]) > 0:
                        rs.append(spearman(x[m], y[m])[0])
                within = float(np.mean(rs)) if rs else math.nan
            rows.append(
                {
                    "design_point": int(d),
                    "axis": a["name"],
                    "kind": a["kind"],
                    "rho": rho,
                    "p_value": pval,
                    "rho_within": within,
                    "spread": spread,
                    "quantile_min": float(np.min(y)),
                    "quantile_max": float(np.max(y)),
                }
            )
    return pd.DataFrame(rows)


# ====================================================================== paired differences
def _check_pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.asarray(a, dtype=np.float64).ravel(), np.asarray(b, dtype=np.float64).ravel()
    if x.size != y.size or x.size < 2:
        raise invalid("samples", f"{x.size} and {y.size} values", "two paired samples of one size n >= 2")
    if np.isnan(x).any() or np.isnan(y).any():
        raise invalid("samples", "NaN", "numbers (a failed sample as +inf or -inf)")
    return x, y


@functools.lru_cache(maxsize=16)
def _hd_cdf(n: int, p: float) -> np.ndarray:
    """I_{m/n}((n + 1) p, (n + 1)(1 - p)) for m = 0..n: the cumulative Harrell-Davis weights
    (read-only; cached: every resample of a comparison uses them)."""
    from scipy import special

    F = special.betainc((n + 1) * p, (n + 1) * (1.0 - p), np.arange(n + 1) / n)
    F.setflags(write=False)
    return F


def harrell_davis(x, p: float) -> float:
    """The Harrell-Davis estimate of the p-quantile of ``x`` (Harrell & Davis, *Biometrika*
    69(3), 635-640, 1982): the order statistics weighted by the Beta((n + 1) p, (n + 1)(1 - p))
    probabilities of the intervals [(i - 1)/n, i/n]. A smooth estimator, whose bootstrap
    distribution, unlike an order statistic's, is not lumped on a few sample values: the
    paired bootstrap of a difference of two then covers at its level (Wilcox & Erceg-Hurn,
    *Journal of Applied Statistics* 39(12), 2012; the test of this module)."""
    xs = np.sort(np.asarray(x, dtype=np.float64).ravel())
    w = np.diff(_hd_cdf(xs.size, p))
    with np.errstate(invalid="ignore"):
        return float(np.dot(w, xs)) if np.isfinite(xs).all() else float(np.sum(w * xs))


#: Half-width of the window of order statistics a bootstrap resample's tail quantile can
#: come from, in standard deviations of the resampled position (sqrt(n p (1 - p)), that of
#: the quantile's rank and about that of the resample's count below the window: twice it),
#: plus :data:`_WINDOW_PAD` positions: beyond it a resample's weight is below 1e-13 (checked).
_WINDOW_SD = 24.0
_WINDOW_PAD = 20
#: The largest Harrell-Davis weight left out by the window (else the whole sample is used).
_WINDOW_TOL = 1e-13


def _boot_stats(series: list[np.ndarray], p: float, ranks: list[int], counts: np.ndarray) -> np.ndarray:
    """(B, len(series), 1 + len(ranks)): in each bootstrap resample (its counts per sample
    index, (B, n)), the Harrell-Davis p-quantile and the order statistics of ranks ``ranks``
    of every series.

    Only the window of the sorted sample that a resample's quantile can come from is used
    (the top of it for p >= 1/2, mirrored below): the resample's positions below the window
    are counted, not sorted, and the Harrell-Davis weight they carry is checked to be below
    1e-13 (else the whole sample is used)."""
    if p < 0.5:  # mirrored: the lower tail of x is the upper tail of -x
        n = counts.shape[1]
        out = _boot_stats([-x for x in series], 1.0 - p, [n + 1 - r for r in ranks], counts)
        return -out
    b, n = counts.shape
    F = _hd_cdf(n, p)
    sd = math.sqrt(n * p * (1.0 - p))
    lo = int(max(0, math.floor(p * n - _WINDOW_SD * sd - _WINDOW_PAD)))
    if ranks:
        lo = min(lo, max(0, min(ranks) - 1 - _WINDOW_PAD))
    out = np.empty((b, len(series), 1 + len(ranks)))
    for j, x in enumerate(series):
        order = np.argsort(x, kind="stable")
        start = lo
        while True:
            xs = x[order[start:]]
            c = counts[:, order[start:]]
            below = n - c.sum(axis=1)  # resample positions held by samples below the window
            if start == 0 or (F[below].max() < _WINDOW_TOL and (not ranks or below.max() < min(ranks))):
                break
            start = 0  # the window is too narrow for this resample: the whole sample
        cum = below[:, None] + np.cumsum(c, axis=1)  # the last resample position of each sample
        w = np.diff(F[cum], axis=1, prepend=F[below][:, None])
        with np.errstate(invalid="ignore"):
            out[:, j, 0] = w @ xs if np.isfinite(xs).all() else np.sum(w * xs, axis=1)
        for k, r in enumerate(ranks):
            out[:, j, 1 + k] = xs[np.minimum((cum < r).sum(axis=1), xs.size - 1)]
    return out


def _counts(rng: np.random.Generator, n: int, b: int) -> np.ndarray:
    """(b, n) counts of each sample index in b resamples of n indices with replacement."""
    idx = rng.integers(0, n, size=(b, n)) + (np.arange(b)[:, None] * n)
    return np.bincount(idx.ravel(), minlength=b * n).reshape(b, n)


def _boot(series: list[np.ndarray], p: float, ranks: list[int], n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """:func:`_boot_stats` over ``n_boot`` resamples of the sample index, the same resamples
    for every series (paired)."""
    n = series[0].size
    parts = []
    for s in range(0, n_boot, _BOOT_CHUNK):
        parts.append(_boot_stats(series, p, ranks, _counts(rng, n, min(_BOOT_CHUNK, n_boot - s))))
    return np.concatenate(parts, axis=0)


def _interval(b: np.ndarray, a: np.ndarray, ci: float) -> tuple[float, float]:
    """The percentile interval of the bootstrap differences b - a (NaN when one is not
    finite: a resample whose quantile falls on a failed sample, +inf, on either side)."""
    with np.errstate(invalid="ignore"):  # inf - inf: the NaN that says so
        d = b - a
    if not np.isfinite(d).all():
        return math.nan, math.nan
    lo, hi = np.quantile(d, [(1.0 - ci) / 2.0, (1.0 + ci) / 2.0])
    return float(lo), float(hi)


def _delta(b: float, a: float) -> float:
    """b - a, NaN without a warning when both are the same infinity (failed samples)."""
    return math.nan if math.isinf(a) and a == b else float(b - a)


def _difference(
    a: np.ndarray,
    b: np.ndarray,
    *,
    p: float,
    coverage: float,
    confidence: float,
    n_boot: int,
    ci: float,
    seed: int,
    paired: bool,
) -> dict[str, float]:
    ra, rb = tolerance_rank(a.size, coverage, confidence), tolerance_rank(b.size, coverage, confidence)
    # the bound's rank in each run; none when one of them is too small for a bound
    ranks_a, ranks_b = ([ra], [rb]) if ra is not None and rb is not None else ([], [])
    rng = np.random.default_rng(seed)
    if paired:
        boot = _boot([a, b], p, ranks_a, n_boot, rng)  # the same resamples of both
        ba, bb = boot[:, 0, :], boot[:, 1, :]
    else:  # each run resampled on its own
        ba = _boot([a], p, ranks_a, n_boot, rng)[:, 0, :]
        bb = _boot([b], p, ranks_b, n_boot, rng)[:, 0, :]
    qa, qb = harrell_davis(a, p), harrell_davis(b, p)
    lo, hi = _interval(bb[:, 0], ba[:, 0], ci)
    tb = tlo = thi = math.nan
    if ra is not None and rb is not None:
        tb = _delta(np.sort(b)[rb - 1], np.sort(a)[ra - 1])
        tlo, thi = _interval(bb[:, 1], ba[:, 1], ci)
    corr = math.nan
    if paired and np.isfinite(a).all() and np.isfinite(b).all():
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = float(np.corrcoef(a, b)[0, 1])
    return {
        "estimate_a": qa,
        "estimate_b": qb,
        "delta": _delta(qb, qa),
        "ci_low": lo,
        "ci_high": hi,
        "delta_bound": tb,
        "bound_ci_low": tlo,
        "bound_ci_high": thi,
        "n_boot": int(n_boot),
        "correlation": corr,
    }


def _check_boot(n_boot, ci) -> tuple[int, float]:
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 100:
        raise invalid("n_boot", repr(n_boot), "an integer >= 100 (bootstrap resamples)")
    if not (isinstance(ci, (int, float)) and 0.0 < float(ci) < 1.0):
        raise invalid("ci", repr(ci), "a level in (0, 1), e.g. 0.95")
    return int(n_boot), float(ci)


def paired_difference(
    a,
    b,
    *,
    p: float = 0.99,
    coverage: float = 0.99,
    confidence: float = 0.90,
    n_boot: int = DEFAULT_BOOTSTRAP,
    ci: float = DEFAULT_CI,
    seed: int = 0,
) -> dict[str, float]:
    """The change of the p-quantile (``b`` minus ``a``) between two points measured on the
    same samples (``a[i]`` and ``b[i]`` are sample i at each), with its paired bootstrap
    ``ci`` interval; and the change of the one-sided tolerance bound of ``coverage`` at
    ``confidence`` (the order statistic of the verdict) with the same bootstrap's interval.

    The quantile is the Harrell-Davis estimate (:func:`harrell_davis`): the bootstrap of a
    difference of single order statistics gives intervals wider than their level (its
    distribution is lumped on a few sample values; docs/studies.md gives the measured
    coverage), so the interval of the bound's change is conservative.

    Returns ``estimate_a``, ``estimate_b`` (Harrell-Davis), ``delta``, ``ci_low``,
    ``ci_high``, ``delta_bound``, ``bound_ci_low``, ``bound_ci_high`` (NaN when n is too
    small for the bound), ``n_boot`` and ``correlation`` (Pearson's, of the pairs: what the
    pairing gains from)."""
    x, y = _check_pair(a, b)
    n_boot, ci = _check_boot(n_boot, ci)
    return _difference(
        x, y, p=p, coverage=coverage, confidence=confidence, n_boot=n_boot, ci=ci, seed=seed, paired=True
    )


def independent_difference(
    a,
    b,
    *,
    p: float = 0.99,
    coverage: float = 0.99,
    confidence: float = 0.90,
    n_boot: int = DEFAULT_BOOTSTRAP,
    ci: float = DEFAULT_CI,
    seed: int = 0,
) -> dict[str, float]:
    """As :func:`paired_difference` for two independent runs (different seeds): each
    resampled on its own, so the interval carries the sampling error of both."""
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size < 2 or y.size < 2 or np.isnan(x).any() or np.isnan(y).any():
        raise invalid("samples", f"{x.size} and {y.size} values", "two samples of n >= 2 numbers each")
    n_boot, ci = _check_boot(n_boot, ci)
    return _difference(
        x, y, p=p, coverage=coverage, confidence=confidence, n_boot=n_boot, ci=ci, seed=seed, paired=False
    )


def design_differences(
    df: pd.DataFrame,
    quantity: str = "r_deploy_dps",
    *,
    reference: int = 0,
    p: float = 0.99,
    coverage: float = 0.99,
    confidence: float = 0.90,
    n_boot: int = DEFAULT_BOOTSTRAP,
    ci: float = DEFAULT_CI,
    seed: int = 0,
    upper: bool = True,
) -> pd.DataFrame:
    """The change of the p-quantile of ``quantity`` (and of its tolerance bound) from the
    design point ``reference`` to every other design point, at every epistemic point,
    with paired bootstrap intervals (:func:`paired_difference`; one set of resamples per
    epistemic point, shared by its design points).

    Columns: ``design_point``, ``epistemic_point``, ``reference``, ``estimate`` (the
    design point's Harrell-Davis quantile), ``reference_estimate``, ``delta``, ``ci_low``,
    ``ci_high``, ``delta_bound``, ``bound_ci_low``, ``bound_ci_high``, ``correlation``."""
    st = study_of(df)
    D = len(st["design_points"])
    if isinstance(reference, bool) or not isinstance(reference, (int, np.integer)) or not 0 <= reference < D:
        raise invalid("reference", repr(reference), f"a design point 0..{D - 1}")
    n_boot, ci = _check_boot(n_boot, ci)
    fill = math.inf if upper else -math.inf
    by_e: dict[int, dict[int, np.ndarray]] = {}
    for (d, e), g in point_frames(df):
        by_e.setdefault(e, {})[d] = _values(g, quantity, fill)
    rows = []
    for e, series in sorted(by_e.items()):
        designs = sorted(series)
        xs = [series[d] for d in designs]
        n = xs[0].size
        r = tolerance_rank(n, coverage, confidence)
        boot = _boot(xs, p, [r] if r is not None else [], n_boot, np.random.default_rng([seed, e]))
        j0 = designs.index(reference)
        q0, s0 = harrell_davis(xs[j0], p), np.sort(xs[j0])
        for j, d in enumerate(designs):
            if d == reference:
                continue
            qd, sd = harrell_davis(xs[j], p), np.sort(xs[j])
            lo, hi = _interval(boot[:, j, 0], boot[:, j0, 0], ci)
            tb = tlo = thi = math.nan
            if r is not None:
                tb = _delta(sd[r - 1], s0[r - 1])
                tlo, thi = _interval(boot[:, j, 1], boot[:, j0, 1], ci)
            corr = math.nan
            if np.isfinite(xs[j0]).all() and np.isfinite(xs[j]).all():
                with np.errstate(invalid="ignore", divide="ignore"):
                    corr = float(np.corrcoef(xs[j0], xs[j])[0, 1])
            rows.append(
                {
                    "design_point": d,
                    "epistemic_point": e,
                    "reference": int(reference),
                    "estimate": qd,
                    "reference_estimate": q0,
                    "delta": _delta(qd, q0),
                    "ci_low": lo,
                    "ci_high": hi,
                    "delta_bound": tb,
                    "bound_ci_low": tlo,
                    "bound_ci_high": thi,
                    "correlation": corr,
                }
            )
    out = pd.DataFrame(rows)
    out.attrs.update(
        quantity=quantity,
        p=p,
        coverage=coverage,
        confidence=confidence,
        ci=ci,
        n_boot=n_boot,
        method="Harrell-Davis quantiles; paired nonparametric bootstrap over the sample index, percentile interval "
        "(Efron & Tibshirani 1993; Wilcox & Erceg-Hurn 2012)",
    )
    return out
