"""Regenerate the paper's figures for the reconstructed vehicle into docs/figures/.

    python scripts/make_figures.py [--out docs/figures]     # about 10 s on two cores

- fig02_trajectory.png: Fig. 2, dynamic pressure, speed and altitude;
- fig03_axial_force.png ... fig06_center_of_pressure.png, fig08_pitch_damping.png: Figs. 3-6 and 8;
- fig16_rates.png: Fig. 16, the nominal roll, pitch and yaw rates (events marked);
- fig16b_yaw_rate_side_force_models.png: the worst-case yaw rate with the paper-calibrated
  and the physical side-force model (docs/paper_vehicle.md);
- fig17_spin_extension_vs_cg_offset.png: Fig. 17, spin extension by the roll device;
- fig17b_peak_spin_at_maxq_vs_cg_offset.png: the peak spin rate in the max-q region (R9);
- fig18_spin_duration_vs_initial_spin.png: Fig. 18, spin duration against the initial spin rate.
"""

from __future__ import annotations

import argparse
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import reentry_mc as rm  # noqa: E402
from reentry_mc import plots  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.join(HERE, os.pardir, "docs", "figures")
COEFFICIENT_FILES = {
    "C_A": "fig03_axial_force.png",
    "C_N": "fig04_normal_force.png",
    "C_m": "fig05_pitching_moment.png",
    "x_cp_m": "fig06_center_of_pressure.png",
    "C_mq": "fig08_pitch_damping.png",
}
NO_HISTORY = 10**7


def _save(fig, out: str, name: str) -> None:
    path = os.path.join(out, name)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(os.path.relpath(path))


def _summary(v, **kw):
    return rm.run_nominal(v, history_every=NO_HISTORY, **kw).summary


def _mark_events(fig, res) -> None:
    s, d = res.summary, res.deployment
    events = [
        (s["t_spin_stop_s"], "spin stop"),
        (s["t_maxq_s"], "max q"),
        (s["t_subsonic_s"], "M = 1"),
        (d["t_deploy_s"], "deployment"),
    ]
    for ax in fig.axes:
        for t, _ in events:
            ax.axvline(t, color="0.5", ls=":", lw=0.8)
    top = fig.axes[0]
    for t, label in events:
        top.annotate(label, (t, 1.0), xycoords=("data", "axes fraction"), rotation=90, fontsize=7, va="top", ha="right")


def figures(out: str) -> None:
    os.makedirs(out, exist_ok=True)
    v = rm.Vehicle.paper()
    dev = v.replace(aero={"roll_device": True})
    nom = rm.run_nominal(v)

    # Fig. 2 and Figs. 3-6, 8
    fig = plots.trajectory_figure(nom.trajectory[nom.trajectory.t_s <= nom.deployment["t_deploy_s"] + 20])
    for ax in fig.axes:
        ax.axvline(nom.deployment["t_deploy_s"], color="0.5", ls=":", lw=0.8)
    _save(fig, out, "fig02_trajectory.png")
    d = v.derived
    for name, fig in plots.coefficient_figures(
        rm.aero.coefficient_tables(v), x_cg_trim_m=d["x_cg_trim_m"], length_m=d["length_m"]
    ).items():
        _save(fig, out, COEFFICIENT_FILES[name])

    # Fig. 16
    fig = plots.rate_histories(nom.history)
    _mark_events(fig, nom)
    _save(fig, out, "fig16_rates.png")

    # the side-force model's weight on the deployment yaw rate
    fig, ax = plt.subplots(figsize=(7, 4))
    models = [
        ("paper-calibrated: cylinder_cs_vs_re_paper, fade M 0.40-1.00", v),
        (
            "physical: cylinder_cs_vs_re_smooth, fade M 0.40-0.50",
            v.replace(aero={"side_force_table": "cylinder_cs_vs_re_smooth", "side_force_fade_mach": [0.40, 0.50]}),
        ),
    ]
    for label, vv in models:
        h = rm.run_nominal(vv).history
        ax.plot(h.t_s, h.r_dps, label=label)
    ax.axvline(nom.deployment["t_deploy_s"], color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("time, s")
    ax.set_ylabel("yaw rate r, deg/s")
    ax.set_title("Worst-case flat spin: side-force model")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, out, "fig16b_yaw_rate_side_force_models.png")

    # Fig. 17 (and the peak spin rate of R9)
    dz_cm = np.round(np.arange(0.0, 2.001, 0.05), 3)
    # a 0.01 s step for the peak rates (docs/convergence.md); the spin stop is converged either way
    s_off = [_summary(v, dt_s=0.01, cg_dz_m=dz / 100) for dz in dz_cm]
    s_on = [_summary(dev, dt_s=0.01, cg_dz_m=dz / 100) for dz in dz_cm]
    t_off = np.array([s["t_spin_stop_s"] for s in s_off])
    t_on = np.array([s["t_spin_stop_s"] for s in s_on])
    tr = nom.trajectory
    win = tr.t_s[tr.qbar_pa >= 0.8 * tr.qbar_pa.max()]
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6.5))
    a1.plot(dz_cm, t_off, "o-", ms=3, label="without roll device")
    a1.plot(dz_cm, t_on, "s-", ms=3, label="with roll device (no point where the spin never stops)")
    a1.axhline(nom.summary["t_maxq_s"], color="k", lw=1, label="max dynamic pressure")
    a1.axhspan(win.min(), win.max(), color="0.85", label="qbar > 80 % of its peak")
    a1.axvline(v.config["cg"]["dz_m"] * 100, color="0.5", ls=":", lw=0.8)
    a1.set_ylabel("spin stop time, s")
    a1.legend(fontsize=7)
    a1.set_title("Axial spin extension by the roll device (Fig. 17)")
    a2.plot(dz_cm, t_on - t_off, "o-", ms=3)
    a2.axvline(v.config["cg"]["dz_m"] * 100, color="0.5", ls=":", lw=0.8)
    a2.set_xlabel("radial c.g. offset, cm")
    a2.set_ylabel("spin extension, s")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    _save(fig, out, "fig17_spin_extension_vs_cg_offset.png")

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(dz_cm, [s["p_peak_maxq_dps"] for s in s_on], "s-", ms=3, label="with roll device")
    ax.plot(dz_cm, [s["p_peak_maxq_dps"] for s in s_off], "o-", ms=3, label="without roll device")
    ax.axvline(1.0, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("radial c.g. offset, cm")
    ax.set_ylabel("peak |p| while qbar > 80 % of peak, deg/s")
    ax.set_title("Maximum spin rate in the max-q region (paper R9)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, out, "fig17b_peak_spin_at_maxq_vs_cg_offset.png")

    # Fig. 18
    t_entry = v.config["entry"]["time_s"]
    p0 = np.arange(15, 181, 5)
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, vv, mk in (("without roll device", v, "o-"), ("with roll device", dev, "s-")):
        dur = [_summary(vv, p0_rad_s=math.radians(p))["t_spin_stop_s"] - t_entry for p in p0]
        ax.plot(p0, dur, mk, ms=3, label=label)
    ax.axvline(90, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("initial spin rate, deg/s")
    ax.set_ylabel(f"spin duration from 91 km (t = {t_entry:g} s), s")
    ax.set_title("Effect of initial spin rate (Fig. 18)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, out, "fig18_spin_duration_vs_initial_spin.png")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DEFAULT_OUT, help="output folder (default docs/figures)")
    figures(os.path.normpath(ap.parse_args().out))


if __name__ == "__main__":
    main()
