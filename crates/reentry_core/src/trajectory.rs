//! Point-mass (3-DOF, planar) re-entry trajectory over a spherical,
//! non-rotating Earth (the paper's Fig. 2; docs/model.md section 2):
//!
//! dV/dt = -D/m - g sin(gamma)
//! dgamma/dt = -(g/V - V/(R + h)) cos(gamma)
//! dh/dt = V sin(gamma),  dx/dt = V cos(gamma) R/(R + h)
//! g = g0 (R/(R + h))^2,  D = qbar A C_D,  C_D = k_D C_N(90 deg, M, Re)
//!
//! The vehicle trims at alpha = 90 deg, where C_A = 0 and the normal force is the
//! drag; gamma is the flight-path angle (negative descending), R the USSA-1976
//! Earth radius. Density may be scaled (a dispersion); the pressure switch reads
//! the standard pressure. Integrated by RK4 at a fixed step from the entry state
//! to the ground (or `stop_altitude_m`); the histories are on a uniform time grid,
//! so a lookup at any time is O(1) (linear interpolation between nodes).

use crate::aero::FlightCondition;
use crate::atmosphere;
use crate::constants::{DEPLOYMENT_ALTITUDE_M, EARTH_RADIUS_M, G0_M_S2};
use crate::error::{check_finite, check_range, Result};
use crate::limits::{self, DEFAULT_TRAJECTORY_DT_S, MAX_FLIGHT_TIME_S};
use crate::math;
use crate::rk4::{rk4_step_from, rk4_step_from_pair, OdeSystem};
use crate::scheme::Scheme;
use crate::tables::{grid_cell, Lookup};
use crate::trig::Trig;
use crate::vehicle::Vehicle;
use nalgebra::Vector4;

/// Nodes a trajectory reserves room for at its start (a 0.2 s grid down to the pressure
/// switch is about 620 nodes for the paper's entry; longer ones grow as needed).
const NODES_RESERVED: usize = 1024;
/// [`Trajectory::integrate_through_peak_qbar`] stops once qbar has fallen to this fraction
/// of its peak: well past the peak (whose node it must include) and before the slow
/// subsonic descent that makes most of a flight's nodes.
pub const PEAK_PASSED_QBAR_FRACTION: f64 = 0.5;

/// Inputs of one trajectory (the vehicle's entry state with dispersions applied).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryParams {
    /// Scale on the vehicle's mass.
    pub mass_scale: f64,
    /// Scale on the drag coefficient.
    pub drag_scale: f64,
    /// Scale on the atmospheric density.
    pub density_scale: f64,
    /// Entry altitude, m.
    pub entry_altitude_m: f64,
    /// Entry speed, m/s.
    pub entry_speed_m_s: f64,
    /// Entry flight-path angle, rad (negative descending).
    pub entry_flight_path_rad: f64,
    /// Clock time at entry, s.
    pub entry_time_s: f64,
    /// Integration step, s.
    pub dt_s: f64,
    /// How the atmosphere is evaluated (closed form, or its tabulation below 86 km).
    pub atmosphere: atmosphere::Evaluation,
    /// How sin and cos of the flight-path angle are evaluated.
    pub trig: Trig,
    /// How a step looks up the drag's tables (C_dn(M), the drag crisis).
    pub lookup: Lookup,
    /// Stop altitude, m (the ground by default).
    pub stop_altitude_m: f64,
}

impl TrajectoryParams {
    /// The vehicle's nominal entry.
    pub fn nominal(v: &Vehicle) -> Self {
        let e = &v.config.entry;
        TrajectoryParams {
            mass_scale: 1.0,
            drag_scale: 1.0,
            density_scale: 1.0,
            entry_altitude_m: e.altitude_m,
            entry_speed_m_s: e.speed_m_s,
            entry_flight_path_rad: e.flight_path_deg.to_radians(),
            entry_time_s: e.time_s,
            dt_s: DEFAULT_TRAJECTORY_DT_S,
            atmosphere: Scheme::default().atmosphere(),
            trig: Scheme::default().trig(),
            lookup: Scheme::default().lookup(),
            stop_altitude_m: 0.0,
        }
    }

    /// Check every field against [`crate::limits`] (the scales and the flight-path angle
    /// against their dispersion parameters, the step against `trajectory_dt_s`); errors
    /// name the field.
    pub fn validate(&self) -> Result<()> {
        limits::MASS_SCALE.check(self.mass_scale)?;
        limits::DRAG_SCALE.check(self.drag_scale)?;
        limits::DENSITY_SCALE.check(self.density_scale)?;
        limits::ENTRY_ALTITUDE_M.check(self.entry_altitude_m)?;
        limits::ENTRY_SPEED_M_S.check(self.entry_speed_m_s)?;
        limits::FLIGHT_PATH_DEG.check_as("entry_flight_path_deg", self.entry_flight_path_rad.to_degrees())?;
        check_finite("entry_time_s", self.entry_time_s)?;
        limits::TRAJECTORY_DT_S.check_as("dt_s", self.dt_s)?;
        check_range(
            "stop_altitude_m",
            self.stop_altitude_m,
            limits::MIN_ALTITUDE_M,
            self.entry_altitude_m,
        )?;
        Ok(())
    }
}

/// Time histories of a trajectory on a uniform grid t_k = t0 + k dt.
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    /// Time of the first node, s.
    pub t0: f64,
    /// Node spacing, s.
    pub dt: f64,
    /// Time, s.
    pub t: Vec<f64>,
    /// Geometric altitude, m.
    pub altitude_m: Vec<f64>,
    /// Speed, m/s.
    pub speed_m_s: Vec<f64>,
    /// Flight-path angle, rad.
    pub flight_path_rad: Vec<f64>,
    /// Downrange distance, m.
    pub range_m: Vec<f64>,
    /// Mach number.
    pub mach: Vec<f64>,
    /// Dynamic pressure, Pa.
    pub qbar_pa: Vec<f64>,
    /// Density (scaled), kg/m^3.
    pub density_kg_m3: Vec<f64>,
    /// Dynamic viscosity, Pa s.
    pub viscosity_pa_s: Vec<f64>,
    /// Standard static pressure, Pa.
    pub pressure_pa: Vec<f64>,
    /// Unit Reynolds number rho V / mu, 1/m.
    pub reynolds_per_m: Vec<f64>,
    /// Drag coefficient used (C_D = k_D C_N(90)).
    pub drag_coefficient: Vec<f64>,
}

struct PointMass<'a> {
    v: &'a Vehicle,
    p: &'a TrajectoryParams,
    /// Mass, kg (the vehicle's, scaled).
    mass_kg: f64,
    /// Reference area A, m^2 (`v.area()`, computed once: the same bits).
    area_m2: f64,
}

/// Atmosphere, Mach, qbar, Re/m and C_D at altitude h and speed V; None outside the atmosphere table.
#[inline(always)]
fn local(
    v: &Vehicle,
    p: &TrajectoryParams,
    h: f64,
    speed: f64,
) -> Option<(atmosphere::AtmosphereState, f64, f64, f64, f64)> {
    let mut a = p.atmosphere.state(h)?;
    a.density_kg_m3 *= p.density_scale;
    let mach = speed / a.speed_of_sound_m_s;
    let qbar = 0.5 * a.density_kg_m3 * speed * speed;
    let re = a.density_kg_m3 * speed / a.dynamic_viscosity_pa_s;
    let cd = p.drag_scale * v.aero.normal_force_90_with(p.lookup, mach, Some(re));
    Some((a, mach, qbar, re, cd))
}

impl PointMass<'_> {
    /// The derivative at `y` from its [`local`] values `(qbar, C_D)` (None: below the
    /// atmosphere table, where NaN stops the run).
    #[inline(always)]
    fn derivative_from(&self, y: &Vector4<f64>, local_qbar_cd: Option<(f64, f64)>) -> Vector4<f64> {
        let (h, speed, gam) = (y[0], y[1], y[2]);
        let rr = EARTH_RADIUS_M + h;
        let g = G0_M_S2 * math::powi(EARTH_RADIUS_M / rr, 2);
        let Some((qbar, cd)) = local_qbar_cd else {
            return Vector4::repeat(f64::NAN);
        };
        let drag = qbar * self.area_m2 * cd;
        let (sg, cg) = self.p.trig.sin_cos(gam);
        Vector4::new(
            speed * sg,
            -drag / self.mass_kg - g * sg,
            -(g / speed - speed / rr) * cg,
            speed * cg * EARTH_RADIUS_M / rr,
        )
    }
}

impl OdeSystem<4> for PointMass<'_> {
    fn derivative(&self, _t: f64, y: &Vector4<f64>) -> Vector4<f64> {
        let loc = local(self.v, self.p, y[0], y[1]).map(|(_, _, qbar, _, cd)| (qbar, cd));
        self.derivative_from(y, loc)
    }
}

/// One trajectory integration between its nodes ([`Trajectory::integrate_pair`] steps two):
/// `node` records the node at the state and gives the first stage of the step from it, or
/// None once the integration is over (below the stop altitude, qbar past its peak by the
/// given fraction, out of the atmosphere table, non-finite or out of time).
struct Integration<'a> {
    sys: PointMass<'a>,
    tr: Trajectory,
    y: Vector4<f64>,
    /// The node index of `y`.
    k: usize,
    n_max: usize,
    q_peak: f64,
    past_peak: f64,
}

impl<'a> Integration<'a> {
    fn start(v: &'a Vehicle, p: &'a TrajectoryParams, past_peak: f64) -> Self {
        let mut tr = Trajectory {
            t0: p.entry_time_s,
            dt: p.dt_s,
            ..Default::default()
        };
        tr.reserve(NODES_RESERVED);
        Integration {
            sys: PointMass {
                v,
                p,
                mass_kg: v.config.mass.mass_kg * p.mass_scale,
                area_m2: v.area(),
            },
            tr,
            y: Vector4::new(p.entry_altitude_m, p.entry_speed_m_s, p.entry_flight_path_rad, 0.0),
            k: 0,
            n_max: (MAX_FLIGHT_TIME_S / p.dt_s).ceil() as usize,
            q_peak: 0.0,
            past_peak,
        }
    }

    /// Record the node at the state; the derivative there (the step's first stage, from the
    /// node's own local values: the same bits), or None once the integration is over.
    #[inline]
    fn node(&mut self) -> Option<Vector4<f64>> {
        let (p, y, tr) = (self.sys.p, &self.y, &mut self.tr);
        if self.k > self.n_max {
            return None;
        }
        let (a, mach, qbar, re, cd) = local(self.sys.v, p, y[0], y[1])?;
        if !y.iter().all(|c| c.is_finite()) || y[1] <= 0.0 {
            return None;
        }
        let c = FlightCondition {
            speed_m_s: y[1],
            qbar_pa: qbar,
            mach,
            reynolds_per_m: re,
        };
        tr.push_condition(
            p.entry_time_s + self.k as f64 * p.dt_s,
            y[0],
            &c,
            a.density_kg_m3,
            a.dynamic_viscosity_pa_s,
            a.pressure_pa,
        );
        tr.flight_path_rad.push(y[2]);
        tr.range_m.push(y[3]);
        tr.drag_coefficient.push(cd);
        if y[0] <= p.stop_altitude_m {
            return None;
        }
        self.q_peak = self.q_peak.max(qbar);
        if qbar < self.past_peak * self.q_peak {
            return None;
        }
        Some(self.sys.derivative_from(y, Some((qbar, cd))))
    }

    /// Take `y` as the state at the next node.
    #[inline]
    fn advance(&mut self, y: Vector4<f64>) {
        self.y = y;
        self.k += 1;
    }

    /// The RK4 step from the node just recorded, its first stage `k1` given (in place: the
    /// integration holds the trajectory's columns, which a move by value would copy per step).
    #[inline]
    fn step_from(&mut self, k1: Vector4<f64>) {
        let y = rk4_step_from(&self.sys, 0.0, &self.y, self.sys.p.dt_s, k1);
        self.advance(y);
    }

    /// Integrate on alone; the trajectory.
    fn fly_to_end(mut self) -> Trajectory {
        while let Some(k1) = self.node() {
            self.step_from(k1);
        }
        self.tr
    }
}

impl Trajectory {
    /// Integrate the trajectory of `v` with `p`.
    pub fn integrate(v: &Vehicle, p: &TrajectoryParams) -> Result<Self> {
        p.validate()?;
        Ok(Self::integrate_unchecked(v, p))
    }

    /// [`Trajectory::integrate`] stopped once the dynamic pressure has passed its peak and
    /// fallen to [`PEAK_PASSED_QBAR_FRACTION`] of it (or at `p.stop_altitude_m` before): the
    /// part of the flight that decides an entry-phase step schedule (the attitude run's
    /// step plan, module `dynamics::schedule`), whose peak is the whole flight's
    /// when qbar has one maximum (a ballistic entry's rises to it and then falls toward the
    /// terminal-speed value, far below it).
    pub fn integrate_through_peak_qbar(v: &Vehicle, p: &TrajectoryParams) -> Result<Self> {
        p.validate()?;
        Ok(Self::integrate_until(v, p, PEAK_PASSED_QBAR_FRACTION))
    }

    /// [`Trajectory::integrate`] without the range checks (for the near-vacuum test, whose
    /// density scale lies far below the dispersion range).
    fn integrate_unchecked(v: &Vehicle, p: &TrajectoryParams) -> Self {
        Self::integrate_until(v, p, 0.0)
    }

    /// The integration, stopped also once qbar falls below `past_peak` times its running
    /// maximum (0: never).
    fn integrate_until(v: &Vehicle, p: &TrajectoryParams, past_peak: f64) -> Self {
        Integration::start(v, p, past_peak).fly_to_end()
    }

    /// Two samples' [`Trajectory::integrate`], their RK4 steps interleaved stage by stage
    /// while both fly ([`rk4_step_from_pair`]), then the longer one alone: the same
    /// trajectories as two [`Trajectory::integrate`] calls, bit for bit (each one's
    /// arithmetic is its own; the core runs one's chain of dependent operations in the
    /// gaps of the other's, as the attitude runs of a pair do).
    pub fn integrate_pair(v: &Vehicle, p: [&TrajectoryParams; 2]) -> [Result<Self>; 2] {
        if p[0].validate().is_err() || p[1].validate().is_err() {
            return p.map(|p| Self::integrate(v, p));
        }
        let (mut a, mut b) = (Integration::start(v, p[0], 0.0), Integration::start(v, p[1], 0.0));
        loop {
            match (a.node(), b.node()) {
                (Some(ka), Some(kb)) => {
                    let (ya, yb) =
                        rk4_step_from_pair((&a.sys, 0.0, &a.y, p[0].dt_s, ka), (&b.sys, 0.0, &b.y, p[1].dt_s, kb));
                    a.advance(ya);
                    b.advance(yb);
                }
                (None, None) => return [Ok(a.tr), Ok(b.tr)],
                (None, Some(kb)) => {
                    b.step_from(kb);
                    return [Ok(a.tr), Ok(b.fly_to_end())];
                }
                (Some(ka), None) => {
                    a.step_from(ka);
                    return [Ok(a.fly_to_end()), Ok(b.tr)];
                }
            }
        }
    }

    /// Append a node's time, altitude, flight condition and atmosphere: every column but the
    /// flight path angle, the range and the drag coefficient, which its integration adds (the
    /// point-mass one) or fills in at its end (the 6-DOF record).
    pub(crate) fn push_condition(
        &mut self,
        t: f64,
        altitude_m: f64,
        c: &FlightCondition,
        density_kg_m3: f64,
        viscosity_pa_s: f64,
        pressure_pa: f64,
    ) {
        self.t.push(t);
        self.altitude_m.push(altitude_m);
        self.speed_m_s.push(c.speed_m_s);
        self.mach.push(c.mach);
        self.qbar_pa.push(c.qbar_pa);
        self.density_kg_m3.push(density_kg_m3);
        self.viscosity_pa_s.push(viscosity_pa_s);
        self.pressure_pa.push(pressure_pa);
        self.reynolds_per_m.push(c.reynolds_per_m);
    }

    /// Every history column, in the struct's order.
    fn columns_mut(&mut self) -> [&mut Vec<f64>; 12] {
        [
            &mut self.t,
            &mut self.altitude_m,
            &mut self.speed_m_s,
            &mut self.flight_path_rad,
            &mut self.range_m,
            &mut self.mach,
            &mut self.qbar_pa,
            &mut self.density_kg_m3,
            &mut self.viscosity_pa_s,
            &mut self.pressure_pa,
            &mut self.reynolds_per_m,
            &mut self.drag_coefficient,
        ]
    }

    /// Room for `n` more nodes in every history.
    fn reserve(&mut self, n: usize) {
        for c in self.columns_mut() {
            c.reserve(n);
        }
    }

    /// Release the room reserved beyond the nodes (a trajectory kept for later, as a shared one).
    pub fn shrink_to_fit(&mut self) {
        for c in self.columns_mut() {
            c.shrink_to_fit();
        }
    }

    /// The trajectory on every `k`-th node (spacing k dt, the same values at those nodes):
    /// a coarser grid of the same flight, for comparing interpolations between nodes.
    pub fn every_nth(&self, k: usize) -> Trajectory {
        let k = k.max(1);
        let mut out = self.clone();
        out.dt *= k as f64;
        for c in out.columns_mut() {
            *c = c.iter().step_by(k).copied().collect();
        }
        out
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when the trajectory has no node.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time of the last node, s.
    pub fn t_end(&self) -> f64 {
        self.t.last().copied().unwrap_or(self.t0)
    }

    #[inline(always)]
    fn locate(&self, t: f64) -> (usize, f64) {
        grid_cell((t - self.t0) / self.dt, self.t.len())
    }

    /// The flight condition at time `t` (linear between nodes, clamped at the ends).
    #[inline]
    pub fn condition(&self, t: f64) -> FlightCondition {
        let (i, f) = self.locate(t);
        let lerp = |c: &[f64]| c[i] + (c[i + 1] - c[i]) * f;
        FlightCondition {
            speed_m_s: lerp(&self.speed_m_s),
            qbar_pa: lerp(&self.qbar_pa),
            mach: lerp(&self.mach),
            reynolds_per_m: lerp(&self.reynolds_per_m),
        }
    }

    /// Linear interpolation of any history column at time `t`.
    pub fn interpolate(&self, column: &[f64], t: f64) -> f64 {
        let (i, f) = self.locate(t);
        column[i] + (column[i + 1] - column[i]) * f
    }

    /// The standard pressure at the parachute switch altitude (15 kft = 4572 m), Pa.
    pub fn deployment_pressure_pa() -> f64 {
        atmosphere::pressure_pa(DEPLOYMENT_ALTITUDE_M).expect("4572 m is inside the atmosphere model")
    }

    /// Time at which the ambient pressure first reaches `p_switch` (interpolated in
    /// ln p within the node interval), or None if it never does.
    pub fn time_of_pressure(&self, p_switch: f64) -> Option<f64> {
        let k = self.pressure_pa.iter().position(|&p| p >= p_switch)?;
        if k == 0 {
            return Some(self.t[0]);
        }
        let (a, b) = (math::ln(self.pressure_pa[k - 1]), math::ln(self.pressure_pa[k]));
        let f = (math::ln(p_switch) - a) / (b - a);
        Some(self.t[k - 1] + f * self.dt)
    }

    /// Index of the node of maximum dynamic pressure.
    pub fn max_qbar_index(&self) -> usize {
        self.qbar_pa
            .iter()
            .enumerate()
            .fold(0, |best, (i, &q)| if q > self.qbar_pa[best] { i } else { best })
    }

    /// First time the Mach number falls below 1, s.
    pub fn time_subsonic(&self) -> Option<f64> {
        let k = self.mach.iter().position(|&m| m < 1.0)?;
        if k == 0 {
            return Some(self.t[0]);
        }
        let (a, b) = (self.mach[k - 1], self.mach[k]);
        Some(self.t[k - 1] + (a - 1.0) / (a - b) * self.dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pair_integrates_as_two_trajectories_bit_for_bit() {
        // flights of different lengths (stop altitudes, steps, entries), each column of each
        // node compared by its bits; an invalid one beside a valid one gets its own error
        let v = Vehicle::paper();
        let params = |density: f64, gamma_deg: f64, dt: f64, stop: f64| {
            let mut p = TrajectoryParams::nominal(&v);
            (p.density_scale, p.entry_flight_path_rad, p.dt_s, p.stop_altitude_m) =
                (density, gamma_deg.to_radians(), dt, stop);
            p
        };
        let (a, b, c) = (
            params(1.0, -80.0, 0.4, 4000.0),
            params(1.2, -55.0, 0.4, 0.0),
            params(0.9, -70.0, 0.25, 20_000.0),
        );
        let mut bad = a;
        bad.mass_scale = -1.0;
        let bits = |t: &Trajectory| {
            let mut t = t.clone();
            t.columns_mut()
                .iter()
                .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<u64>>())
                .collect::<Vec<_>>()
        };
        for (pa, pb) in [(&a, &b), (&b, &a), (&c, &a), (&b, &c), (&a, &a)] {
            let pair = Trajectory::integrate_pair(&v, [pa, pb]);
            for (got, p) in pair.iter().zip([pa, pb]) {
                let one = Trajectory::integrate(&v, p).unwrap();
                assert_eq!(bits(got.as_ref().unwrap()), bits(&one));
            }
        }
        let [x, y] = Trajectory::integrate_pair(&v, [&b, &bad]);
        assert_eq!(bits(&x.unwrap()), bits(&Trajectory::integrate(&v, &b).unwrap()));
        assert_eq!(
            y.unwrap_err().to_string(),
            Trajectory::integrate(&v, &bad).unwrap_err().to_string()
        );
        // the cases hold what they say: different lengths
        let [x, y] = Trajectory::integrate_pair(&v, [&a, &b]).map(|t| t.unwrap().len());
        assert!(
            x + 20 < y && Trajectory::integrate(&v, &c).unwrap().len() < x,
            "{x} {y}"
        );
    }

    #[test]
    fn vacuum_ballistic_energy_is_conserved() {
        // With (almost) no atmosphere, the specific energy V^2/2 - mu/r is constant.
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        p.density_scale = 1e-3; // below the dispersion range: bypass the checks
        p.stop_altitude_m = 60_000.0;
        let tr = Trajectory::integrate_unchecked(&v, &p);
        let mu = G0_M_S2 * EARTH_RADIUS_M * EARTH_RADIUS_M;
        let e = |i: usize| 0.5 * math::powi(tr.speed_m_s[i], 2) - mu / (EARTH_RADIUS_M + tr.altitude_m[i]);
        let e0 = e(0);
        for i in 0..tr.len() {
            // drag at 1e-3 density above 60 km removes < 1e-4 of the energy
            assert!((e(i) - e0).abs() < 1e-4 * e0.abs(), "node {i}");
        }
    }

    #[test]
    fn terminal_velocity_at_low_altitude() {
        // Near the ground the vehicle falls at its quasi-steady speed: with the density
        // growing along the descent (scale height H), m dV/dt = m g - D gives
        // V = V_t sqrt(1 + V^2 / (2 g H)), V_t = sqrt(2 m g / (rho A C_D)).
        let v = Vehicle::paper();
        let p = TrajectoryParams::nominal(&v);
        let tr = Trajectory::integrate(&v, &p).unwrap();
        let i = tr.altitude_m.iter().position(|&h| h < 3000.0).unwrap();
        let g = G0_M_S2 * math::powi(EARTH_RADIUS_M / (EARTH_RADIUS_M + tr.altitude_m[i]), 2);
        let vt = (2.0 * v.config.mass.mass_kg * p.mass_scale * g
            / (tr.density_kg_m3[i] * v.area() * tr.drag_coefficient[i]))
            .sqrt();
        let h = tr.altitude_m[i];
        let rho = |z: f64| atmosphere::us76(z).unwrap().density_kg_m3;
        let scale_height = rho(h) * 100.0 / (rho(h - 50.0) - rho(h + 50.0));
        let vs = tr.speed_m_s[i];
        let want = vt * (1.0 + vs * vs / (2.0 * g * scale_height)).sqrt();
        assert!((vs - want).abs() < 0.015 * want, "{vs} vs {want}");
        assert!(tr.flight_path_rad[i].to_degrees() < -85.0);
    }

    #[test]
    fn trajectory_step_converges() {
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        let a = Trajectory::integrate(&v, &p).unwrap();
        p.dt_s = DEFAULT_TRAJECTORY_DT_S / 4.0;
        let b = Trajectory::integrate(&v, &p).unwrap();
        let pd = Trajectory::deployment_pressure_pa();
        let (ta, tb) = (a.time_of_pressure(pd).unwrap(), b.time_of_pressure(pd).unwrap());
        assert!((ta - tb).abs() < 1e-3, "deployment time {ta} vs {tb}");
    }

    #[test]
    fn bad_parameters_are_refused() {
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        p.dt_s = 0.0;
        assert!(Trajectory::integrate(&v, &p).unwrap_err().to_string().contains("dt_s"));
        let mut p = TrajectoryParams::nominal(&v);
        p.mass_scale = f64::NAN;
        assert!(Trajectory::integrate(&v, &p)
            .unwrap_err()
            .to_string()
            .contains("mass_scale"));
        let mut p = TrajectoryParams::nominal(&v);
        p.dt_s = 6.0;
        assert_eq!(
            Trajectory::integrate(&v, &p).unwrap_err().to_string(),
            "invalid dt_s: 6 s (allowed: a finite number in [0.0001, 5] s)"
        );
        let mut p = TrajectoryParams::nominal(&v);
        p.density_scale = 1e-3;
        assert!(Trajectory::integrate(&v, &p)
            .unwrap_err()
            .to_string()
            .contains("density_scale"));
    }
}
