"""Figures of a study, drawn from numbers computed by :mod:`reentry_mc.stats.study`.

- :func:`trade`: the quantile and its tolerance bound of each limited quantity against
  each design axis (the spread over the epistemic points, the interval at the worst one,
  the limit);
- :func:`pbox`: the family of empirical CDFs over the epistemic points of one quantity at
  each design point, with its envelopes and the limit (a p-box);
- :func:`drivers`: the quantile at every epistemic point against each interval axis, by
  alternative.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.ticker import LogLocator, NullFormatter, NullLocator  # noqa: E402

from ..study import labels_of  # noqa: E402

__all__ = ["trade", "pbox", "drivers", "MAX_PANELS"]

#: Design points drawn in a p-box figure at most (the first ones; the tables hold every point).
MAX_PANELS = 12
#: A quantile axis is logarithmic when its values span more than this factor.
LOG_RANGE = 50.0


def _text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _log(ax, axis: str = "y") -> None:
    """A log scale with labels at the decades only (minor tick labels cost most of a figure's drawing)."""
    getattr(ax, f"set_{axis}scale")("log")
    a = getattr(ax, f"{axis}axis")
    a.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    a.set_minor_locator(NullLocator())
    a.set_minor_formatter(NullFormatter())


def _alt_key(study: Mapping[str, Any], e: int) -> str:
    """The alternatives of epistemic point e in words (its colour group)."""
    alts = [a["name"] for a in study["epistemic_axes"] if a["kind"] != "interval"]
    labels = study["epistemic_points"][e]["labels"]
    return ", ".join(f"{labels[a]}" for a in alts) or "every epistemic point"


def trade(
    views: Sequence[tuple[str, pd.DataFrame, float | None]], study: Mapping[str, Any], *, label: str = "P99"
) -> plt.Figure:
    """One row of panels per view, one column per design axis.

    ``views``: ``(title, quantiles, limit)``: :func:`reentry_mc.stats.study.point_quantiles`
    of one quantity (``estimate``, ``ci_low``, ``ci_high``, ``bound``) and its limit (None:
    no line). In a panel, the design points that differ only in that axis are joined: the
    quantile at the worst epistemic point with its confidence interval (error bar), the
    tolerance bound there (open marker), and the range of the quantile over all the
    epistemic points (shaded bar)."""
    axes_def = study["design_axes"]
    dpoints = study["design_points"]
    ncol = max(1, len(axes_def))
    fig, axs = plt.subplots(
        len(views), ncol, figsize=(5.2 * ncol + 0.6, 3.4 * len(views) + 0.4), squeeze=False, constrained_layout=True
    )
    for row, (title, q, limit) in enumerate(views):
        upper = bool(q.attrs.get("upper", True))
        worst = q.loc[
            q.groupby("design_point")["estimate"].idxmax() if upper else q.groupby("design_point")["estimate"].idxmin()
        ]
        worst = worst.set_index("design_point")
        span = q.groupby("design_point")["estimate"].agg(["min", "max"])
        bound = q.groupby("design_point")["bound"].agg("max" if upper else "min")
        for col in range(ncol):
            ax = axs[row, col]
            groups: dict[tuple[Any, ...], list[int]]
            if not axes_def:
                xs: list[float] = [0]
                groups = {(): [0]}
                ax.set_xticks([0], ["base"])
                name = "design"
            else:
                a = axes_def[col]
                name = a["name"]
                levels = list(a["labels"])
                numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in levels)
                pos = {i: (float(v) if numeric else float(i)) for i, v in enumerate(levels)}
                others = [b["name"] for b in axes_def if b["name"] != name]
                groups = {}
                for dp in dpoints:
                    key = tuple(_text(dp["labels"][o]) for o in others)
                    groups.setdefault(key, []).append(int(dp["index"]))
                ax.set_xticks([pos[i] for i in range(len(levels))], [_text(v) for v in levels])
            for gi, (key, members) in enumerate(groups.items()):
                color = f"C{gi % 10}"
                if axes_def:
                    xv = [pos[list(a["labels"]).index(dpoints[d]["labels"][name])] for d in members]
                    others_txt = ", ".join(f"{o} = {k}" for o, k in zip(others, key))
                else:
                    xv, others_txt = xs, ""
                order = np.argsort(xv)
                x_sorted = np.asarray(xv, dtype=float)[order]
                ds = [members[i] for i in order]
                est = worst.loc[ds, "estimate"].to_numpy(dtype=float)
                lo = worst.loc[ds, "ci_low"].to_numpy(dtype=float)
                hi = worst.loc[ds, "ci_high"].to_numpy(dtype=float)
                dx = (
                    0.0
                    if len(groups) == 1
                    else (gi - (len(groups) - 1) / 2) * 0.04 * (np.ptp(x_sorted) if np.ptp(x_sorted) > 0 else 1)
                )
                xg = x_sorted + dx
                ax.vlines(xg, span.loc[ds, "min"], span.loc[ds, "max"], color=color, alpha=0.25, lw=9)
                yerr = np.vstack([np.where(np.isfinite(lo), est - lo, 0), np.where(np.isfinite(hi), hi - est, 0)])
                ax.errorbar(xg, est, yerr=yerr, color=color, marker="o", ms=5, capsize=3, label=others_txt or None)
                ax.plot(xg, bound.loc[ds].to_numpy(dtype=float), ls="none", marker="D", mfc="none", color=color, ms=6)
            if limit is not None:
                ax.axhline(limit, color="crimson", ls="--", lw=1.2)
                ax.annotate(
                    "limit",
                    (1.0, limit),
                    xycoords=("axes fraction", "data"),
                    ha="right",
                    va="bottom",
                    color="crimson",
                    fontsize=8,
                )
            finite = q[["estimate"]].to_numpy(dtype=float)
            finite = finite[np.isfinite(finite)]
            if finite.size and finite.min() > 0 and finite.max() / finite.min() > LOG_RANGE:
                _log(ax)
            ax.set_xlabel(name)
            ax.set_ylabel(f"{label} of {title}")
            ax.grid(alpha=0.3)
            if row == 0 and any(k for k in groups):
                ax.legend(fontsize=7, loc="best")
    fig.suptitle(
        f"{label} at the worst epistemic point (dot, its 95 % interval), the tolerance bound there (diamond), and the "
        "range over all epistemic points (bar)",
        fontsize=9,
    )
    return fig


def pbox(
    boxes: Mapping[int, pd.DataFrame],
    study: Mapping[str, Any],
    *,
    title: str,
    limit: Sequence[float] = (),
    coverage: float = 0.99,
    upper: bool = True,
) -> plt.Figure:
    """Small multiples, one panel per design point (at most :data:`MAX_PANELS`): the
    empirical CDFs of every epistemic point (``boxes[d]``: :func:`reentry_mc.stats.study.pbox`;
    thin, one colour per combination of alternatives), their envelopes (thick), the limit(s)
    and the coverage. For an upper limit the panels show the exceedance 1 - F on a log
    scale (the tail the requirement judges), for a lower one F."""
    ds = sorted(boxes)[:MAX_PANELS]
    ncol = min(3, len(ds))
    nrow = math.ceil(len(ds) / ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.3 * nrow + 0.5), squeeze=False, constrained_layout=True)
    colors: dict[str, str] = {}
    for k, d in enumerate(ds):
        ax = axs[k // ncol, k % ncol]
        b = boxes[d]
        x = b["x"].to_numpy()
        n_e = [c for c in b.columns if c.startswith("F_")]
        for c in n_e:
            g = _alt_key(study, int(c[2:]))
            color = colors.setdefault(g, f"C{len(colors) % 10}")
            y = 1.0 - b[c].to_numpy() if upper else b[c].to_numpy()
            ax.step(x, y, where="post", color=color, lw=0.7, alpha=0.6)
        lo = 1.0 - b["upper"].to_numpy() if upper else b["lower"].to_numpy()
        hi = 1.0 - b["lower"].to_numpy() if upper else b["upper"].to_numpy()
        ax.step(x, lo, where="post", color="k", lw=1.8)
        ax.step(x, hi, where="post", color="k", lw=1.8)
        tail = 1.0 - coverage
        ax.axhline(tail, color="0.4", ls=":", lw=1)
        for lim in limit:
            ax.axvline(lim, color="crimson", ls="--", lw=1.2)
        _log(ax)
        ax.set_ylim(0.5 / max(1, int(b.attrs.get("n", 1))), 1.05)
        ax.set_xlabel(title)
        ax.set_ylabel("P(X > x)" if upper else "P(X <= x)")
        labels = labels_of(study, "design", d)
        ax.set_title(f"design point {d}: " + ", ".join(f"{a} = {_text(v)}" for a, v in labels.items()), fontsize=8)
        ax.grid(alpha=0.3)
    for k in range(len(ds), nrow * ncol):
        axs[k // ncol, k % ncol].axis("off")
    handles = [plt.Line2D([], [], color=c, lw=1) for c in colors.values()] + [
        plt.Line2D([], [], color="k", lw=1.8),
        plt.Line2D([], [], color="crimson", ls="--"),
        plt.Line2D([], [], color="0.4", ls=":"),
    ]
    names = list(colors) + ["envelopes (p-box)", "limit", f"1 - coverage = {1 - coverage:.3g}"]
    fig.legend(handles, names, loc="outside lower center", ncol=min(6, len(names)), fontsize=8)
    return fig


def posterior_pbox(
    box: pd.DataFrame,
    study: Mapping[str, Any],
    *,
    title: str,
    limit: Sequence[float] = (),
    coverage: float = 0.99,
    upper: bool = True,
) -> plt.Figure:
    """One design point's p-box before and after a calibration (``box``:
    :func:`reentry_mc.stats.calibration.posterior_pbox`): the empirical distribution of every
    epistemic point (thin grey), the envelopes over all of them (thin black: the study's
    p-box), over the credible set only (thick blue) and the posterior-weighted distribution
    (the prediction for the next flight, orange); the limit(s) and the coverage. An upper
    limit shows the exceedance 1 - F on a log scale, a lower one F."""
    fig, ax = plt.subplots(figsize=(7.2, 4.0), constrained_layout=True)
    x = box["x"].to_numpy()

    def shown(c: str) -> np.ndarray:
        y = box[c].to_numpy()
        return 1.0 - y if upper else y

    for c in (c for c in box.columns if c.startswith("F_")):
        ax.step(x, shown(c), where="post", color="0.7", lw=0.6, alpha=0.7)
    for lo, hi, color, lw in (("lower", "upper", "k", 1.0), ("credible_lower", "credible_upper", "C0", 2.2)):
        ax.step(x, shown(lo), where="post", color=color, lw=lw)
        ax.step(x, shown(hi), where="post", color=color, lw=lw)
    ax.step(x, shown("posterior_cdf"), where="post", color="C1", lw=1.8)
    ax.axhline(1.0 - coverage, color="0.4", ls=":", lw=1)
    for lim in limit:
        ax.axvline(lim, color="crimson", ls="--", lw=1.2)
    if upper:
        _log(ax)
        n = max(1, int(box.attrs.get("n", len(x))))
        ax.set_ylim(0.5 / n, 1.05)
    ax.set_xlabel(title)
    ax.set_ylabel("P(X > x)" if upper else "P(X <= x)")
    d = int(box.attrs.get("design_point", 0))
    labels = labels_of(study, "design", d)
    ax.set_title(f"design point {d}: " + ", ".join(f"{a} = {_text(v)}" for a, v in labels.items()), fontsize=9)
    ax.grid(alpha=0.3)
    handles = [
        plt.Line2D([], [], color="0.7", lw=1),
        plt.Line2D([], [], color="k", lw=1),
        plt.Line2D([], [], color="C0", lw=2.2),
        plt.Line2D([], [], color="C1", lw=1.8),
        plt.Line2D([], [], color="crimson", ls="--"),
        plt.Line2D([], [], color="0.4", ls=":"),
    ]
    names = [
        "each epistemic point",
        "envelopes over all points (the study's p-box)",
        "envelopes over the credible set",
        "posterior-weighted (the next flight)",
        "limit",
        f"1 - coverage = {1 - coverage:.3g}",
    ]
    fig.legend(handles, names, loc="outside right center", fontsize=8)
    return fig


def drivers(quantiles: pd.DataFrame, study: Mapping[str, Any], *, title: str, label: str = "P99") -> plt.Figure | None:
    """The quantile at every point against each interval axis of the epistemic points, one
    colour per combination of alternatives, one line per design point (None without an
    interval axis)."""
    ivals = [a for a in study["epistemic_axes"] if a["kind"] == "interval"]
    if not ivals:
        return None
    pts = study["epistemic_points"]
    fig, axs = plt.subplots(1, len(ivals), figsize=(5.2 * len(ivals), 3.6), squeeze=False, constrained_layout=True)
    colors: dict[str, str] = {}
    for j, a in enumerate(ivals):
        ax = axs[0, j]
        for _d, g in quantiles.groupby("design_point", sort=True):
            groups: dict[str, list[tuple[float, float]]] = {}
            for e, y in zip(g["epistemic_point"], g["estimate"]):
                groups.setdefault(_alt_key(study, int(e)), []).append(
                    (float(pts[int(e)]["labels"][a["name"]]), float(y))
                )
            for key, xy in groups.items():
                color = colors.setdefault(key, f"C{len(colors) % 10}")
                xy.sort()
                ax.plot([p[0] for p in xy], [p[1] for p in xy], color=color, marker="o", ms=3, lw=0.8, alpha=0.7)
        ax.set_xlabel(f"{a['name']} ({a['keys'][0]})")
        ax.set_ylabel(f"{label} of {title}")
        ax.grid(alpha=0.3)
        finite = quantiles["estimate"].to_numpy(dtype=float)
        finite = finite[np.isfinite(finite)]
        if finite.size and finite.min() > 0 and finite.max() / finite.min() > LOG_RANGE:
            _log(ax)
    axs[0, 0].legend([plt.Line2D([], [], color=c) for c in colors.values()], list(colors), fontsize=8)
    fig.suptitle(f"{label} at each epistemic point (one line per design point)", fontsize=9)
    return fig
