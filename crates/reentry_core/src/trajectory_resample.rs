//! A file trajectory on the core's uniform time grid (docs/model.md section 2b), and the
//! one place that gives a sample its trajectory ([`vehicle_trajectory`]: the file's, or
//! the point-mass integration).
//!
//! The grid starts at the file's first time and ends at its last, in equal steps
//! t_k = t_0 + k h, so that lookups stay O(1): h is the run's `trajectory_dt_s` when the
//! file spans a whole number of such steps, else the span divided by the next whole number
//! of steps (h < `trajectory_dt_s`, so that the last node is the file's last row and no
//! fraction of a step at the end is lost). Between two file rows:
//! - altitude: the cubic Hermite interpolant with the file's own slopes dh/dt = V sin(gamma)
//!   (third order in the row spacing; a linear one would miss the curvature of h(t));
//! - speed, flight-path angle, temperature, viscosity: linear in time;
//! - density, pressure: linear in ln (exact for an isothermal layer);
//!
//! exactly the file's values at a node that falls on a row. The atmosphere at each node is
//! the standard one (USSA-1976) at the node's altitude unless the file gives density,
//! pressure, temperature (which sets the speed of sound sqrt(gamma R* T / M0) and, without
//! a viscosity column, Sutherland's viscosity), viscosity or the speed of sound (linear in
//! time; it takes precedence over the temperature's). Then Mach = V / a,
//! qbar = rho V^2 / 2, Re/m = rho V / mu, the downrange distance by the trapezoidal rule of
//! V cos(gamma) R / (R + h); the drag coefficient is unknown (NaN).

use crate::atmosphere::{self, M0_KG_KMOL, R_STAR_J_KMOL_K, SUTHERLAND_BETA, SUTHERLAND_S_K};
use crate::config::TrajectoryColumns;
use crate::constants::{EARTH_RADIUS_M, GAMMA_AIR};
use crate::error::{CoreError, Result};
use crate::limits::{MAX_ALTITUDE_M, MIN_ALTITUDE_M};
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::vehicle::Vehicle;

/// Slack, in steps, within which a file's span counts as a whole number of steps (the
/// rounding of t0 + k dt over a long file).
const WHOLE_STEPS_SLACK: f64 = 1e-9;

/// The grid of a file spanning `t0..t1` at the step `dt_s`: (number of steps, step), the
/// last node on `t1` (module documentation).
pub fn grid(t0: f64, t1: f64, dt_s: f64) -> (usize, f64) {
    let steps = (t1 - t0) / dt_s;
    let whole = steps.round();
    if (steps - whole).abs() <= WHOLE_STEPS_SLACK && whole >= 1.0 {
        (whole as usize, dt_s)
    } else {
        let n = steps.ceil().max(1.0);
        (n as usize, (t1 - t0) / n)
    }
}

/// Resample the file columns `c` onto the uniform grid of step at most `dt_s` from its
/// first row to its last ([`grid`]); the standard atmosphere, where the file gives none,
/// evaluated as the scheme's own trajectory does (`atmosphere`), so that a file of the
/// built-in trajectory's nodes gives its numbers.
pub fn resample(c: &TrajectoryColumns, dt_s: f64, atmosphere: atmosphere::Evaluation) -> Trajectory {
    let (ts, n_rows) = (&c.t_s, c.t_s.len());
    let t0 = ts[0];
    let (n, dt_s) = grid(t0, ts[n_rows - 1], dt_s);
    let mut tr = Trajectory {
        t0,
        dt: dt_s,
        ..Default::default()
    };
    let mut j = 0;
    let lin = |v: &[f64], j: usize, f: f64| if f == 0.0 { v[j] } else { v[j] + (v[j + 1] - v[j]) * f };
    let log_lin = |v: &[f64], j: usize, f: f64| {
        if f == 0.0 {
            v[j]
        } else {
            (v[j].ln() + (v[j + 1].ln() - v[j].ln()) * f).exp()
        }
    };
    let slope = |i: usize| c.speed_m_s[i] * c.flight_path_deg[i].to_radians().sin();
    for k in 0..=n {
        let t = t0 + k as f64 * dt_s;
        while j + 2 < n_rows && ts[j + 1] <= t {
            j += 1;
        }
        let span = ts[j + 1] - ts[j];
        let f = ((t - ts[j]) / span).clamp(0.0, 1.0);
        let h = if f == 0.0 {
            c.altitude_m[j]
        } else if f == 1.0 {
            c.altitude_m[j + 1]
        } else {
            let (s2, s3) = (f * f, f * f * f);
            c.altitude_m[j] * (2.0 * s3 - 3.0 * s2 + 1.0)
                + span * slope(j) * (s3 - 2.0 * s2 + f)
                + c.altitude_m[j + 1] * (3.0 * s2 - 2.0 * s3)
                + span * slope(j + 1) * (s3 - s2)
        };
        let h = h.clamp(MIN_ALTITUDE_M, MAX_ALTITUDE_M);
        let (jj, ff) = if f == 1.0 { (j + 1, 0.0) } else { (j, f) };
        let speed = lin(&c.speed_m_s, jj, ff);
        let gamma = lin(&c.flight_path_deg, jj, ff).to_radians();
        let std = atmosphere.state(h).expect("clamped inside the atmosphere model");
        let rho = c
            .density_kg_m3
            .as_ref()
            .map_or(std.density_kg_m3, |v| log_lin(v, jj, ff));
        let p = c.pressure_pa.as_ref().map_or(std.pressure_pa, |v| log_lin(v, jj, ff));
        let temp = c.temperature_k.as_ref().map(|v| lin(v, jj, ff));
        let a = match (&c.speed_of_sound_m_s, temp) {
            (Some(v), _) => lin(v, jj, ff),
            (None, Some(t)) => (GAMMA_AIR * R_STAR_J_KMOL_K * t / M0_KG_KMOL).sqrt(),
            (None, None) => std.speed_of_sound_m_s,
        };
        let mu = match (&c.viscosity_pa_s, temp) {
            (Some(v), _) => lin(v, jj, ff),
            (None, Some(t)) => SUTHERLAND_BETA * t * t.sqrt() / (t + SUTHERLAND_S_K),
            (None, None) => std.dynamic_viscosity_pa_s,
        };
        let range = match tr.range_m.last() {
            None => 0.0,
            Some(&r) => {
                let ground = |v: f64, g: f64, h: f64| v * g.cos() * EARTH_RADIUS_M / (EARTH_RADIUS_M + h);
                let k1 = tr.len() - 1;
                r + 0.5
                    * dt_s
                    * (ground(tr.speed_m_s[k1], tr.flight_path_rad[k1], tr.altitude_m[k1]) + ground(speed, gamma, h))
            }
        };
        tr.t.push(t);
        tr.altitude_m.push(h);
        tr.speed_m_s.push(speed);
        tr.flight_path_rad.push(gamma);
        tr.range_m.push(range);
        tr.mach.push(speed / a);
        tr.qbar_pa.push(0.5 * rho * speed * speed);
        tr.density_kg_m3.push(rho);
        tr.viscosity_pa_s.push(mu);
        tr.pressure_pa.push(p);
        tr.reynolds_per_m.push(rho * speed / mu);
        tr.drag_coefficient.push(f64::NAN);
    }
    tr
}

/// The trajectory of a sample with trajectory inputs `p`: the vehicle's file trajectory
/// on the grid of `p.dt_s` (refusing inputs that would change it: a file trajectory does
/// not respond to the mass, drag, density scales or the entry flight-path angle), or
/// the point-mass integration ([`Trajectory::integrate`]).
pub fn vehicle_trajectory(v: &Vehicle, p: &TrajectoryParams) -> Result<Trajectory> {
    let Some(t) = &v.config.trajectory else {
        return Trajectory::integrate(v, p);
    };
    let c = t.check()?;
    let nominal = TrajectoryParams::nominal(v);
    let why = "its nominal value with a [trajectory] file (the file's trajectory does not change with the sample)";
    for (name, x, x0) in [
        ("mass_scale", p.mass_scale, nominal.mass_scale),
        ("drag_scale", p.drag_scale, nominal.drag_scale),
        ("density_scale", p.density_scale, nominal.density_scale),
        (
            "flight_path_deg",
            p.entry_flight_path_rad.to_degrees(),
            nominal.entry_flight_path_rad.to_degrees(),
        ),
    ] {
        // (a round trip through degrees may move the angle by an ulp)
        if (x - x0).abs() > 1e-9 * x0.abs().max(1.0) {
            return Err(CoreError::invalid(
                name,
                crate::limits::display_value(x),
                format!("{} = {why}", crate::limits::display_value(x0)),
            ));
        }
    }
    crate::limits::TRAJECTORY_DT_S.check_as("dt_s", p.dt_s)?;
    Ok(resample(c, p.dt_s, p.atmosphere))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The columns of a built-in trajectory, every `every`-th node.
    fn columns_of(tr: &Trajectory, every: usize, with_atmosphere: bool) -> TrajectoryColumns {
        let pick = |v: &[f64]| v.iter().step_by(every).copied().collect::<Vec<_>>();
        TrajectoryColumns {
            t_s: pick(&tr.t),
            altitude_m: pick(&tr.altitude_m),
            speed_m_s: pick(&tr.speed_m_s),
            flight_path_deg: pick(&tr.flight_path_rad.iter().map(|g| g.to_degrees()).collect::<Vec<_>>()),
            density_kg_m3: with_atmosphere.then(|| pick(&tr.density_kg_m3)),
            pressure_pa: with_atmosphere.then(|| pick(&tr.pressure_pa)),
            temperature_k: None,
            viscosity_pa_s: with_atmosphere.then(|| pick(&tr.viscosity_pa_s)),
            speed_of_sound_m_s: None,
        }
    }

    #[test]
    fn the_grid_ends_on_the_files_last_row() {
        // a whole number of steps: the step itself
        assert_eq!(grid(100.0, 104.0, 0.4), (10, 0.4));
        // a fraction more: one more node, the step shortened so that the last one is the last row
        let (n, h) = grid(100.0, 104.1, 0.4);
        assert_eq!(n, 11);
        assert!((100.0 + n as f64 * h - 104.1).abs() < 1e-12 && h < 0.4);
        // shorter than a step: one step, the whole span
        assert_eq!(grid(0.0, 0.1, 0.4), (1, 0.1));
    }

    #[test]
    fn the_built_in_trajectory_resamples_to_itself() {
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        p.stop_altitude_m = 0.0;
        let tr = Trajectory::integrate(&v, &p).unwrap();
        // on its own grid: the same nodes; Mach and qbar from the standard atmosphere equal the integration's
        let r = resample(&columns_of(&tr, 1, true), tr.dt, p.atmosphere);
        assert_eq!(r.len(), tr.len());
        for k in 0..tr.len() {
            for (a, b) in [
                (&r.altitude_m, &tr.altitude_m),
                (&r.mach, &tr.mach),
                (&r.qbar_pa, &tr.qbar_pa),
                (&r.reynolds_per_m, &tr.reynolds_per_m),
                (&r.pressure_pa, &tr.pressure_pa),
            ] {
                assert_eq!(a[k].to_bits(), b[k].to_bits(), "node {k}");
            }
        }
        // every 5th node (1 s): the Hermite altitude within 0.5 m, qbar within 0.5 % of its peak
        let r = resample(&columns_of(&tr, 5, false), tr.dt, p.atmosphere);
        let qmax = tr.qbar_pa.iter().fold(0.0f64, |m, &q| m.max(q));
        for k in 0..r.len() {
            assert!(
                (r.altitude_m[k] - tr.altitude_m[k]).abs() < 0.5,
                "node {k}: {} vs {}",
                r.altitude_m[k],
                tr.altitude_m[k]
            );
            assert!((r.qbar_pa[k] - tr.qbar_pa[k]).abs() < 5e-3 * qmax, "node {k}");
        }
        let k = r.len() - 1;
        assert!(
            (r.range_m[k] - tr.range_m[k]).abs() < 1e-3 * tr.range_m[k] + 1.0,
            "{} vs {}",
            r.range_m[k],
            tr.range_m[k]
        );
    }
}
