"""The paper's results R1-R9 (docs/model.md section 8; docs/reproduction.md) and the
verification of the integrator, the deployment event and the step size.

Every expected value is the paper's reported number with its tolerance, a closed
form (angular momentum about the velocity axis, the pressure-switch altitude), or an
independent integration (scipy DOP853 of the same equations and moment model); none
is a value printed by the code. Each test can fail.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import spearmanr

import reentry_mc as rm

PAPER = rm.Vehicle.paper()
DEVICE = PAPER.replace(aero={"roll_device": True})
IX = PAPER.config["mass"]["ix_kg_m2"]
IY = PAPER.config["mass"]["iy_kg_m2"]
NO_HISTORY = 10**7  # history_every beyond the run length: initial and final states only


def summary(v: rm.Vehicle, **kw) -> dict:
    return rm.run_nominal(v, history_every=NO_HISTORY, **kw).summary


@pytest.fixture(scope="module")
def nominal():
    return rm.run_nominal(PAPER)


@pytest.fixture(scope="module")
def maxq_window(nominal):
    """Times where qbar >= 80 % of its peak (the 'maximum dynamic pressure region')."""
    tr = nominal.trajectory
    t = tr.t_s[tr.qbar_pa >= 0.8 * tr.qbar_pa.max()]
    return float(t.min()), float(t.max())


def window(h, t0, t1):
    return h[(h.t_s >= t0) & (h.t_s <= t1)]


# ----------------------------------------------------------------------------- R1-R6


def test_r1_pitch_deviation_damps_out_once_reentry_starts(nominal):
    h, tr = nominal.history, nominal.trajectory
    assert h.theta_deg.iloc[0] == pytest.approx(-20.0)
    qmax = tr.qbar_pa.max()
    t10 = float(tr.t_s[tr.qbar_pa >= 0.1 * qmax].iloc[0])  # re-entry well under way
    tmaxq = nominal.summary["t_maxq_s"]
    assert tmaxq - t10 > 8.0
    # from a -20 deg deviation to less than a fifth of it once qbar reaches 10 % of its peak ...
    assert window(h, t10, tmaxq).theta_deg.abs().max() < 4.0
    # ... to about 1 deg at the peak and a small fraction of a degree when subsonic
    assert window(h, tmaxq, tmaxq + 10).theta_deg.abs().max() < 1.5
    assert window(h, nominal.summary["t_subsonic_s"], 700).theta_deg.abs().max() < 0.5


def test_r2_slow_gyroscopic_yaw_before_qbar_builds(nominal):
    # The restoring moment acts about axes normal to the velocity, so the angular
    # momentum about the velocity (inertial z) is conserved while the pitch deviation
    # damps: -Ix p sin(theta) + Iy r cos(theta) = const. From theta = -20 deg, r = 0 to
    # theta ~ 0 this leaves a slow yaw r = Ix p0 sin(20 deg) / Iy (about 4.1 deg/s).
    p0 = math.radians(PAPER.config["initial"]["p_dps"])
    r_expected = math.degrees(IX * p0 * math.sin(math.radians(20.0)) / IY)
    w = window(nominal.history, 530.0, 545.0)
    assert w.r_dps.mean() == pytest.approx(r_expected, rel=0.15)
    assert w.r_dps.min() > 0.5 * r_expected and w.r_dps.max() < 1.5 * r_expected
    # slow: tens of degrees of heading over the 15 s, against 1350 deg of spin at 90 deg/s
    dpsi = w.psi_deg.iloc[-1] - w.psi_deg.iloc[0]
    assert 0.5 * 15 * r_expected < dpsi < 1.5 * 15 * r_expected
    # before any air (qbar < 10 Pa) the rates stay near the torque-free values
    early = nominal.history[nominal.history.qbar_pa < 10.0]
    assert early.p_dps.between(89.0, 91.0).all() and early[["q_dps", "r_dps"]].abs().max().max() < 1.0


def test_r3_spin_stops_abruptly_near_540_s_then_roll_oscillations_damp(nominal):
    s, h = nominal.summary, nominal.history
    t_stop = s["t_spin_stop_s"]
    assert t_stop == pytest.approx(540.0, abs=10.0)
    assert t_stop < s["t_maxq_s"]  # R7 first half: before maximum dynamic pressure
    # abrupt: still spinning near 90 deg/s (cycle mean) 10 s before the stop
    assert window(h, t_stop - 12, t_stop - 8).p_dps.mean() > 70.0
    # turns into roll oscillations (p changes sign repeatedly) ...
    osc = window(h, t_stop, s["t_maxq_s"] + 5).p_dps.to_numpy()
    assert np.count_nonzero(np.diff(np.sign(osc)) != 0) >= 4
    # ... which damp out on leaving the maximum dynamic pressure region
    assert window(h, s["t_subsonic_s"] - 5, 700).p_dps.abs().max() < 1.0


def test_r4_subsonic_near_565_s(nominal):
    assert nominal.summary["t_subsonic_s"] == pytest.approx(565.0, abs=7.0)
    tr = nominal.trajectory
    assert np.interp(nominal.summary["t_subsonic_s"], tr.t_s, tr.mach) == pytest.approx(1.0, abs=1e-3)


def test_r5_deployment_at_15_kft_near_640_s(nominal):
    d = nominal.deployment
    assert d["status"] == "ok"
    assert d["t_deploy_s"] == pytest.approx(640.0, abs=7.0)
    assert d["altitude_deploy_m"] == pytest.approx(15000 * 0.3048, abs=2.0)  # the standard-atmosphere switch


def test_r6_flat_spin_60_dps_at_deployment_no_axial_spin_pitch_stable(nominal):
    d = nominal.deployment
    assert d["r_deploy_dps"] == pytest.approx(60.0, abs=9.0)
    assert abs(d["p_deploy_dps"]) < 5.0
    assert abs(d["theta_deploy_deg"]) < 3.0
    # the flat spin is the subsonic side force's: none with symmetric flow
    sym = rm.run_nominal(PAPER, separation_side=0, history_every=NO_HISTORY).deployment
    assert abs(sym["r_deploy_dps"]) < 1.0


# ----------------------------------------------------------------------------- R7-R9


def test_r7_roll_device_extends_spin_past_maxq_and_less_so_for_larger_offsets():
    s0, s1 = summary(PAPER), summary(DEVICE)
    assert s0["t_spin_stop_s"] < s0["t_maxq_s"] < s1["t_spin_stop_s"]
    dz_cm = np.round(np.arange(0.2, 1.501, 0.1), 2)
    ext = np.array(
        [
            summary(DEVICE, cg_dz_m=dz / 100)["t_spin_stop_s"] - summary(PAPER, cg_dz_m=dz / 100)["t_spin_stop_s"]
            for dz in dz_cm
        ]
    )
    assert np.isfinite(ext).all() and (ext > 0).all()
    # Fig. 17: the extension shrinks as the offset grows (a staircase: one revolution
    # fewer at a time, so the trend, not every step, is monotonic)
    assert spearmanr(dz_cm, ext).statistic < -0.8
    assert ext[dz_cm <= 0.5].mean() > 2.0 * ext[dz_cm >= 1.2].mean()


def test_r8_spin_duration_grows_with_initial_rate_and_levels_off_near_90_dps():
    # Fig. 18. The spin ends when the vehicle is captured in the roll well of the c.g.
    # offset and the fairing, a discrete event (one turn more or less), so the duration
    # scatters by about +-1.5 s around its trend: the test is on the trend.
    t_entry = PAPER.config["entry"]["time_s"]
    p0 = np.arange(30, 151, 5)
    dur = np.array([summary(PAPER, p0_rad_s=math.radians(p))["t_spin_stop_s"] - t_entry for p in p0])
    lo, hi = p0 <= 90, p0 >= 90
    slope_lo = np.polyfit(p0[lo], dur[lo], 1)[0]
    slope_hi = np.polyfit(p0[hi], dur[hi], 1)[0]
    assert slope_lo > 0.05  # s per deg/s
    assert slope_hi < 0.3 * slope_lo
    assert dur[hi].mean() - dur[p0 <= 60].mean() > 3.0
    # the roll device lengthens the spin whatever the initial rate
    dev = np.array([summary(DEVICE, p0_rad_s=math.radians(p))["t_spin_stop_s"] - t_entry for p in p0[::3]])
    assert (dev > dur[::3]).all()


def test_r9_cg_closer_to_center_lowers_peak_spin_rate_at_maxq(maxq_window):
    # With the device, while the spin lasts into the max-q region (offsets up to about
    # 0.6 cm), the c.g. pendulum modulates p within each turn and the peak spin rate
    # there grows with the offset: a c.g. closer to the center lowers it.
    dz_cm = [0.0, 0.1, 0.2, 0.3, 0.36, 0.5]
    peak = [summary(DEVICE, dt_s=0.01, cg_dz_m=dz / 100)["p_peak_maxq_dps"] for dz in dz_cm]
    assert (np.diff(peak) > 0).all()
    # Not reproduced: the paper's 1.0 cm bound. Beyond about 0.6 cm the spin is
    # captured before the max-q region ends and the peak there falls again.
    t_end = maxq_window[1]
    for dz in (1.0, 1.25, 1.5):
        s = summary(DEVICE, dt_s=0.01, cg_dz_m=dz / 100)
        assert s["t_spin_stop_s"] < t_end and s["p_peak_maxq_dps"] < peak[-1]


# ----------------------------------------------------------------------------- verification


def reference_solution(v: rm.Vehicle, side: float = 1.0, **overrides):
    """Integrate docs/model.md section 7 with scipy DOP853 (rtol 1e-10) and the binding's
    direct moment model, the flight condition between the trajectory's nodes (the vehicle's
    own node spacing) as the default scheme defines it: the cubic through the four nodes
    around t (the first or last four at the ends; Lagrange weights written out here).
    Integrated node interval by node interval (the interpolated condition has a kink at
    each node). Returns (deployment time from ln p, state at it in deg and deg/s, first
    zero of p)."""
    cols = dict(rm._core.nominal_sample(v.core))
    cols.update(overrides)
    cols["separation_side"] = float(side)
    tr = rm.trajectory(v, dt_s=v.core.default_steps()[1])
    t = tr.t_s.to_numpy()
    cond = tr[["speed_m_s", "qbar_pa", "mach", "reynolds_per_m"]].to_numpy()
    pres, p_sw = tr.pressure_pa.to_numpy(), rm._core.deployment_pressure_pa()
    k = int(np.argmax(pres >= p_sw))
    t_dep = t[k - 1] + (math.log(p_sw) - math.log(pres[k - 1])) / (math.log(pres[k]) - math.log(pres[k - 1])) * (
        t[k] - t[k - 1]
    )
    sample = {c: cols[c] for c in ("cg_dy_m", "cg_dz_m", "clp", "cnr", "separation_side", "cs_scale")}
    x_cg = v.derived["x_cg_m"] + cols["cg_dx_m"]
    m = v.config["mass"]
    ix, iy = m["ix_kg_m2"], m["iy_kg_m2"]
    y = np.array(
        [cols[c] for c in ("p0_rad_s", "q0_rad_s", "r0_rad_s", "phi0_rad", "theta0_rad", "psi0_rad", "phib0_rad")]
    )
    buf = np.empty(9)
    t_stop = math.nan
    spin_event = lambda _t, yy: yy[0]  # noqa: E731
    for i in range(len(t) - 1):
        if t[i] >= t_dep:
            break
        j0 = min(max(i - 1, 0), len(t) - 4)
        stencil, t0, h = cond[j0 : j0 + 4], t[j0], t[i + 1] - t[i]

        def rhs(tt, yy, stencil=stencil, t0=t0, h=h):
            p, q, r, phi, th, _psi, phib = yy
            x = (tt - t0) / h
            w = np.array(
                [
                    -(x - 1) * (x - 2) * (x - 3) / 6,
                    x * (x - 2) * (x - 3) / 2,
                    -x * (x - 1) * (x - 3) / 2,
                    x * (x - 1) * (x - 2) / 6,
                ]
            )
            buf[:4] = w @ stencil
            buf[4:] = (math.pi / 2 + th, p, q, r, phib)
            l_, m_, n_ = v.core.moments(buf, sample, x_cg)[0]
            a = q * math.sin(phi) + r * math.cos(phi)
            return [
                l_ / ix,
                (m_ - r * p * ix) / iy,
                (n_ + q * p * ix) / iy,
                a * math.tan(th),
                q * math.cos(phi) - r * math.sin(phi),
                a / math.cos(th),
                p,
            ]

        ev = spin_event if (y[0] != 0 and math.isnan(t_stop)) else None
        sol = solve_ivp(rhs, (t[i], min(t[i + 1], t_dep)), y, method="DOP853", rtol=1e-10, atol=1e-12, events=ev)
        assert sol.success
        if ev is not None and sol.t_events[0].size:
            t_stop = float(sol.t_events[0][0])
        y = sol.y[:, -1]
    return t_dep, np.degrees(y), t_stop


DISPERSED = dict(
    cg_dy_m=0.002,
    cg_dz_m=0.003,
    cnr=-1.0,
    cs_scale=1.2,
    theta0_rad=math.radians(-30.0),
    p0_rad_s=math.radians(70.0),
    cg_dx_m=0.02,
)


@pytest.mark.parametrize("case", ["nominal", "dispersed_with_device"])
def test_rk4_deployment_state_matches_dop853(case):
    v, side, ov = (PAPER, 1.0, {}) if case == "nominal" else (DEVICE, -1.0, DISPERSED)
    t_dep, y_ref, t_stop_ref = reference_solution(v, side, **ov)
    res = rm.run_nominal(v, separation_side=int(side), history_every=NO_HISTORY, **ov)
    d = res.deployment
    assert d["status"] == "ok"
    assert d["t_deploy_s"] == pytest.approx(t_dep, abs=1e-6)  # the pressure-switch event, ln p interpolation
    got = np.array([d["p_deploy_dps"], d["q_deploy_dps"], d["r_deploy_dps"]])
    assert np.abs(got - y_ref[:3]).max() < 0.05
    assert d["theta_deploy_deg"] == pytest.approx(y_ref[4], abs=0.01)
    assert res.summary["t_spin_stop_s"] == pytest.approx(t_stop_ref, abs=0.05)


def _deploy_rates(dt, trajectory_dt=None):
    d = rm.run_nominal(PAPER, dt_s=dt, trajectory_dt_s=trajectory_dt, history_every=NO_HISTORY).deployment
    return np.array([d["p_deploy_dps"], d["q_deploy_dps"], d["r_deploy_dps"]])


def test_default_step_converged_nominal_and_fourth_order():
    dt = rm.simulation.DEFAULT_DT_S
    a, b, c = _deploy_rates(dt), _deploy_rates(dt / 2), _deploy_rates(dt / 4)
    assert np.abs(a - b).max() < 0.01
    # q carries the largest step error: its successive differences shrink as dt^4 (the
    # schedule's entry-phase step halving with dt)
    order = math.log2(abs(a[1] - b[1]) / abs(b[1] - c[1]))
    assert 3.5 < order < 5.0
    # the trajectory grid whose nodes the moments are interpolated between: halving it too
    assert (
        np.abs(_deploy_rates(dt) - _deploy_rates(dt, trajectory_dt=rm.simulation.DEFAULT_TRAJECTORY_DT_S / 2)).max()
        < 0.01
    )


def test_default_step_converged_over_200_dispersed_samples():
    dt = rm.simulation.DEFAULT_DT_S
    a = rm.run_dispersions(n=200, seed=3, dt_s=dt, progress=False)
    b = rm.run_dispersions(n=200, seed=3, dt_s=dt / 2, progress=False)
    assert (a.status == "ok").all() and (b.status == "ok").all()
    for col in ("p_deploy_dps", "q_deploy_dps", "r_deploy_dps"):
        assert (a[col] - b[col]).abs().max() < 0.01, col


def test_physical_side_force_variant_gives_a_few_dps():
    # docs/model.md section 10: the smooth-cylinder band reaches only the cone tip and gives
    # a few deg/s at deployment, not the paper's 60.
    v = PAPER.replace(aero={"side_force_table": "cylinder_cs_vs_re_smooth", "side_force_fade_mach": [0.40, 0.50]})
    r = rm.run_nominal(v, history_every=NO_HISTORY).deployment["r_deploy_dps"]
    assert 0.5 < r < 15.0
