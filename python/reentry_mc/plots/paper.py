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
import pandas as pd  # noqa: E402

__all__ = ["coefficient_figures", "trajectory_figure", "rate_histories"]

_LABELS = {
    "C_A": ("Axial force coefficient (Fig. 3)", "C_A"),
    "C_N": ("Normal force coefficient (Fig. 4)", "C_N"),
    "C_m": ("Pitching moment about the c.g. (Fig. 5)", "C_m"),
    "x_cp_m": ("Center of pressure (Fig. 6)", "x_cp from the nose, m"),
    "C_mq": ("Pitch damping coefficient (Fig. 8)", "C_mq"),
}


def coefficient_figures(
    tables: dict[str, pd.DataFrame], x_cg_trim_m: float | None = None, length_m: float | None = None
) -> dict[str, plt.Figure]:
    """One Figure per coefficient table of :func:`reentry_mc.aero.coefficient_tables`; the
    x_cp figure marks the c.g. for trim at 90 deg (``x_cg_trim_m``) over the body length."""
    figs = {}
    for name, t in tables.items():
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for col in t.columns:
            y = t[col].to_numpy()
            ax.plot(t.index, y, label=col)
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
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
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
