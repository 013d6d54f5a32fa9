"""The paper's figures, as functions that draw given data and return matplotlib Figures
(what each lost figure held: docs/model.md section 8).

- :func:`coefficient_figures`: the paper's Figs. 3-6 and 8 (C_A, C_N, C_m, x_cp, C_mq) from
  the tables of :func:`reentry_mc.aero.coefficient_tables`;
- :func:`trajectory_figure`: Fig. 2 (dynamic pressure, speed, altitude);
- :func:`rate_histories`: Fig. 16 (roll, pitch and yaw rates against time).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

__all__ = ["coefficient_figures", "coinciding_groups", "trajectory_figure", "rate_histories"]

#: Curves closer than this fraction of a figure's range of values are drawn as one: at
#: the figures' 4.5 in height they differ by less than a pixel.
COINCIDE_RELATIVE = 1e-3

_LABELS = {
    "C_A": ("Axial force coefficient (Fig. 3)", "C_A"),
    "C_N": ("Normal force coefficient (Fig. 4)", "C_N"),
    "C_m": ("Pitching moment about the c.g. (Fig. 5)", "C_m"),
    "x_cp_m": ("Center of pressure (Fig. 6)", "x_cp from the nose, m"),
    "C_mq": ("Pitch damping coefficient (Fig. 8)", "C_mq"),
}


def coinciding_groups(table: pd.DataFrame, relative: float = COINCIDE_RELATIVE) -> list[list[str]]:
    """The columns of ``table`` in runs of neighbours whose curves coincide: each column
    joins the run before it when it differs from the run's first column by less than
    ``relative`` times the range of the whole table (NaN where both are NaN)."""
    values = table.to_numpy(dtype=float)
    finite = values[np.isfinite(values)]
    scale = float(np.ptp(finite)) if finite.size else 0.0
    groups: list[list[str]] = []
    first = None
    for k, col in enumerate(table.columns):
        y = values[:, k]
        if first is not None:
            a = values[:, first]
            same_nan = np.isnan(a) == np.isnan(y)
            both = ~np.isnan(a) & ~np.isnan(y)
            if same_nan.all() and (np.abs(a[both] - y[both]) <= relative * scale).all():
                groups[-1].append(col)
                continue
        groups.append([col])
        first = k
    return groups


def _group_label(cols: list[str]) -> str:
    """'M 0.2-0.8' for the columns M=0.2 ... M=0.8, 'M 1.2' for one."""
    names = [c[2:] if c.startswith("M=") else c for c in cols]
    return f"M {names[0]}" if len(names) == 1 else f"M {names[0]}-{names[-1]}"


def coefficient_figures(
    tables: dict[str, pd.DataFrame], x_cg_trim_m: float | None = None, length_m: float | None = None
) -> dict[str, plt.Figure]:
    """One Figure per coefficient table of :func:`reentry_mc.aero.coefficient_tables`: a
    curve per Mach number, neighbours whose curves coincide drawn once with one legend
    entry (:func:`coinciding_groups`: "M 0.1-10"), the legend beside the axes; the x_cp
    figure marks the c.g. for trim at 90 deg (``x_cg_trim_m``) over the body length."""
    figs = {}
    for name, t in tables.items():
        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        for k, cols in enumerate(coinciding_groups(t)):
            ax.plot(t.index, t[cols[0]].to_numpy(), color=f"C{k % 10}", label=_group_label(cols))
        title, ylabel = _LABELS[name]
        if name == "x_cp_m":
            if x_cg_trim_m is not None:
                ax.axhline(x_cg_trim_m, color="k", ls="--", lw=1, label="c.g. for trim at 90 deg")
            if length_m is not None:
                ax.set_ylim(0, length_m)
        ax.set_title(title)
        ax.set_xlabel("angle of attack, deg")
        ax.set_ylabel(ylabel)
        ax.set_xlim(0, 180)
        ax.grid(True, alpha=0.3)
        fig.legend(loc="outside right upper", fontsize=8, frameon=False)
        figs[name] = fig
    return figs


def trajectory_figure(tr: pd.DataFrame) -> plt.Figure:
    """Fig. 2: dynamic pressure, speed and altitude histories of a trajectory DataFrame."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    axes[0].plot(tr.t_s, tr.qbar_pa / 1000.0)
    axes[0].set_ylabel("dynamic pressure, kPa")
    axes[1].plot(tr.t_s, tr.speed_m_s)
    axes[1].set_ylabel("speed, m/s")
    axes[2].plot(tr.t_s, tr.altitude_m / 1000.0)
    axes[2].set_ylabel("altitude, km")
    axes[2].set_xlabel("time, s")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].set_title("Re-entry trajectory (Fig. 2)")
    fig.tight_layout()
    return fig


def rate_histories(history: pd.DataFrame, title: str = "Vehicle roll, pitch and yaw rates (Fig. 16)") -> plt.Figure:
    """Fig. 16: p, q, r (deg/s) against time from a history DataFrame of :func:`run_nominal`."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
    for ax, col, lab in zip(axes, ("p_dps", "q_dps", "r_dps"), ("roll rate p", "pitch rate q", "yaw rate r")):
        ax.plot(history.t_s, history[col], lw=1)
        ax.set_ylabel(f"{lab}, deg/s")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time, s")
    axes[0].set_title(title)
    fig.tight_layout()
    return fig
