"""Figures of a Monte Carlo run, drawn from numbers computed by :mod:`reentry_mc.stats`.

- :func:`yaw_rate_distribution`: histogram, empirical CDF and exceedance curve of |r| at
  deployment, with a percentile and its confidence interval marked;
- :func:`drivers`: |r| at deployment against each dispersed input (samples and binned
  means, :func:`reentry_mc.stats.sensitivity.drivers_data`);
- :func:`sobol_bars`: first-order and total Sobol' indices
  (:func:`reentry_mc.stats.sensitivity.sobol_indices`);
- :func:`convergence`: a running percentile with its band
  (:func:`reentry_mc.stats.tables.running_percentile`);
- :func:`envelope`: bands of |p|, |q|, |r| against the time to deployment
  (:func:`reentry_mc.stats.histories.history_bands`) with the nominal case;
- :func:`replay_rates`: one replayed sample's p, q, r with its events (``reentry-mc replay``);
- :func:`worst_histories`: the replayed worst cases' |p|, |q|, |r| (the report).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = [
    "yaw_rate_distribution",
    "drivers",
    "sobol_bars",
    "convergence",
    "envelope",
    "replay_rates",
    "worst_histories",
]


def yaw_rate_distribution(
    abs_r: np.ndarray, percentile: tuple[float, float, float, float], bins: int | str = "auto"
) -> plt.Figure:
    """Histogram, empirical CDF and exceedance probability (log scale) of |r| at deployment.

    ``percentile`` = ``(q, estimate, ci_low, ci_high)``: the percentile P<q> to mark, from
    :func:`reentry_mc.stats.percentile_ci`.
    """
    x = np.sort(np.asarray(abs_r, dtype=float))
    n = x.size
    q, est, lo, hi = percentile
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.3), layout="constrained")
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
            a.axvspan(lo, hi, color="C3", alpha=0.12, label=f"its 95 % CI [{lo:.3g}, {hi:.3g}] deg/s")
        a.grid(True, alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def drivers(data: Mapping[str, Mapping[str, Any]], units: Mapping[str, str] | None = None) -> plt.Figure:
    """|r| at deployment against each input of ``data`` (:func:`reentry_mc.stats.sensitivity.drivers_data`),
    in the order given: the samples in grey, the binned means +- 1 standard error."""
    cols = list(data)
    units = units or {}
    if not cols:
        fig, ax = plt.subplots(figsize=(6, 2))
        ax.axis("off")
        ax.text(0.5, 0.5, "no dispersed input", ha="center", va="center")
        return fig
    ncol = min(4, len(cols))
    nrow = int(math.ceil(len(cols) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.8 * nrow), squeeze=False, sharey=True)
    for ax, c in zip(axes.flat, cols):
        d = data[c]
        bins = d.get("bins")
        if bins is not None:
            ax.plot(d["x"], d["y"], ".", color="0.75", ms=2, zorder=1)
            ax.errorbar(
                bins["centre"], bins["mean"], yerr=bins["sem"], fmt="o-", color="C0", ms=3, lw=1.2, capsize=2, zorder=2
            )
        u = units.get(c, "")
        ax.set_xlabel(f"{c}" + (f", {u}" if u and u != "-" else ""), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("|r| deploy, deg/s", fontsize=8)
    for ax in list(axes.flat)[len(cols) :]:
        ax.axis("off")
    fig.suptitle("Drivers of |r| at deployment (binned means +- 1 s.e.; grey: samples)", fontsize=10)
    fig.tight_layout()
    return fig


def sobol_bars(indices: pd.DataFrame) -> plt.Figure:
    """Bar chart of first-order and total Sobol' indices (``sobol_indices`` output) with their confidence intervals."""
    need = ["parameter", "S1", "S1_conf", "ST", "ST_conf"]
    if not isinstance(indices, pd.DataFrame) or any(c not in indices.columns for c in need):
        raise ValueError(f"invalid indices: expected a DataFrame with columns {need}")
    k = len(indices)
    x = np.arange(k)
    w = 0.38
    fig, ax = plt.subplots(figsize=(max(5.0, 0.9 * k + 2.0), 4.0), layout="constrained")
    ax.bar(x - w / 2, indices["S1"], w, yerr=indices["S1_conf"], capsize=3, color="C0", label="first order S1")
    ax.bar(x + w / 2, indices["ST"], w, yerr=indices["ST_conf"], capsize=3, color="C1", label="total ST")
    ax.set_xticks(x)
    ax.set_xticklabels(indices["parameter"], rotation=30, ha="right", fontsize=8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_ylabel("Sobol' index of |r| at deployment")
    conf = indices.attrs.get("conf_level", 0.95)
    ax.set_title(f"Sobol' indices of |r| at deployment (bars: {100 * conf:g} % CI)", fontsize=10)
    ax.grid(True, axis="y", alpha=0.3)
    fig.legend(loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    return fig


def convergence(running: pd.DataFrame, q: float = 99.0) -> plt.Figure:
    """A running percentile (:func:`reentry_mc.stats.tables.running_percentile`) with its
    order-statistic band against the sample count n (a bound that does not exist yet at
    that n is not drawn)."""
    ns = running["n"].to_numpy()
    est, low, high = (running[c].to_numpy(dtype=float) for c in ("estimate", "ci_low", "ci_high"))
    fig, ax = plt.subplots(figsize=(7, 4.4), layout="constrained")
    ax.plot(ns, est, "o-", ms=3, color="C0", label=f"P{q:g} estimate")
    both = np.isfinite(low) & np.isfinite(high)
    ax.fill_between(
        ns,
        np.where(both, low, np.nan),
        np.where(both, high, np.nan),
        color="C0",
        alpha=0.2,
        label="95 % CI (order statistics)",
    )
    only_low = np.isfinite(low) & ~np.isfinite(high)
    if only_low.any():
        ax.plot(ns[only_low], low[only_low], "v", color="C0", ms=4, label="lower bound only (upper needs more n)")
    ax.set_xscale("log")
    ax.set_xlabel("number of ok samples n")
    ax.set_ylabel(f"P{q:g} of |r| at deployment, deg/s")
    ax.set_title(f"Convergence of P{q:g} (final: {est[-1]:.3g} deg/s, n = {int(ns[-1])})")
    ax.grid(True, which="both", alpha=0.3)
    fig.legend(loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    return fig


def envelope(bands: pd.DataFrame, nominal: pd.DataFrame | None = None) -> plt.Figure:
    """Bands of |p|, |q|, |r| (:func:`reentry_mc.stats.histories.history_bands`) against its
    grid (time to deployment, or time) with the nominal case (a frame of
    :func:`reentry_mc.stats.histories.aligned_magnitudes` on the same axis)."""
    lo, hi, k = bands.attrs.get("lo", 1.0), bands.attrs.get("hi", 99.0), bands.attrs.get("samples", 0)
    axis = bands.attrs.get("axis", "t_s")
    frac = bands.attrs.get("min_fraction", 0.9)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(10.5, 7.5), layout="constrained")
    t = bands[axis]
    for ax, col, lab in zip(axes, ("abs_p_dps", "abs_q_dps", "abs_r_dps"), ("|p| (roll)", "|q| (pitch)", "|r| (yaw)")):
        ax.fill_between(
            t,
            bands[f"{col}_lo"],
            bands[f"{col}_hi"],
            color="C0",
            alpha=0.3,
            label=f"dispersed P{lo:g}-P{hi:g} ({k} samples)",
        )
        ax.plot(t, bands[f"{col}_median"], color="C0", lw=0.9, label="dispersed median")
        if nominal is not None and len(nominal) and axis in nominal.columns:
            ax.plot(nominal[axis], nominal[col], color="k", lw=0.9, label="nominal")
        ax.set_ylabel(f"{lab}, deg/s")
        ax.grid(True, alpha=0.3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=8, frameon=False)
    axes[-1].set_xlabel(
        "time to parachute deployment, s (each sample at its own deployment at 0)"
        if axis == "t_to_deploy_s"
        else "time, s"
    )
    axes[0].set_title(
        f"Rate magnitudes: dispersed envelope and nominal case (band where >= {100 * frac:g} % of the samples fly)",
        fontsize=10,
    )
    return fig


#: Events of a sample's timeline marked on its rate plot: (row column, label).
_EVENTS = (
    ("t_spin_stop_s", "spin stop"),
    ("t_maxq_s", "max q"),
    ("t_subsonic_s", "subsonic"),
    ("t_deploy_s", "deployment"),
)


def replay_rates(
    history: pd.DataFrame, row: Mapping[str, Any], nominal_history: pd.DataFrame | None = None, title: str | None = None
) -> plt.Figure:
    """One replayed sample's p, q, r against time (its full history) with the nominal case
    and the events of its row (spin stop, max q, subsonic, deployment)."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7), layout="constrained")
    for ax, col, lab in zip(axes, ("p_dps", "q_dps", "r_dps"), ("roll rate p", "pitch rate q", "yaw rate r")):
        if nominal_history is not None and len(nominal_history):
            ax.plot(nominal_history["t_s"], nominal_history[col], color="0.6", lw=0.8, ls="--", label="nominal")
        if len(history):
            ax.plot(history["t_s"], history[col], color="C3", lw=0.9, label=f"sample {int(history['sample'].iloc[0])}")
        for c, _name in _EVENTS:
            tv = row.get(c)
            if tv is not None and np.isfinite(tv):
                ax.axvline(tv, color="0.3", lw=0.6, ls=":")
        ax.set_ylabel(f"{lab}, deg/s")
        ax.grid(True, alpha=0.3)
    # the events named above the top panel, on their own axis (no label over the curves)
    events = [(float(row[c]), name) for c, name in _EVENTS if row.get(c) is not None and np.isfinite(row[c])]
    if events:
        top = axes[0].secondary_xaxis("top")
        top.set_xticks([t for t, _ in events], [name for _, name in events], fontsize=7, rotation=45, ha="left")
        top.tick_params(length=3)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside right upper", fontsize=8, frameon=False)
    axes[-1].set_xlabel("time, s")
    status = row.get("status", "")
    r = row.get("r_deploy_dps")
    what = (
        f"r at deployment {r:.4g} deg/s" if status == "ok" and r is not None and np.isfinite(r) else f"status {status}"
    )
    axes[0].set_title((title + ": " if title else "") + what, fontsize=10)
    return fig


#: Replayed worst cases drawn in colour (the others in grey): the first in rank order.
HIGHLIGHTED_WORST = 3
#: Their colours, most severe first (red, orange, blue: told apart also in grey print).
HIGHLIGHT_COLOURS = ("#c62828", "#ef8a00", "#1f5fa8")


def worst_histories(
    histories: Mapping[int, pd.DataFrame],
    nominal: pd.DataFrame | None = None,
    axis: str = "t_to_deploy_s",
    labels: Mapping[int, str] | None = None,
    highlight: int = HIGHLIGHTED_WORST,
) -> plt.Figure:
    """|p|, |q|, |r| of replayed samples (frames of
    :func:`reentry_mc.stats.histories.aligned_magnitudes`, by sample, worst first) with the
    nominal case: the first ``highlight`` samples in colour with their ``labels`` (default
    "sample S (worst k)"), the others thin and grey under one legend entry; the legend
    outside the axes."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(10.5, 7.5), layout="constrained")
    items = [(s, h) for s, h in histories.items() if len(h) and axis in h.columns]
    labels = dict(labels or {})
    for ax, col, lab in zip(axes, ("abs_p_dps", "abs_q_dps", "abs_r_dps"), ("|p| (roll)", "|q| (pitch)", "|r| (yaw)")):
        others = 0
        for i, (_s, h) in enumerate(items):
            if i >= highlight:
                ax.plot(
                    h[axis],
                    h[col],
                    lw=0.6,
                    color="0.72",
                    zorder=1,
                    label="other replayed samples" if others == 0 else None,
                )
                others += 1
        if nominal is not None and len(nominal) and axis in nominal.columns:
            ax.plot(nominal[axis], nominal[col], color="k", lw=1.1, zorder=3, label="nominal")
        for i, (s, h) in enumerate(items[:highlight]):
            ax.plot(
                h[axis],
                h[col],
                lw=1.3,
                color=HIGHLIGHT_COLOURS[i % len(HIGHLIGHT_COLOURS)],
                zorder=4,
                label=labels.get(s, f"sample {s} (worst {i + 1})"),
            )
        ax.set_ylabel(f"{lab}, deg/s")
        ax.grid(True, alpha=0.3)
    handles, names = axes[0].get_legend_handles_labels()
    order = [names.index(n) for n in names if n != "other replayed samples"] + [
        names.index(n) for n in names if n == "other replayed samples"
    ]
    if len(items) > highlight:
        names[names.index("other replayed samples")] = f"{len(items) - highlight} other replayed samples"
    fig.legend(
        [handles[k] for k in order], [names[k] for k in order], loc="outside right upper", fontsize=8, frameon=False
    )
    axes[-1].set_xlabel("time to parachute deployment, s" if axis == "t_to_deploy_s" else "time, s")
    axes[0].set_title(
        f"Replayed worst cases: rate magnitudes (full histories), the worst {min(highlight, len(items))} in colour, "
        "and the nominal case",
        fontsize=10,
    )
    return fig
