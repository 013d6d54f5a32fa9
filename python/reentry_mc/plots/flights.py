"""The figure of one flight against the prediction of a run (docs/flights.md), drawn from the
table of :func:`reentry_mc.stats.compare.compare`.

:func:`flight_comparison`: for |p|, the transverse rate and the total rate against the time
to deployment, the run's band of its kept histories (with its median), the flight, the
intervals where the flight leaves the band, and at the deployment (0) the run's band of
all its samples with the flight's value. With an altitude in the flight, its altitude
labels the top axis. Without kept histories the figure says how to get them.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["flight_comparison", "PANELS"]

#: The panels: (quantity, label).
PANELS = (
    ("abs_p_dps", "|p| (spin), deg/s"),
    ("transverse_dps", "transverse sqrt(q²+r²), deg/s"),
    ("omega_dps", "total rate, deg/s"),
)
#: Offset of the run's deployment band from 0, as a fraction of the time axis's span.
RUN_MARKER_OFFSET = 0.012
#: Altitude steps tried for the top axis's labels, m (the first giving at most 8 labels).
_ALTITUDE_STEPS_M = (1000.0, 2000.0, 5000.0, 10000.0, 20000.0)


def _altitude_axis(ax, rates: pd.DataFrame) -> None:
    """Label the top of ``ax`` with the flight's altitude at its first pass through round values."""
    t = rates["t_to_deploy_s"].to_numpy()
    # the run's band at deployment is drawn just right of 0, beside the flight's value at 0
    dx = RUN_MARKER_OFFSET * (float(t.max() - t.min()) if t.size else 1.0)
    h = np.minimum.accumulate(rates["altitude_m"].to_numpy())  # first passage on the way down
    lo, hi = float(h[-1]), float(h[0])
    step = next((s for s in _ALTITUDE_STEPS_M if (hi - lo) / s <= 8), _ALTITUDE_STEPS_M[-1])
    levels = np.arange(np.ceil(lo / step) * step, hi + 1e-9, step)
    if levels.size == 0:
        return
    ticks = [float(t[np.argmax(h <= z)]) for z in levels]
    top = ax.secondary_xaxis("top")
    top.set_xticks(ticks)
    top.set_xticklabels([f"{z / 1000:g}" for z in levels], fontsize=7)
    top.set_xlabel("flight's altitude, km", fontsize=8)


def flight_comparison(table: pd.DataFrame) -> plt.Figure:
    """The flight against the run (module documentation); ``table`` is
    :func:`reentry_mc.stats.compare.compare`'s result (its attrs hold the bands, the flight's
    rates and the exits)."""
    at = table.attrs
    bands = at.get("bands")
    rates = at["flight_rates"]
    exits = at.get("exits")
    lo, hi = at.get("band", (0.5, 99.5))
    hist = at.get("histories", {}) or {}
    rows = table.set_index("quantity")
    fig, axes = plt.subplots(len(PANELS), 1, sharex=True, figsize=(9.5, 8.0))
    t = rates["t_to_deploy_s"].to_numpy()
    # the run's band at deployment is drawn just right of 0, beside the flight's value at 0
    dx = RUN_MARKER_OFFSET * (float(t.max() - t.min()) if t.size else 1.0)
    for k, (ax, (q, label)) in enumerate(zip(axes, PANELS)):
        if bands is not None:
            ax.fill_between(
                bands["t_to_deploy_s"],
                bands[f"{q}_lo"],
                bands[f"{q}_hi"],
                color="C0",
                alpha=0.25,
                lw=0,
                label=f"run: P{lo:g}-P{hi:g} of {hist.get('samples', 0)} kept histories",
            )
            ax.plot(bands["t_to_deploy_s"], bands[f"{q}_median"], color="C0", lw=0.8, label="run: median")
        ax.plot(t, rates[q], color="k", lw=0.8, label="flight")
        if exits is not None and len(exits):
            mine = exits[exits["quantity"] == q]
            for j, (_, e) in enumerate(mine.iterrows()):
                ax.axvspan(
                    e["start_to_deploy_s"],
                    max(e["end_to_deploy_s"], e["start_to_deploy_s"] + 0.2),
                    color="C3",
                    alpha=0.25,
                    lw=0,
                    label="flight outside the band" if j == 0 else None,
                )
        if q in rows.index:
            r = rows.loc[q]
            ax.errorbar(
                [dx],
                [r["run_p50"]],
                yerr=[[r["run_p50"] - r["band_lo"]], [r["band_hi"] - r["run_p50"]]],
                fmt="s",
                color="C1",
                ms=4,
                capsize=4,
                label=f"run at deployment (beside 0): P50, P{lo:g}-P{hi:g} ({int(r['n'])} samples)",
            )
            inside = bool(r["inside"])
            ax.plot(
                [0.0],
                [r["flight"]],
                "D",
                color="k" if inside else "C3",
                ms=5,
                zorder=5,
                label="flight at deployment (its percentile beside it)",
            )
            ax.annotate(
                f"P{r['percentile']:.1f}" + ("" if inside else ", OUTSIDE"),
                (0.0, r["flight"]),
                xytext=(-7, 5),
                textcoords="offset points",
                ha="right",
                fontsize=7.5,
                color="k" if inside else "C3",
            )
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=6.5, loc="best")
        if k == 0 and "altitude_m" in rates.columns and len(rates) > 1:
            _altitude_axis(ax, rates)
    axes[-1].set_xlabel("time to parachute deployment, s (each run sample at its own deployment at 0)")
    name = lambda p: os.path.basename(str(p).rstrip("/\\"))  # noqa: E731
    title = f"Flight {name(at.get('flight', ''))} against run {name(at.get('run', ''))} ({at.get('model', '')} model)"
    if bands is None:
        axes[0].text(
            0.5,
            0.5,
            "no histories: " + str(hist.get("hint", "")).replace("; ", ";\n"),
            transform=axes[0].transAxes,
            ha="center",
            va="center",
            fontsize=7.5,
            wrap=True,
            bbox={"boxstyle": "round", "fc": "lightyellow", "ec": "0.6"},
        )
    fig.suptitle(title, fontsize=9.5)
    fig.tight_layout()
    return fig
