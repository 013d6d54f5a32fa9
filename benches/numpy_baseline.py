"""A vectorized NumPy baseline of the attitude model (docs/model.md section 7), for the
speed ratio against the Rust engine.

All samples are integrated at once (arrays over samples, and samples x stations for
the strip integrals) by classical RK4 on the same steps as the engine's default scheme
(the vehicle's ``dt``, ``entry_step_multiplier`` x dt until the dynamic pressure first
reaches ``entry_phase_qbar_fraction`` of its peak, and in the slow descent the engine's
blocks of two node intervals, each flown in ``descent_step_multiplier`` x dt steps by the
samples whose |r| at its start is below the vehicle's ``descent_long_step_below_r_dps``
and in dt steps by the others, each group vectorized: the baseline does the same work per
unit of accuracy, so the speed ratio measures the implementations, not the schedules),
with the same equations evaluated at every Runge-Kutta stage:

- Eq. (3), the flat-spin yawing moment, summed over every body station:
  C_n = sin(a) sum_i W_i [s k F(M) C_s(Re_i) - C_d(Re_i, M) t_i] / sqrt(1 + t_i^2),
  t_i = |x_i - x_cg| r / V, Re_i = (rho V / mu) d_L(x_i);
- Eq. (2), C_mq(90) = sum_i P_i C_d(Re_i, M), merged with the end value as
  sin^2(a) C_mq(90) + cos^2(a) C_mq,end(M);
- Eq. (4)-(5), C_l = (C_N(90) (dy cos phi_b - dz sin phi_b) / d + C_l,fairing(phi_b)) sin^2(a);
- the static C_m (slender-body potential + viscous crossflow about the sample's c.g.);
- Eq. (11) moments and the 7-state Eq. (8)-(10).

Simplifications that do not change the work per step (stated, so that the numbers
are not mistaken for the engine's): one shared nominal trajectory for every sample,
with qbar and the unit Reynolds number scaled by the sample's density_scale (the
engine integrates a trajectory per sample when mass, drag or density are dispersed;
that is ~600 RK4 steps of a 4-state ODE, small next to the attitude integration);
C_mq,end(M) is the vehicle's end estimate about the nominal c.g., interpolated in
Mach; the stations are 4-point Gauss-Legendre rules of this script (log-spaced on the
cone, split at each sample's c.g.), not the engine's; all samples stop at the
nominal trajectory's deployment time, and their entry phase and descent start on the nominal
trajectory's nodes. The station table lookups (C_s and the drag
crisis) are done once per distinct station diameter, as the engine does.

    python benches/numpy_baseline.py [n]      # runs n samples, prints the time per sample
"""

from __future__ import annotations

import copy
import math
import sys
import time

import numpy as np

import reentry_mc as rm
from reentry_mc import _core

EULER_LIMIT_RAD = math.radians(89.5)
TIP_FRACTION = 0.01
LOG_STEP = 0.35
GAUSS_X, GAUSS_W = np.polynomial.legendre.leggauss(4)


def _fade_out(x, lo, hi):
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return 1.0 - t * t * (3.0 - 2.0 * t)


def _gauss(a, b):
    h = 0.5 * (b - a)
    return a + h * (GAUSS_X + 1.0), h * GAUSS_W


class Model:
    """The vectorized model of one cone-cylinder vehicle for samples with c.g. x_cg (S,)."""

    def __init__(self, vehicle: rm.Vehicle, x_cg: np.ndarray):
        c = vehicle.config
        segs = c["geometry"]["segments"]
        if [s["kind"] for s in segs] != ["cone", "cylinder"]:
            raise ValueError("the baseline handles a cone + cylinder body only")
        a = c["aero"]
        der = vehicle.derived
        self.d = der["reference_diameter_m"]
        self.area = der["reference_area_m2"]
        self.length = der["length_m"]
        self.base_area = der["base_area_m2"]
        self.planform_area = der["planform_area_m2"]
        self.planform_centroid = der["planform_centroid_m"]
        self.volume = der["volume_m3"]
        self.eta_sub = der["eta_subsonic"]
        self.ix, self.iy = c["mass"]["ix_kg_m2"], c["mass"]["iy_kg_m2"]
        self.side_fade, self.crisis_fade, self.eta_fade = (
            a["side_force_fade_mach"],
            a["drag_crisis_fade_mach"],
            a["eta_fade_mach"],
        )
        tab = lambda name: tuple(np.asarray(v, dtype=float) for v in _core.builtin_table(name))  # noqa: E731
        self.cdn_x, self.cdn_y = tab(a["crossflow_drag_table"])
        cx, cy = tab(a["cylinder_drag_table"])
        self.crisis_x, self.crisis_y = np.log10(cx), cy / cy[0]
        sx, sy = tab(a["side_force_table"])
        self.cs_x, self.cs_y = np.log10(sx), sy
        self.fair_x, self.fair_y = tab(a["fairing_table"])
        mgrid = np.linspace(0.0, 8.0, 161)
        end0 = rm.aero.pitch_damping(vehicle, 0.0, mgrid).cmq.to_numpy()
        end180 = rm.aero.pitch_damping(vehicle, 180.0, mgrid).cmq.to_numpy()
        self.mgrid, self.cmq_end0, self.cmq_end180 = mgrid, end0, end180

        # stations: cone (tip interval + log-spaced sub-intervals in d_L), cylinder split at x_cg
        lc, dc = segs[0]["length_m"], segs[0]["diameter_m"]
        x_tip, w_tip = _gauss(0.0, TIP_FRACTION * lc)
        k = math.ceil(math.log(1.0 / TIP_FRACTION) / LOG_STEP)
        edges = lc * np.exp(np.linspace(math.log(TIP_FRACTION), 0.0, k + 1))
        xs, ws = [x_tip], [w_tip]
        for e0, e1 in zip(edges[:-1], edges[1:]):
            x, w = _gauss(e0, e1)
            xs.append(x)
            ws.append(w)
        x_cone, w_cone = np.concatenate(xs), np.concatenate(ws)
        self.n_cone = x_cone.size
        S = x_cg.size
        # cylinder: two 8-point pieces (2 x 4-point rules each) either side of x_cg
        xcyl, wcyl = [], []
        for lo, hi in ((np.full(S, lc), x_cg), (x_cg, np.full(S, self.length))):
            mid = 0.5 * (lo + hi)
            for a0, a1 in ((lo, mid), (mid, hi)):
                h = 0.5 * (a1 - a0)
                xcyl.append(a0[:, None] + h[:, None] * (GAUSS_X[None, :] + 1.0))
                wcyl.append(h[:, None] * GAUSS_W[None, :])
        self.x = np.concatenate([np.broadcast_to(x_cone, (S, x_cone.size))] + xcyl, axis=1)  # (S, M)
        w = np.concatenate([np.broadcast_to(w_cone, (S, w_cone.size))] + wcyl, axis=1)
        dl = np.where(self.x < lc, self.x * dc / lc, dc)
        self.log10_d_cone = np.log10(x_cone * dc / lc)  # (Mc,)
        self.log10_d_cyl = math.log10(dc)
        arm = self.x - x_cg[:, None]
        self.arm = np.abs(arm)
        self.yaw_w = w * dl * self.arm / (self.area * self.d)
        self.pitch_w = -4.0 * w * dl * arm * arm / (self.area * self.d * self.d)
        self.x_cg = x_cg
        self.k_pot = (self.volume - self.base_area * (self.length - x_cg)) / (self.area * self.d)

    @property
    def stations(self) -> int:
        return self.x.shape[1]

    def take(self, idx: np.ndarray) -> Model:
        """The model of the samples ``idx`` only."""
        m = copy.copy(self)
        for k in ("x", "arm", "yaw_w", "pitch_w", "x_cg", "k_pot"):
            setattr(m, k, getattr(self, k)[idx])
        return m

    def cdc(self, mc, log10_re):
        """Crossflow drag C_dc(M_c, Re) with the drag crisis."""
        sub = np.interp(mc, self.cdn_x, self.cdn_y)
        w = _fade_out(mc, *self.crisis_fade)
        return sub * (1.0 - w * (1.0 - np.interp(log10_re, self.crisis_x, self.crisis_y)))

    def eta(self, mc):
        f = _fade_out(mc, *self.eta_fade)
        return self.eta_sub * f + (1.0 - f)

    def moments(self, V, qbar, mach, re, y, side_drive, dy, dz, clp, cnr):
        """Eq. (11) for all samples. V, mach scalars; qbar, re (S,); y (7, S)."""
        p, q, r, theta, phib = y[0], y[1], y[2], y[4], y[6]
        alpha = 0.5 * math.pi + theta
        sa = np.sin(alpha)
        s2 = sa * sa
        lre = np.log10(np.maximum(re, 1.0))
        # Eq. (3) and Eq. (2): local C_s and C_d at every station (one lookup per distinct diameter)
        l_cone = lre[:, None] + self.log10_d_cone[None, :]
        l_cyl = lre + self.log10_d_cyl
        cs = np.concatenate(
            [
                np.interp(l_cone, self.cs_x, self.cs_y),
                np.broadcast_to(
                    np.interp(l_cyl, self.cs_x, self.cs_y)[:, None], (lre.size, self.stations - self.n_cone)
                ),
            ],
            axis=1,
        )
        sub = float(np.interp(mach, self.cdn_x, self.cdn_y))
        wcr = float(_fade_out(mach, *self.crisis_fade))
        crisis = np.concatenate(
            [
                np.interp(l_cone, self.crisis_x, self.crisis_y),
                np.broadcast_to(
                    np.interp(l_cyl, self.crisis_x, self.crisis_y)[:, None], (lre.size, self.stations - self.n_cone)
                ),
            ],
            axis=1,
        )
        cd = sub * (1.0 - wcr * (1.0 - crisis))
        fade = float(_fade_out(mach, *self.side_fade))
        tt = self.arm * (r / V)[:, None]
        acc = np.sum(self.yaw_w * ((side_drive * fade)[:, None] * cs - cd * tt) / np.sqrt(1.0 + tt * tt), axis=1)
        cn = sa * acc
        cmq90 = np.sum(self.pitch_w * cd, axis=1)
        end = np.where(
            alpha < 0.5 * math.pi,
            np.interp(mach, self.mgrid, self.cmq_end0),
            np.interp(mach, self.mgrid, self.cmq_end180),
        )
        cmq = s2 * cmq90 + (1.0 - s2) * end
        # C_N(90) (the trim drag) and Eq. (4)-(5)
        cn90 = self.eta(mach) * self.cdc(mach, lre + math.log10(self.d)) * self.planform_area / self.area
        fair = np.interp(np.degrees(phib), self.fair_x, self.fair_y, period=360.0)
        cl = (cn90 * (dy * np.cos(phib) - dz * np.sin(phib)) / self.d + fair) * s2
        # static C_m about the sample's c.g. at the crossflow condition of alpha
        mc = mach * np.abs(sa)
        visc = self.eta(mc) * self.cdc(mc, lre + np.log10(np.maximum(np.abs(sa), 1e-300) * self.d)) * s2
        cm = (
            self.k_pot * np.sin(2.0 * alpha) * np.cos(0.5 * alpha)
            + visc * (self.planform_area / self.area) * (self.x_cg - self.planform_centroid) / self.d
        )
        qad = qbar * self.area * self.d
        k = self.d / (2.0 * V)
        return qad * (cl + clp * p * k), qad * (cm + cmq * q * k), qad * (cn + cnr * r * k)


def entry_steps(t_s: np.ndarray, qbar_pa: np.ndarray, dt: float) -> tuple[int, int]:
    """The default scheme's entry phase on a trajectory: (grid index n where it ends, step
    multiplier), the core's rule (``dynamics/schedule.rs``): the node where qbar first
    reaches the fraction of its peak, rounded down to a whole long step."""
    lim = rm.engine.LIMITS
    frac, mult = float(lim["entry_phase_qbar_fraction"]["default"]), int(lim["entry_step_multiplier"]["default"])
    k = int(np.argmax(qbar_pa >= frac * qbar_pa.max()))
    n = int(math.floor((t_s[k] - t_s[0]) / dt))
    return n // mult * mult, mult


def descent_blocks(v: rm.Vehicle, t_s: np.ndarray, qbar_pa: np.ndarray, dt: float, trajectory_dt: float):
    """The engine's descent on a trajectory (``dynamics/schedule.rs``): (grid index where it
    starts, block length and long step in units of dt, the rate limit in rad/s), or None for a
    vehicle without ``descent_long_step_below_r_dps`` or a flight that never gets there."""
    r_dps = (v.config.get("integration") or {}).get("descent_long_step_below_r_dps")
    if r_dps is None:
        return None
    lim = _core.limits()
    frac, m = float(lim["descent_qbar_fraction"]["default"]), int(lim["descent_step_multiplier"]["default"])
    block = -(-2 * max(1, round(trajectory_dt / dt)) // m) * m
    k_peak = int(np.argmax(qbar_pa))
    past = np.nonzero(qbar_pa[k_peak:] < frac * qbar_pa[k_peak])[0]
    if past.size == 0:
        return None
    n = math.ceil((t_s[k_peak + past[0]] - t_s[0]) / dt)
    return -(-n // block) * block, block, m, math.radians(r_dps)


def run_numpy(
    inputs: dict[str, np.ndarray],
    vehicle: rm.Vehicle | None = None,
    dt: float | None = None,
    trajectory_dt: float | None = None,
    schedule: bool = True,
) -> dict[str, np.ndarray]:
    """Integrate every sample (core columns, SI/radians, as ``to_core_columns`` gives)
    to the nominal deployment time, on the default scheme's steps (``schedule``; False:
    ``dt`` throughout). Returns the final state (rad, rad/s), the status ('ok' or
    'euler_singularity'), the deployment time and the number of steps."""
    v = vehicle or rm.Vehicle.paper()
    own_dt, own_tdt = v.core.default_steps()  # the engine's steps for this vehicle (its [integration])
    dt = own_dt if dt is None else dt
    trajectory_dt = own_tdt if trajectory_dt is None else trajectory_dt
    tr = rm.trajectory(v, dt_s=trajectory_dt)
    tt, V_t, q_t, m_t, re_t = (tr[c].to_numpy() for c in ("t_s", "speed_m_s", "qbar_pa", "mach", "reynolds_per_m"))
    t_stop = float(np.interp(_core.deployment_pressure_pa(), tr["pressure_pa"].to_numpy(), tt))
    x_cg = v.derived["x_cg_m"] + np.asarray(inputs["cg_dx_m"], dtype=float)
    model = Model(v, x_cg)
    dens = np.asarray(inputs["density_scale"], dtype=float)
    drive = np.asarray(inputs["separation_side"], dtype=float) * np.asarray(inputs["cs_scale"], dtype=float)
    dy, dz, clp, cnr = (np.asarray(inputs[k], dtype=float) for k in ("cg_dy_m", "cg_dz_m", "clp", "cnr"))
    y = np.stack(
        [
            np.asarray(inputs[k], dtype=float)
            for k in ("p0_rad_s", "q0_rad_s", "r0_rad_s", "phi0_rad", "theta0_rad", "psi0_rad", "phib0_rad")
        ]
    )
    ix, iy = model.ix, model.iy
    # the per-sample parameters of the derivative, and those of a group of samples
    params = (model, dens, drive, dy, dz, clp, cnr)

    def take(idx):
        return (model.take(idx),) + tuple(a[idx] for a in params[1:])

    def f(t, y, P):
        mod, dens_, drive_, dy_, dz_, clp_, cnr_ = P
        V = float(np.interp(t, tt, V_t))
        qbar = float(np.interp(t, tt, q_t)) * dens_
        mach = float(np.interp(t, tt, m_t))
        re = float(np.interp(t, tt, re_t)) * dens_
        L, M, N = mod.moments(V, qbar, mach, re, y, drive_, dy_, dz_, clp_, cnr_)
        p, q, r, phi, theta = y[0], y[1], y[2], y[3], y[4]
        sf, cf = np.sin(phi), np.cos(phi)
        ct = np.cos(theta)
        a = q * sf + r * cf
        return np.stack(
            [L / ix, (M - r * p * ix) / iy, (N + q * p * ix) / iy, a * np.tan(theta), q * cf - r * sf, a / ct, p]
        )

    def rk4(t, y, h, P):
        k1 = f(t, y, P)
        k2 = f(t + 0.5 * h, y + 0.5 * h * k1, P)
        k3 = f(t + 0.5 * h, y + 0.5 * h * k2, P)
        k4 = f(t + h, y + h * k3, P)
        return y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    t0 = float(tt[0])
    n_full = int(math.floor((t_stop - t0) / dt))
    n_entry, mult = entry_steps(tt, q_t, dt) if schedule else (0, 1)
    descent = descent_blocks(v, tt, q_t, dt, trajectory_dt) if schedule else None
    active = np.ones(y.shape[1], dtype=bool)
    t_end = np.full(y.shape[1], t_stop)
    steps = np.zeros(y.shape[1], dtype=np.int64)
    t = t0
    n = 0  # grid index of t: t0 + n dt
    with np.errstate(all="ignore"):
        while True:
            if descent is not None and n >= descent[0] and n % descent[1] == 0 and n + descent[1] <= n_full:
                # a block of the descent: long steps for the samples below the rate, dt for the others
                n_start, block, m_long, r_limit = descent
                long = np.abs(y[2]) < r_limit
                for sel, m in ((long, m_long), (~long, 1)):
                    idx = np.nonzero(sel)[0]
                    if idx.size == 0:
                        continue
                    P, ys, act = take(idx), y[:, idx], active[idx]
                    for j in range(block // m):
                        tj = t0 + (n + j * m) * dt
                        ys = np.where(act, rk4(tj, ys, m * dt, P), ys)
                        hit = act & (np.abs(ys[4]) >= EULER_LIMIT_RAD)
                        t_end[idx[hit]] = t0 + (n + (j + 1) * m) * dt
                        act &= ~hit
                    y[:, idx], active[idx] = ys, act
                    steps[idx] += block // m
                n += block
                t = t0 + n * dt
                continue
            last = n >= n_full
            n_next = n_full if last else min(n + (mult if n < n_entry else 1), n_full)
            h = t_stop - t if last else (n_next - n) * dt
            if h <= 1e-12:
                break
            y_new = rk4(t, y, h, params)
            t = t_stop if last else t0 + n_next * dt
            n = n_next
            y = np.where(active, y_new, y)
            hit = active & (np.abs(y[4]) >= EULER_LIMIT_RAD)
            t_end[hit] = t
            active &= ~hit
            steps += 1
            if last:
                break
    status = np.where(active, "ok", "euler_singularity")
    steps = float(steps.mean())
    return {
        "y_end": y,
        "status": status,
        "t_end_s": t_end,
        "steps": steps,
        "stations": model.stations,
        "t_stop_s": t_stop,
        "dt_s": dt,
    }


def _inputs(n: int, seed: int = 0, vehicle=None, spec=None):
    from reentry_mc.dispersions import DispersionSpec, sample_inputs, to_core_columns

    v = vehicle or rm.Vehicle.paper()
    s = spec if spec is not None else DispersionSpec.default(v)
    return to_core_columns(sample_inputs(s, v, seed, 0, n))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    n = int(argv[0]) if argv else 200
    cols = _inputs(n)
    t = time.perf_counter()
    out = run_numpy(cols)
    wall = time.perf_counter() - t
    print(
        f"numpy baseline: {n} samples, {out['stations']} stations, {out['steps']} RK4 steps of {out['dt_s']} s: "
        f"{wall:.2f} s wall, {1e3 * wall / n:.3f} ms/sample"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
