"""Figures of a Monte Carlo results table (functions returning matplotlib Figures).

- :func:`yaw_rate_distribution`: histogram, empirical CDF and exceedance curve of |r| at
  deployment, P99 marked;
- :func:`drivers`: binned means of |r| at deployment against each dispersed input;
- :func:`rank_correlations`: Spearman rho of |r| at deployment with each input (DataFrame);
- :func:`sobol_indices`: first-order and total Sobol' indices of |r| at deployment of a
  run with ``design="sobol"`` (DataFrame); :func:`sobol_bars`: their bar chart;
- :func:`convergence`: running percentile estimate with its 95 % order-statistic band vs n;
- :func:`envelope`: P1-P99 bands of p, q, r against time from kept histories, with the
  nominal case (paper Fig. 16 style).

Only rows with ``status == "ok"`` enter any of these (the Sobol indices need every row of
the design to be ok).
"""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .statistics import percentile_ci  # noqa: E402

__all__ = ["yaw_rate_distribution", "drivers", "rank_correlations", "convergence", "envelope", "dispersed_inputs", "sobol_indices",
           "sobol_bars"]

_RATE = "r_deploy_dps"


def _check(df, columns=("status", _RATE)) -> None:
    if not isinstance(df, pd.DataFrame):
        raise ValueError(f"invalid df: expected a pandas.DataFrame, got {type(df).__name__}")
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"invalid df: missing columns {missing}")


def _ok(df: pd.DataFrame) -> pd.DataFrame:
    ok = df[df["status"].eq("ok").fillna(False).astype(bool)]
    if "sample" in ok.columns:
        ok = ok.sort_values("sample", kind="stable")
    return ok


def _abs_r(df: pd.DataFrame) -> np.ndarray:
    x = np.abs(pd.to_numeric(_ok(df)[_RATE], errors="coerce").to_numpy(dtype=float))
    x = x[np.isfinite(x)]
    if x.size == 0:
        raise ValueError("invalid df: no ok sample with a finite r_deploy_dps")
    return x


def dispersed_inputs(df: pd.DataFrame) -> list[str]:
    """Inputs that vary in the run: from ``df.attrs['dispersions']`` if present, else those with non-zero spread."""
    from .dispersions import PARAMETERS, DispersionSpec

    names = [p.name for p in PARAMETERS]
    spec = df.attrs.get("dispersions") if hasattr(df, "attrs") else None
    if isinstance(spec, dict):
        try:
            cols = [c for c in DispersionSpec(spec).dispersed if c in df.columns]
        except ValueError:
            cols = None
        if cols is not None:
            return cols
    out = []
    for c in names:
        if c in df.columns:
            v = pd.to_numeric(df[c], errors="coerce").to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size > 1 and np.ptp(v) > 0:
                out.append(c)
    return out


def yaw_rate_distribution(df, q: float = 99.0, bins: int | str = "auto") -> plt.Figure:
    """Histogram, empirical CDF and exceedance probability (log scale) of |r| at deployment, P<q> marked."""
    _check(df)
    x = np.sort(_abs_r(df))
    n = x.size
    est, lo, hi = percentile_ci(x, q)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    ax = axes[0]
    ax.hist(x, bins=bins, color="C0", alpha=0.8)
    ax.set_xlabel("|r| at deployment, deg/s")
    ax.set_ylabel("samples")
    ax.set_title(f"Histogram (n = {n})")
    ax = axes[1]
    ax.step(x, np.arange(1, n + 1) / n, where="post")
    ax.set_xlabel("|r| at deployment, deg/s")
    ax.set_ylabel("P(|r| <= x)")
    ax.set_title("Empirical CDF")
    ax = axes[2]
    exc = 1.0 - np.arange(1, n + 1) / n
    keep = exc > 0
    ax.step(x[keep], exc[keep], where="post")
    ax.set_yscale("log")
    ax.set_ylim(0.5 / n, 1.0)
    ax.set_xlabel("|r| at deployment, deg/s")
    ax.set_ylabel("P(|r| > x)")
    ax.set_title("Exceedance probability")
    ax.axhline(1 - q / 100.0, color="0.5", ls=":", lw=1)
    for a in axes:
        a.axvline(est, color="C3", ls="--", lw=1.2, label=f"P{q:g} = {est:.3g} deg/s")
        if np.isfinite(lo) and np.isfinite(hi):
            a.axvspan(lo, hi, color="C3", alpha=0.12, label="95 % CI")
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _binned(x: np.ndarray, y: np.ndarray, nbins: int):
    """Centres, means and standard errors of y in quantile bins of x (or per value for few distinct x)."""
    ux = np.unique(x)
    if ux.size <= nbins:
        groups = [x == u for u in ux]
        centres = ux
    else:
        edges = np.unique(np.quantile(x, np.linspace(0, 1, nbins + 1)))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, edges.size - 2)
        groups = [idx == k for k in range(edges.size - 1)]
        centres = np.array([x[g].mean() if g.any() else np.nan for g in groups])
    means = np.array([y[g].mean() if g.any() else np.nan for g in groups])
    sems = np.array([y[g].std(ddof=1) / math.sqrt(g.sum()) if g.sum() > 1 else np.nan for g in groups])
    counts = np.array([int(g.sum()) for g in groups])
    return centres, means, sems, counts


def _inputs_and_rate(df, inputs):
    """The inputs to study (checked), the ok rows, and |r| at deployment of those rows."""
    _check(df)
    cols = list(inputs) if inputs is not None else dispersed_inputs(df)
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"invalid inputs: columns {missing} not in df")
    ok = _ok(df)
    return cols, ok, np.abs(pd.to_numeric(ok[_RATE], errors="coerce").to_numpy(dtype=float))


def drivers(df, inputs=None, nbins: int = 10) -> plt.Figure:
    """|r| at deployment against each dispersed input, as binned means (+- 1 standard error)."""
    cols, ok, y_all = _inputs_and_rate(df, inputs)
    if not cols:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "no dispersed input", ha="center", va="center")
        return fig
    ncol = min(4, len(cols))
    nrow = int(math.ceil(len(cols) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.8 * nrow), squeeze=False, sharey=True)
    units = df.attrs.get("units", {}) if hasattr(df, "attrs") else {}
    for ax, c in zip(axes.flat, cols):
        x = pd.to_numeric(ok[c], errors="coerce").to_numpy(dtype=float)
        m = np.isfinite(x) & np.isfinite(y_all)
        if m.sum() >= 2:
            cen, mean, sem, _ = _binned(x[m], y_all[m], nbins)
            ax.plot(x[m], y_all[m], ".", color="0.75", ms=2, zorder=1)
            ax.errorbar(cen, mean, yerr=sem, fmt="o-", color="C0", ms=3, lw=1.2, capsize=2, zorder=2)
        u = units.get(c, "")
        ax.set_xlabel(f"{c}" + (f", {u}" if u and u != "-" else ""), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("|r| deploy, deg/s", fontsize=8)
    for ax in list(axes.flat)[len(cols):]:
        ax.axis("off")
    fig.suptitle("Drivers of |r| at deployment (binned means +- 1 s.e.; grey: samples)", fontsize=10)
    fig.tight_layout()
    return fig


def rank_correlations(df, inputs=None) -> pd.DataFrame:
    """Spearman rank correlation of |r_deploy| with each input, sorted by |rho| (largest first).

    Returns a DataFrame with columns ``input``, ``rho``, ``abs_rho``, ``p_value``, ``n``.
    Inputs default to :func:`dispersed_inputs`; constant inputs get NaN rho (sorted last).
    """
    from scipy import stats

    cols, ok, y = _inputs_and_rate(df, inputs)
    rows = []
    for c in cols:
        x = pd.to_numeric(ok[c], errors="coerce").to_numpy(dtype=float)
        m = np.isfinite(x) & np.isfinite(y)
        if m.sum() < 3 or np.ptp(x[m]) == 0 or np.ptp(y[m]) == 0:
            rho, p = math.nan, math.nan
        else:
            res = stats.spearmanr(x[m], y[m])
            rho, p = float(res.statistic), float(res.pvalue)
        rows.append((c, rho, abs(rho), p, int(m.sum())))
    out = pd.DataFrame.from_records(rows, columns=["input", "rho", "abs_rho", "p_value", "n"])
    out = out.sort_values("abs_rho", ascending=False, na_position="last", kind="stable").reset_index(drop=True)
    return out


def sobol_indices(df, conf_level: float = 0.95, seed: int = 0) -> pd.DataFrame:
    """First-order and total Sobol' indices of |r_deploy_dps| of a run with ``design="sobol"``.

    Uses the design recorded in ``df.attrs`` (``sobol_parameters``, ``sobol_base``,
    ``second_order``) and ``SALib.analyze.sobol.analyze`` with the outputs in design
    order (sorted by ``sample``); confidence intervals by bootstrap (``conf_level``,
    resampling seeded with ``seed``).

    Returns a DataFrame with columns ``parameter``, ``S1``, ``S1_conf``, ``ST``,
    ``ST_conf``, sorted by ``ST`` (largest first); ``.attrs``: ``n``, ``sobol_base``,
    ``second_order``, ``conf_level``, ``variance`` (of |r|) and, with second order,
    ``S2`` / ``S2_conf`` (nested dicts by parameter).

    Raises
    ------
    ValueError
        Not a Sobol design, rows missing, or any sample not ok / with a non-finite
        r_deploy_dps (a Saltelli design needs every row; the message says which and why).
    """
    from SALib.analyze import sobol as _salib

    from .dispersions import sobol_problem, sobol_size

    _check(df, ("sample", "status", _RATE))
    attrs = df.attrs if hasattr(df, "attrs") else {}
    if attrs.get("design") != "sobol":
        raise ValueError(f"invalid df: not a Sobol design (design {attrs.get('design', 'random')!r}; run with design='sobol')")
    names = list(attrs.get("sobol_parameters") or [])
    base: Any = attrs.get("sobol_base")
    second = bool(attrs.get("second_order", False))
    try:
        n_design = sobol_size(len(names), base, second)
    except ValueError:
        raise ValueError(f"invalid df: bad Sobol design metadata (sobol_base {base!r}, parameters {names})") from None
    if not names:
        raise ValueError("invalid df: the Sobol design has no parameter")
    d = df.sort_values("sample", kind="stable")
    if len(d) != n_design or not np.array_equal(d["sample"].to_numpy(), np.arange(n_design)):
        raise ValueError(f"invalid df: {len(d)} rows, the Sobol design has samples 0..{n_design - 1} (every row is needed)")
    y = np.abs(pd.to_numeric(d[_RATE], errors="coerce").to_numpy(dtype=float))
    ok = d["status"].eq("ok").fillna(False).astype(bool).to_numpy() & np.isfinite(y)
    if not ok.all():
        st = d["status"].astype(str).to_numpy()[~ok]
        bad = pd.Series(np.where(st == "ok", "ok but r_deploy_dps not finite", st))
        why = ", ".join(f"{k} {v}" for k, v in bad.value_counts().items())
        raise ValueError(f"Sobol indices not computed: {int((~ok).sum())} of {n_design} samples not ok ({why}); a Saltelli design needs every row")
    if np.ptp(y) == 0:
        raise ValueError("Sobol indices not computed: |r_deploy_dps| is the same in every sample (no variance to decompose)")
    # SALib 1.6 tests ``if seed:``, so seed=0 would fall back to the unseeded global numpy RNG (CIs differing run to run);
    # a Generator is passed through np.random.default_rng unchanged: the same stream as an int seed, 0 included
    rng = np.random.default_rng(int(seed))
    res = _salib.analyze(sobol_problem(names), y, calc_second_order=second, conf_level=conf_level, seed=rng, print_to_console=False)
    out = pd.DataFrame({"parameter": names, "S1": np.asarray(res["S1"], float), "S1_conf": np.asarray(res["S1_conf"], float),
                        "ST": np.asarray(res["ST"], float), "ST_conf": np.asarray(res["ST_conf"], float)})
    out = out.sort_values("ST", ascending=False, kind="stable").reset_index(drop=True)
    out.attrs.update(n=int(n_design), sobol_base=int(base), second_order=second, conf_level=float(conf_level), variance=float(np.var(y)),
                     quantity="|r_deploy_dps|")
    if second:
        for key in ("S2", "S2_conf"):
            m = np.asarray(res[key], float)
            out.attrs[key] = {a: {b: float(m[i, j]) for j, b in enumerate(names) if j != i} for i, a in enumerate(names)}
    return out


def sobol_bars(indices: pd.DataFrame) -> plt.Figure:
    """Bar chart of first-order and total Sobol' indices (``sobol_indices`` output) with their confidence intervals."""
    need = ["parameter", "S1", "S1_conf", "ST", "ST_conf"]
    if not isinstance(indices, pd.DataFrame) or any(c not in indices.columns for c in need):
        raise ValueError(f"invalid indices: expected a DataFrame with columns {need}")
    k = len(indices)
    x = np.arange(k)
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(5.0, 0.9 * k + 2.0), 3.8))
    ax.bar(x - w / 2, indices["S1"], w, yerr=indices["S1_conf"], capsize=3, color="C0", label="first order S1")
    ax.bar(x + w / 2, indices["ST"], w, yerr=indices["ST_conf"], capsize=3, color="C1", label="total ST")
    ax.set_xticks(x)
    ax.set_xticklabels(indices["parameter"], rotation=30, ha="right", fontsize=8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_ylabel("Sobol' index of |r| at deployment")
    conf = indices.attrs.get("conf_level", 0.95)
    ax.set_title(f"Sobol' indices of |r| at deployment (bars: {100 * conf:g} % CI)", fontsize=10)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def convergence(df, q: float = 99.0, points: int = 40) -> plt.Figure:
    """Running P<q> of |r| at deployment with its 95 % order-statistic band against the sample count n.

    The ok samples are taken in sample order; the estimate and band at n come from
    :func:`reentry_mc.statistics.percentile_ci` on the first n of them (a bound that does
    not exist yet at that n is not drawn).
    """
    _check(df)
    x = _abs_r(df)
    n = x.size
    lo_n = min(n, 10)
    ns = np.unique(np.round(np.geomspace(lo_n, n, num=max(2, points))).astype(int))
    est = np.empty(ns.size)
    low = np.empty(ns.size)
    high = np.empty(ns.size)
    for i, k in enumerate(ns):
        est[i], low[i], high[i] = percentile_ci(x[:k], q)
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ns, est, "o-", ms=3, color="C0", label=f"P{q:g} estimate")
    both = np.isfinite(low) & np.isfinite(high)
    ax.fill_between(ns, np.where(both, low, np.nan), np.where(both, high, np.nan), color="C0", alpha=0.2, label="95 % CI (order statistics)")
    only_low = np.isfinite(low) & ~np.isfinite(high)
    if only_low.any():
        ax.plot(ns[only_low], low[only_low], "v", color="C0", ms=4, label="lower bound only (upper needs more n)")
    ax.set_xscale("log")
    ax.set_xlabel("number of ok samples n")
    ax.set_ylabel(f"P{q:g} of |r| at deployment, deg/s")
    ax.set_title(f"Convergence of P{q:g} (final: {est[-1]:.3g} deg/s, n = {n})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def envelope(history_df, nominal_history=None, lo: float = 1.0, hi: float = 99.0, points: int = 400) -> plt.Figure:
    """P<lo>-P<hi> bands of p, q, r against time from a histories DataFrame, with the nominal case.

    ``history_df``: :func:`reentry_mc.read_histories` output (``sample, t_s, p_dps, q_dps,
    r_dps``). Each sample is interpolated onto a common time grid; at each time the bands
    use the samples still flying (time <= their last history time). ``nominal_history``:
    the ``history`` of :func:`reentry_mc.run_nominal` (same columns).
    """
    need = ["sample", "t_s", "p_dps", "q_dps", "r_dps"]
    if not isinstance(history_df, pd.DataFrame) or any(c not in history_df.columns for c in need):
        raise ValueError(f"invalid history_df: expected a DataFrame with columns {need}")
    if len(history_df) == 0:
        raise ValueError("invalid history_df: no rows")
    t_end = float(history_df["t_s"].max())
    t_grid = np.linspace(float(history_df["t_s"].min()), t_end, points)
    groups = list(history_df.groupby("sample", sort=True))
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 8))
    for ax, col, lab in zip(axes, ("p_dps", "q_dps", "r_dps"), ("roll rate p", "pitch rate q", "yaw rate r")):
        mat = np.full((len(groups), t_grid.size), np.nan)
        for i, (_, g) in enumerate(groups):
            t = g["t_s"].to_numpy(dtype=float)
            y = g[col].to_numpy(dtype=float)
            inside = (t_grid >= t[0]) & (t_grid <= t[-1])
            mat[i, inside] = np.interp(t_grid[inside], t, y)
        alive = np.isfinite(mat).sum(axis=0) > 0
        band_lo = np.full(t_grid.size, np.nan)
        band_hi = np.full(t_grid.size, np.nan)
        band_md = np.full(t_grid.size, np.nan)
        band_lo[alive], band_md[alive], band_hi[alive] = np.nanpercentile(mat[:, alive], [lo, 50.0, hi], axis=0)
        ax.fill_between(t_grid, band_lo, band_hi, color="C0", alpha=0.3, label=f"dispersed P{lo:g}-P{hi:g} ({len(groups)} samples)")
        ax.plot(t_grid, band_md, color="C0", lw=0.8, label="dispersed median")
        if nominal_history is not None and len(nominal_history):
            ax.plot(nominal_history["t_s"], nominal_history[col], color="k", lw=0.9, label="nominal")
        ax.set_ylabel(f"{lab}, deg/s")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("time, s")
    axes[0].set_title("Roll, pitch and yaw rates: dispersed envelope and nominal case (cf. Fig. 16)")
    fig.tight_layout()
    return fig
