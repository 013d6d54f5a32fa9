//! The coupled 6-DOF model (`docs/six_dof.md` gives the derivation).
//!
//! A rigid body over a non-rotating spherical Earth (the USSA-1976 radius R, gravity
//! g = g0 (R/r)^2 toward the centre: the point-mass trajectory's Earth), in an
//! Earth-centred inertial frame whose x axis points to the entry point, y east and z north
//! there. State (14): position r and velocity v (inertial, m, m/s), the attitude
//! quaternion (body to inertial), the body rates omega = (p, q, r) in body axes, and the
//! spin angle phi_b (dphi_b/dt = p, the paper's Eq. 10):
//!
//! dr/dt = v
//! dv/dt = C F_b / m - g0 R^2 r / |r|^3
//! dq/dt = q (x) (0, omega) / 2                         (renormalised after every step)
//! I domega/dt = M_b - omega x (I omega)                (Euler, full tensor)
//!
//! The aerodynamics are the 7-state model's, written for an arbitrary attitude
//! ([`super::aero_angles`]): with the air-relative velocity v - w(h) (the wind profile,
//! [`crate::wind`]) in body axes, the total angle of attack alpha and the aerodynamic roll
//! angle phi_a define the aeroballistic frame of the plane of alpha; the moments of Eq. (11)
//! (C_l of Eq. 4-5 at phi_a, C_m(alpha), C_mq of Eq. 2, C_n of Eq. 3, C_lp, C_nr) act about
//! its axes with the rates resolved in it, and the force is
//! F = qbar A (-C_A x_A + C_Y y_A - C_N z_A), with C_A, C_N of the static model (times
//! `drag_scale`) and C_Y the side force of Eq. (3)'s strips.
//!
//! Two configurations for the verification ladder:
//!
//! - [`Translation::Prescribed`]: the velocity direction held fixed (the inertial z axis),
//!   no gravity turn, the flight condition (speed, qbar, Mach, Re) of a given point-mass
//!   trajectory, and the flight-condition parts of the moments from the 7-state model's
//!   own [`AeroTimeline`] (its `moments_at_sc`): the only difference from the 7-state model
//!   is then the attitude formulation (step 2). With [`MomentAxes::Paper`] the frame is the
//!   paper's (rolled by the spin angle phi_b from the body, not by phi_a).
//! - [`Translation::Coupled`]: the full model, the flight condition from the state and the
//!   flight-condition parts from the per-sample [`AeroLattice`] (step 3).
//!
//! Deployment is the [`DeploymentTrigger`] detected in the step loop (coupled) or the
//! trajectory's deployment time (prescribed, as the 7-state model).
//!
//! Steps: the prescribed configuration steps uniformly on the 7-state grid; the coupled
//! model on the plan of the scheme's [`StepSchedule`] fixed before the run
//! ([`coupled_plan`]: under the default scheme 2 dt until the sample's point-mass qbar first
//! reaches 5 % of its peak, dt after), still fixed-step RK4.

use super::aero_angles::AeroAngles;
use super::aero_lattice::{AeroLattice, LatticeSpacing};
use super::observer::{History, Summary, SummaryObserver};
use super::rigid_body::{
    dcm, euler_321, quat_axis, quat_from_euler_321, quat_mul, quat_norm, quat_rate, Inertia, Quat,
};
use super::schedule::{StepPlan, StepSchedule};
use super::timeline::{AeroTimeline, StageState};
use super::trigger::{DeploymentTrigger, TriggerCondition, TriggerWatch};
use super::{SimulationInputs, SimulationOptions, SimulationResult, Status, MIN_LAST_STEP_S};
use crate::aero::moments::{eq11, Coefficients, MomentModel};
use crate::aero::static_coeffs::PairConstants;
use crate::aero::yaw_moment::{yaw_series_applies, yaw_series_sum, yaw_station_sum};
use crate::aero::FlightCondition;
use crate::atmosphere;
use crate::constants::{EARTH_RADIUS_M, G0_M_S2};
use crate::limits::{self, MAX_FLIGHT_TIME_S, MIN_ALTITUDE_M};
use crate::math;
use crate::rk4::{rk4_step, rk4_step_from, OdeSystem};
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::trig::Trig;
use crate::vehicle::Vehicle;
use crate::wind::SampleWind;
use nalgebra::{Matrix3, SVector, Vector3};
use std::cell::RefCell;

/// Number of 6-DOF states.
pub const N_STATES_6DOF: usize = 14;
/// The 6-DOF state [r (3), v (3), quaternion (4), omega (3), phi_b].
pub type State6 = SVector<f64, N_STATES_6DOF>;
/// Steps reserved up front for a sample's per-step record (the paper's flight is about
/// 2500 steps at the default step; a longer one grows the record a few times).
pub const RECORD_RESERVE_STEPS: usize = 4096;
/// Regula falsi iterations of the deployment event within its step (each one a partial
/// RK4 step); the residual's error falls far below a microsecond in two or three.
pub const EVENT_ITERATIONS: usize = 6;
/// The event time is refined until it moves by less than this, s.
pub const EVENT_TOLERANCE_S: f64 = 1e-9;

/// Which frame the aerodynamic moments are resolved in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MomentAxes {
    /// The frame of the plane of the total angle of attack (the model of record).
    AlphaPlane,
    /// The paper's frame: rolled from the body by the spin angle phi_b (exact for the
    /// paper's Euler roll phi = 0; verification only).
    Paper,
}

/// How the translational motion is obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Translation {
    /// Integrated with the attitude (the full model).
    Coupled,
    /// The velocity direction held fixed and the flight condition of a given trajectory.
    Prescribed,
}

/// Options of a 6-DOF simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SixDofOptions {
    /// Step, history, aerodynamics on/off and stop time (as the 7-state model's).
    pub sim: SimulationOptions,
    /// Moment axes.
    pub axes: MomentAxes,
    /// Translation.
    pub translation: Translation,
    /// Lattice spacing of the coupled model.
    pub lattice: LatticeSpacing,
    /// The deployment trigger of the coupled model.
    pub trigger: DeploymentTrigger,
    /// How the coupled model evaluates the standard atmosphere at its state's altitude (the
    /// scheme's: the closed form for 'legacy', its tabulation for 'scheduled', within 3e-10).
    pub atmosphere: atmosphere::Evaluation,
}

impl SixDofOptions {
    /// The model of record (coupled, plane-of-alpha axes) with the 7-state options `sim`.
    pub fn coupled(sim: SimulationOptions) -> Self {
        SixDofOptions {
            sim,
            axes: MomentAxes::AlphaPlane,
            translation: Translation::Coupled,
            lattice: LatticeSpacing::default(),
            trigger: DeploymentTrigger::paper(),
            atmosphere: atmosphere::Evaluation::ClosedForm,
        }
    }

    /// The verification configuration of step 2 (prescribed flight) in `axes`.
    pub fn prescribed(sim: SimulationOptions, axes: MomentAxes) -> Self {
        SixDofOptions {
            axes,
            translation: Translation::Prescribed,
            ..Self::coupled(sim)
        }
    }
}

/// The trajectory inputs and the wind of a 6-DOF sample.
#[derive(Debug, Clone, Copy)]
pub struct SixDofInputs<'a> {
    /// The attitude inputs (aero parameters, c.g., initial [p, q, r, phi, theta, psi, phi_b]).
    pub attitude: SimulationInputs,
    /// Entry state and scales (mass, drag, density) as the point-mass trajectory's.
    pub trajectory: TrajectoryParams,
    /// The sample's wind.
    pub wind: SampleWind<'a>,
}

/// The flight condition and the frames of one 6-DOF state.
#[derive(Debug, Clone, Copy)]
struct Local {
    /// Flight condition (air-relative).
    cond: FlightCondition,
    /// Altitude, m.
    altitude_m: f64,
    /// Distance from the Earth's centre |r|, m (coupled; NaN prescribed).
    radius_m: f64,
    /// Standard ambient pressure, Pa.
    pressure_pa: f64,
    /// Density (scaled), kg/m^3.
    density_kg_m3: f64,
    /// Viscosity, Pa s.
    viscosity_pa_s: f64,
    /// Air-relative velocity in body axes, m/s.
    v_body: Vector3<f64>,
    /// Body to inertial.
    c: Matrix3<f64>,
}

// one per sample, built once and never moved in the step loop: the size difference is harmless
#[allow(clippy::large_enum_variant)]
enum Flight<'a> {
    Coupled {
        lattice: RefCell<AeroLattice>,
        wind: SampleWind<'a>,
        density_scale: f64,
        atmosphere: atmosphere::Evaluation,
        /// The stages' view of the tabulated atmosphere (its last cell; [`atmosphere::Evaluation::Tabulated`]).
        cursor: atmosphere::TabulatedCursor,
    },
    Prescribed {
        timeline: AeroTimeline,
        traj: &'a Trajectory,
    },
}

struct SixDofSystem<'a> {
    model: MomentModel<'a>,
    /// The constant factors of C_N and C_m about the sample's c.g.
    pair: PairConstants,
    /// Largest station arm |x - x_cg|, m (the series test of Eq. 3).
    arm_max: f64,
    inertia: Inertia,
    mass_kg: f64,
    drag_scale: f64,
    flight: Flight<'a>,
    axes: MomentAxes,
    aerodynamics: bool,
    /// The scheme's trigonometry: with [`Trig::Kernel`] the angle of attack and the
    /// aerodynamic roll angle are the kernel's atan2 and the roll moment takes the sine and
    /// cosine of the frame roll from the mapping (v_y / v_t, v_z / v_t) instead of
    /// evaluating them again; [`Trig::Libm`]: `libm`'s, evaluated where the first
    /// 6-DOF release evaluated them.
    trig: Trig,
}

#[inline(always)]
fn quat_of(y: &State6) -> Quat {
    [y[6], y[7], y[8], y[9]]
}

impl SixDofSystem<'_> {
    /// The flight condition of state `y` at time `t` (None outside the atmosphere), with
    /// the standard pressure (the deployment trigger's and the record's).
    #[inline]
    fn local(&self, t: f64, y: &State6) -> Option<Local> {
        self.local_with(t, y, true)
    }

    /// [`Self::local`] for a Runge-Kutta stage: the same flight condition, bit for bit,
    /// without the pressure (NaN: the derivative does not read it), the tabulated
    /// atmosphere's three cubics from the cell of the previous stage
    /// ([`atmosphere::TabulatedCursor`]).
    #[inline]
    fn stage_local(&self, t: f64, y: &State6) -> Option<Local> {
        self.local_with(t, y, false)
    }

    #[inline(always)]
    fn local_with(&self, t: f64, y: &State6, with_pressure: bool) -> Option<Local> {
        let c = dcm(&quat_of(y));
        match &self.flight {
            Flight::Coupled {
                wind,
                density_scale,
                atmosphere,
                cursor,
                ..
            } => {
                let r = Vector3::new(y[0], y[1], y[2]);
                let rn = r.norm();
                let h = rn - EARTH_RADIUS_M;
                let (a, pressure_pa) = match (with_pressure, atmosphere) {
                    (false, atmosphere::Evaluation::Tabulated) => (cursor.flow(h)?, f64::NAN),
                    (true, atmosphere::Evaluation::Tabulated) => {
                        let s = cursor.state(h)?;
                        (atmosphere::FlowProperties::from(s), s.pressure_pa)
                    }
                    (_, atmosphere::Evaluation::ClosedForm) => {
                        let s = atmosphere::us76(h)?;
                        (atmosphere::FlowProperties::from(s), s.pressure_pa)
                    }
                };
                let mut v = Vector3::new(y[3], y[4], y[5]);
                if !wind.is_calm() {
                    let up = r / rn;
                    let e = Vector3::new(-up.y, up.x, 0.0);
                    let en = e.norm();
                    let east = if en > 0.0 { e / en } else { Vector3::new(0.0, 1.0, 0.0) };
                    let north = up.cross(&east);
                    let (we, wn) = wind.at(h);
                    v -= east * we + north * wn;
                }
                let speed = v.norm();
                let rho = a.density_kg_m3 * density_scale;
                let cond = FlightCondition {
                    speed_m_s: speed,
                    qbar_pa: 0.5 * rho * speed * speed,
                    mach: speed / a.speed_of_sound_m_s,
                    reynolds_per_m: rho * speed / a.dynamic_viscosity_pa_s,
                };
                Some(Local {
                    cond,
                    altitude_m: h,
                    radius_m: rn,
                    pressure_pa,
                    density_kg_m3: rho,
                    viscosity_pa_s: a.dynamic_viscosity_pa_s,
                    v_body: c.transpose() * v,
                    c,
                })
            }
            Flight::Prescribed { traj, .. } => {
                let cond = traj.condition(t);
                let v = Vector3::new(0.0, 0.0, cond.speed_m_s.max(f64::MIN_POSITIVE));
                let at = |col: &[f64]| traj.interpolate(col, t);
                Some(Local {
                    cond,
                    altitude_m: at(&traj.altitude_m),
                    radius_m: f64::NAN,
                    pressure_pa: at(&traj.pressure_pa),
                    density_kg_m3: at(&traj.density_kg_m3),
                    viscosity_pa_s: at(&traj.viscosity_pa_s),
                    v_body: c.transpose() * v,
                    c,
                })
            }
        }
    }

    #[inline(always)]
    fn angles(&self, l: &Local, y: &State6) -> AeroAngles {
        let omega = Vector3::new(y[10], y[11], y[12]);
        match self.axes {
            MomentAxes::AlphaPlane => AeroAngles::alpha_plane_with(&l.v_body, &omega, self.trig),
            MomentAxes::Paper => AeroAngles::with_frame_roll(&l.v_body, &omega, y[13]),
        }
    }

    /// Moments (L, M_A, N_A) in the aeroballistic frame and the force coefficients
    /// (C_A, C_Y, C_N) at time `t`.
    #[inline]
    fn aerodynamics(&self, t: f64, l: &Local, ang: &AeroAngles) -> ([f64; 3], [f64; 3]) {
        let a = self.model.aero;
        let sp = &self.model.params;
        let st = &self.model.stations;
        let (sin_a, cos_a) = (ang.sin_alpha, ang.cos_alpha);
        match &self.flight {
            Flight::Prescribed { timeline, .. } => {
                let (sin_phib, cos_phib) = math::sin_cos(ang.frame_roll);
                let x = StageState {
                    p: ang.p,
                    q: ang.q,
                    r: ang.r,
                    sin_a,
                    cos_a,
                    phib: ang.frame_roll,
                    sin_phib,
                    cos_phib,
                };
                let m = self.model.moments_at_state(timeline, &timeline.at(t), &x);
                (m, [0.0; 3])
            }
            Flight::Coupled { lattice, .. } => {
                let c = &l.cond;
                let mut lat = lattice.borrow_mut();
                let corners = lat.locate(a, st, c.mach, c.reynolds_per_m);
                let parts = lat.parts(&corners);
                let s2 = sin_a * sin_a;
                let drive = sp.separation_side * sp.cs_scale;
                let kr = if c.speed_m_s > 0.0 { ang.r / c.speed_m_s } else { 0.0 };
                let series = yaw_series_applies(kr, self.arm_max);
                let (yaw_sum, side_sum) = if series {
                    (
                        yaw_series_sum(drive, kr, &parts.series),
                        yaw_series_sum(drive, kr, &parts.force_series),
                    )
                } else {
                    lat.ensure_stations(a, st, &corners);
                    (
                        yaw_station_sum(drive, kr, lat.stations(st, &corners, false)),
                        yaw_station_sum(drive, kr, lat.stations(st, &corners, true)),
                    )
                };
                let re = Some(c.reynolds_per_m);
                let (c_n, c_m) = a.normal_force_and_pitching_moment_with(&self.pair, sin_a, cos_a, c.mach, re);
                let moments = eq11(a.area, a.d, c.qbar_pa, c.speed_m_s, [ang.p, ang.q, ang.r], || {
                    Coefficients {
                        cl: match self.trig {
                            // the frame's sine and cosine as the mapping built it (the angle is for the tables)
                            Trig::Kernel => a.roll_moment_sc_with(
                                self.pair.lookup,
                                s2,
                                ang.frame_roll,
                                ang.sin_roll,
                                ang.cos_roll,
                                parts.scalars[0],
                                sp.cg_dy_m,
                                sp.cg_dz_m,
                            ),
                            Trig::Libm => {
                                a.roll_moment_s2(s2, ang.frame_roll, parts.scalars[0], sp.cg_dy_m, sp.cg_dz_m)
                            }
                        },
                        cm: c_m,
                        cn: sin_a * yaw_sum,
                        clp: sp.clp,
                        cmq: a.table_pitch_damping_sc(sin_a, cos_a, c.mach).unwrap_or(
                            s2 * parts.scalars[1]
                                + (1.0 - s2)
                                    * if cos_a > 0.0 {
                                        parts.scalars[2]
                                    } else {
                                        parts.scalars[3]
                                    },
                        ),
                        cnr: sp.cnr,
                    }
                });
                let forces = [
                    self.drag_scale * a.axial_force_c(cos_a, c.mach),
                    sin_a * side_sum,
                    self.drag_scale * c_n,
                ];
                (moments, forces)
            }
        }
    }
}

impl OdeSystem<N_STATES_6DOF> for SixDofSystem<'_> {
    #[inline]
    fn derivative(&self, t: f64, y: &State6) -> State6 {
        match self.stage_local(t, y) {
            Some(l) => self.derivative_at(t, y, &l).0,
            None => State6::repeat(f64::NAN),
        }
    }
}

impl SixDofSystem<'_> {
    /// The derivative at (t, y) from the state's flight condition `l`, and the state's
    /// aeroballistic angles (the record's, at a step end).
    #[inline(always)]
    fn derivative_at(&self, t: f64, y: &State6, l: &Local) -> (State6, AeroAngles) {
        let l = *l;
        let omega = Vector3::new(y[10], y[11], y[12]);
        let ang = self.angles(&l, y);
        let (m_a, f_c) = if self.aerodynamics {
            self.aerodynamics(t, &l, &ang)
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let m_b = ang.to_body(m_a);
        let domega = self.inertia.angular_acceleration(&omega, &m_b);
        let dq = quat_rate(&quat_of(y), &omega);
        let mut d = State6::zeros();
        if let Flight::Coupled { .. } = self.flight {
            let qa = l.cond.qbar_pa * self.model.aero.area;
            let f_b = ang.to_body([-f_c[0] * qa, f_c[1] * qa, -f_c[2] * qa]);
            let r = Vector3::new(y[0], y[1], y[2]);
            let rn = l.radius_m; // |r| of this state, as `local` computed it
            let g = r * (-G0_M_S2 * EARTH_RADIUS_M * EARTH_RADIUS_M / (rn * rn * rn));
            let acc = l.c * f_b / self.mass_kg + g;
            d[0] = y[3];
            d[1] = y[4];
            d[2] = y[5];
            d[3] = acc.x;
            d[4] = acc.y;
            d[5] = acc.z;
        }
        d[6] = dq[0];
        d[7] = dq[1];
        d[8] = dq[2];
        d[9] = dq[3];
        d[10] = domega.x;
        d[11] = domega.y;
        d[12] = domega.z;
        d[13] = omega.x;
        (d, ang)
    }
}

/// Extra outcomes of a 6-DOF run.
#[derive(Debug, Clone)]
pub struct SixDofResult {
    /// The run's result in the 7-state model's terms: y_end = [p, q_A, r_A, phi, theta, psi,
    /// phi_b] (see [`SixDofResult::aeroballistic_state`]), the summary, history and status.
    pub sim: SimulationResult,
    /// The flight, one node per step (coupled; the given trajectory when prescribed): time,
    /// altitude, air-relative speed, Mach, qbar, standard pressure, density, viscosity, Re/m
    /// (flight-path angle, range and drag coefficient NaN: not recorded).
    pub flight: Trajectory,
    /// The 6-DOF state at the end.
    pub state_end: [f64; N_STATES_6DOF],
    /// Largest | |q| - 1 | of the quaternion after a step, before its renormalisation.
    pub quaternion_drift_max: f64,
    /// Altitude, air-relative speed, Mach and qbar at the end.
    pub deploy_condition: [f64; 4],
    /// Lattice nodes computed (coupled).
    pub lattice_nodes: usize,
}

/// The initial 6-DOF state of `inputs`: at the entry interface on the inertial x axis,
/// flying east; the attitude is the paper's (Euler angles psi, theta, phi of the
/// aeroballistic frame, then the body rolled by phi_b) about a frame whose z axis is the
/// air-relative entry velocity and whose y axis is horizontal, normal to the trajectory
/// plane (north); the rates (p, q, r) are the aeroballistic ones.
fn initial_state(inputs: &SixDofInputs, translation: Translation) -> State6 {
    let [p, q, r, phi, theta, psi, phib] = inputs.attitude.initial;
    let tp = &inputs.trajectory;
    let (qv, pos, vel) = match translation {
        Translation::Prescribed => ([1.0, 0.0, 0.0, 0.0], Vector3::zeros(), Vector3::zeros()),
        Translation::Coupled => {
            let pos = Vector3::new(EARTH_RADIUS_M + tp.entry_altitude_m, 0.0, 0.0);
            let (sg, cg) = math::sin_cos(tp.entry_flight_path_rad);
            let vel = Vector3::new(sg, cg, 0.0) * tp.entry_speed_m_s;
            let (we, wn) = inputs.wind.at(tp.entry_altitude_m);
            let vrel = vel - Vector3::new(0.0, we, wn);
            let z = vrel.normalize();
            let up = Vector3::x();
            let yv = up.cross(&z);
            let y = if yv.norm() > 1e-9 { yv.normalize() } else { Vector3::z() };
            let x = y.cross(&z);
            (quat_from_dcm(&Matrix3::from_columns(&[x, y, z])), pos, vel)
        }
    };
    let qb = quat_mul(
        &quat_mul(&qv, &quat_from_euler_321(psi, theta, phi)),
        &quat_axis(0, phib),
    );
    let (s, c) = math::sin_cos(phib);
    let mut y = State6::zeros();
    y.fixed_rows_mut::<3>(0).copy_from(&pos);
    y.fixed_rows_mut::<3>(3).copy_from(&vel);
    y.fixed_rows_mut::<4>(6).copy_from_slice(&qb);
    y[10] = p;
    y[11] = q * c + r * s;
    y[12] = -q * s + r * c;
    y[13] = phib;
    y
}

/// The quaternion of a rotation matrix (Shepperd's method).
pub fn quat_from_dcm(m: &Matrix3<f64>) -> Quat {
    let tr = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
    let q = if tr > 0.0 {
        let s = 2.0 * (1.0 + tr).sqrt();
        [
            0.25 * s,
            (m[(2, 1)] - m[(1, 2)]) / s,
            (m[(0, 2)] - m[(2, 0)]) / s,
            (m[(1, 0)] - m[(0, 1)]) / s,
        ]
    } else if m[(0, 0)] > m[(1, 1)] && m[(0, 0)] > m[(2, 2)] {
        let s = 2.0 * (1.0 + m[(0, 0)] - m[(1, 1)] - m[(2, 2)]).sqrt();
        [
            (m[(2, 1)] - m[(1, 2)]) / s,
            0.25 * s,
            (m[(0, 1)] + m[(1, 0)]) / s,
            (m[(0, 2)] + m[(2, 0)]) / s,
        ]
    } else if m[(1, 1)] > m[(2, 2)] {
        let s = 2.0 * (1.0 + m[(1, 1)] - m[(0, 0)] - m[(2, 2)]).sqrt();
        [
            (m[(0, 2)] - m[(2, 0)]) / s,
            (m[(0, 1)] + m[(1, 0)]) / s,
            0.25 * s,
            (m[(1, 2)] + m[(2, 1)]) / s,
        ]
    } else {
        let s = 2.0 * (1.0 + m[(2, 2)] - m[(0, 0)] - m[(1, 1)]).sqrt();
        [
            (m[(1, 0)] - m[(0, 1)]) / s,
            (m[(0, 2)] + m[(2, 0)]) / s,
            (m[(1, 2)] + m[(2, 1)]) / s,
            0.25 * s,
        ]
    };
    let n = quat_norm(&q);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Wrap an angle to (-pi, pi].
fn wrap_pi(a: f64) -> f64 {
    // a.rem_euclid(TAU), the same bits, without the software fmod for the angles of a run:
    // rem_euclid is fmod (exact, with the sign of a: -(|a| mod TAU) for a < 0) plus TAU when
    // negative, and rem_tau is that fmod for a >= 0
    let r = if a >= 0.0 {
        crate::tables::rem_tau(a)
    } else {
        -crate::tables::rem_tau(-a)
    };
    let t = if r < 0.0 { r + std::f64::consts::TAU } else { r };
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

impl SixDofSystem<'_> {
    /// The state in the 7-state model's terms, [p, q_A, r_A, phi, theta, psi, phi_b]:
    /// theta = alpha - 90 deg; prescribed: phi, psi the Euler angles of the paper's
    /// (non-rolling) frame about the fixed velocity frame; coupled: phi = phi_a - phi_b
    /// wrapped to (-180, 180] deg (the paper's Euler roll: the angle from its frame to the
    /// plane of alpha) and psi NaN (no fixed velocity frame to measure it from).
    fn aeroballistic_state(&self, t: f64, y: &State6) -> [f64; 7] {
        match self.local(t, y) {
            Some(l) => self.aeroballistic_state_at(&l, y),
            None => [f64::NAN; 7],
        }
    }

    /// [`Self::aeroballistic_state`] from the state's flight condition `l`.
    fn aeroballistic_state_at(&self, l: &Local, y: &State6) -> [f64; 7] {
        self.aeroballistic_state_from(l, y, &self.angles(l, y))
    }

    /// [`Self::aeroballistic_state_at`] with the state's angles `ang` already computed.
    fn aeroballistic_state_from(&self, l: &Local, y: &State6, ang: &AeroAngles) -> [f64; 7] {
        let theta = ang.alpha_with(self.trig) - std::f64::consts::FRAC_PI_2;
        let (phi, psi) = match self.flight {
            Flight::Prescribed { .. } => {
                let frame = l.c * dcm(&quat_axis(0, -y[13]));
                let (psi, _, phi) = euler_321(&frame);
                (phi, psi)
            }
            Flight::Coupled { .. } => {
                let phi_a = if self.axes == MomentAxes::AlphaPlane {
                    ang.frame_roll
                } else {
                    self.trig.atan2(l.v_body.y, l.v_body.z)
                };
                (wrap_pi(phi_a - y[13]), f64::NAN)
            }
        };
        [ang.p, ang.q, ang.r, phi, theta, psi, y[13]]
    }

    fn trigger_condition(&self, t: f64, y: &State6) -> Option<TriggerCondition> {
        self.local(t, y).map(|l| trigger_condition_at(t, &l))
    }
}

fn trigger_condition_at(t: f64, l: &Local) -> TriggerCondition {
    TriggerCondition {
        t_s: t,
        altitude_m: l.altitude_m,
        pressure_pa: l.pressure_pa,
        mach: l.cond.mach,
        qbar_pa: l.cond.qbar_pa,
    }
}

impl SixDofSystem<'_> {}

/// Renormalise the quaternion of `y`; returns | |q| - 1 | before.
fn renormalise(y: &mut State6) -> f64 {
    let q = quat_of(y);
    let n = quat_norm(&q);
    for k in 6..10 {
        y[k] /= n;
    }
    (n - 1.0).abs()
}

/// The buffers of a thread's previous coupled run (its flight record, when the caller gave
/// it back with [`recycle_flight`], and its lattice's tables), reused by the thread's next
/// one: a run then writes into memory that is already allocated and mapped instead of
/// asking the allocator for about a megabyte that it has just returned to the system (the
/// page faults were 5 % of a sample's time). Only capacity is reused: every buffer is
/// emptied first, so a run's results do not depend on what ran before on its thread.
#[derive(Default)]
struct Buffers {
    flight: Option<Trajectory>,
    y7: Vec<[f64; 7]>,
    grid: Vec<u64>,
    lattice: Option<AeroLattice>,
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

/// The thread's buffers, taken (the pool is left empty: a nested run allocates its own).
fn take_buffers() -> Buffers {
    BUFFERS.with(|b| std::mem::take(&mut *b.borrow_mut()))
}

/// Give the flight record of a coupled run ([`SixDofResult::flight`]) back once read: the
/// thread's next coupled run records into its buffers.
pub fn recycle_flight(flight: Trajectory) {
    BUFFERS.with(|b| {
        let mut b = b.borrow_mut();
        if b.flight.is_none() {
            b.flight = Some(flight);
        }
    });
}

/// The flight record of the coupled model (one node per step).
struct Record {
    traj: Trajectory,
    y7: Vec<[f64; 7]>,
    /// Per node after the first: its index n on the step grid t0 + n dt (the event's: one
    /// past the last grid node).
    grid: Vec<u64>,
}

/// `v` emptied, with room for [`RECORD_RESERVE_STEPS`].
fn emptied<T>(mut v: Vec<T>) -> Vec<T> {
    v.clear();
    v.reserve(RECORD_RESERVE_STEPS);
    v
}

impl Record {
    /// An empty record in the buffers `b` (taken from it).
    fn new(t0: f64, dt: f64, b: &mut Buffers) -> Self {
        let old = b.flight.take().unwrap_or_default();
        let v = emptied;
        Record {
            traj: Trajectory {
                t0,
                dt,
                t: v(old.t),
                altitude_m: v(old.altitude_m),
                speed_m_s: v(old.speed_m_s),
                flight_path_rad: v(old.flight_path_rad),
                range_m: v(old.range_m),
                mach: v(old.mach),
                qbar_pa: v(old.qbar_pa),
                density_kg_m3: v(old.density_kg_m3),
                viscosity_pa_s: v(old.viscosity_pa_s),
                pressure_pa: v(old.pressure_pa),
                reynolds_per_m: v(old.reynolds_per_m),
                drag_coefficient: v(old.drag_coefficient),
            },
            y7: emptied(std::mem::take(&mut b.y7)),
            grid: emptied(std::mem::take(&mut b.grid)),
        }
    }

    /// The recorded flight (taken), its unrecorded columns NaN.
    fn flight(&mut self) -> Trajectory {
        let mut f = std::mem::take(&mut self.traj);
        let n = f.t.len();
        for col in [&mut f.flight_path_rad, &mut f.range_m, &mut f.drag_coefficient] {
            col.resize(n, f64::NAN);
        }
        f
    }

    /// Record the step end (t, y) and return the trigger's view of it.
    fn push(&mut self, sys: &SixDofSystem, t: f64, y: &State6) -> Option<TriggerCondition> {
        self.push_local(sys, t, y, sys.local(t, y))
    }

    /// [`Record::push`] with the state's flight condition `l` already computed.
    fn push_local(&mut self, sys: &SixDofSystem, t: f64, y: &State6, l: Option<Local>) -> Option<TriggerCondition> {
        self.push_local_angles(sys, t, y, l, None)
    }

    /// [`Record::push_local`] with the state's angles also computed (`ang`, when `l` is Some).
    fn push_local_angles(
        &mut self,
        sys: &SixDofSystem,
        t: f64,
        y: &State6,
        l: Option<Local>,
        ang: Option<&AeroAngles>,
    ) -> Option<TriggerCondition> {
        let (c, h, p, rho, mu) = match l {
            Some(l) => (l.cond, l.altitude_m, l.pressure_pa, l.density_kg_m3, l.viscosity_pa_s),
            None => (
                FlightCondition {
                    speed_m_s: f64::NAN,
                    qbar_pa: f64::NAN,
                    mach: f64::NAN,
                    reynolds_per_m: f64::NAN,
                },
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
            ),
        };
        // flight path angle, range and drag coefficient are not recorded (nothing reads them;
        // they would cost two transcendentals a step): NaN, filled in by `Record::flight`
        self.traj.push_condition(t, h, &c, rho, mu, p);
        self.y7.push(match (l.as_ref(), ang) {
            (Some(l), Some(ang)) => sys.aeroballistic_state_from(l, y, ang),
            (Some(l), None) => sys.aeroballistic_state_at(l, y),
            (None, _) => [f64::NAN; 7],
        });
        l.map(|l| trigger_condition_at(t, &l))
    }
}

/// Simulate one sample with the 6-DOF model. `traj` is the flight of the prescribed
/// configuration (and is not used by the coupled one, which may pass any trajectory).
pub fn simulate_six_dof(v: &Vehicle, traj: &Trajectory, inputs: &SixDofInputs, opts: &SixDofOptions) -> SixDofResult {
    let y0 = initial_state(inputs, opts.translation);
    let sopts = &opts.sim;
    let model = MomentModel::new(&v.aero, inputs.attitude.x_cg_m, inputs.attitude.aero);
    let inertia = Inertia::new(&v.config.mass.tensor());
    let bad = |status: Status, detail: String, t: f64| SixDofResult {
        sim: SimulationResult {
            status,
            status_detail: detail,
            t_end_s: t,
            y_end: inputs.attitude.initial,
            t_spin_stop_s: f64::NAN,
            p_peak_maxq_rad_s: 0.0,
            r_peak_rad_s: inputs.attitude.initial[2].abs(),
            alpha_dev_peak_rad: 0.0,
            steps: 0,
            history: History::default(),
            t_line_stretch_s: t,
            y_line_stretch: inputs.attitude.initial,
        },
        flight: Trajectory::default(),
        state_end: y0.as_slice().try_into().expect("14 states"),
        quaternion_drift_max: 0.0,
        deploy_condition: [f64::NAN; 4],
        lattice_nodes: 0,
    };
    if let Err(e) = limits::DT_S.check(sopts.dt_s) {
        return bad(Status::InvalidInput, e.to_string(), inputs.trajectory.entry_time_s);
    }
    let Some(inertia) = inertia else {
        return bad(
            Status::InvalidInput,
            "the inertia tensor is singular".into(),
            inputs.trajectory.entry_time_s,
        );
    };
    let mass_kg = v.config.mass.mass_kg * inputs.trajectory.mass_scale;
    match opts.translation {
        Translation::Prescribed => {
            let t_stop = match super::stop_time(&opts.trigger, traj, sopts) {
                Ok(t) => t,
                Err(why) => return bad(Status::NotDeployed, why, traj.t0),
            };
            let timeline = AeroTimeline::new(&v.aero, &model.stations, traj);
            let sys = SixDofSystem {
                arm_max: model.stations.arm.iter().fold(0.0, |m, &x| m.max(x)),
                pair: v.aero.pair_constants(model.stations.x_cg).with_lookup(sopts.lookup),
                model,
                inertia,
                mass_kg,
                drag_scale: inputs.trajectory.drag_scale,
                flight: Flight::Prescribed { timeline, traj },
                axes: opts.axes,
                aerodynamics: sopts.aerodynamics,
                trig: sopts.trig,
            };
            run_prescribed(&sys, traj, y0, t_stop, sopts)
        }
        Translation::Coupled => {
            let mut buffers = take_buffers();
            let lattice = match buffers.lattice.take() {
                Some(old) => AeroLattice::recycled(old, &v.aero, &model.stations, opts.lattice, sopts.node_sums),
                None => AeroLattice::with_sums(&v.aero, &model.stations, opts.lattice, sopts.node_sums),
            };
            let sys = SixDofSystem {
                arm_max: model.stations.arm.iter().fold(0.0, |m, &x| m.max(x)),
                pair: v.aero.pair_constants(model.stations.x_cg).with_lookup(sopts.lookup),
                model,
                inertia,
                mass_kg,
                drag_scale: inputs.trajectory.drag_scale,
                flight: Flight::Coupled {
                    lattice: RefCell::new(lattice),
                    wind: inputs.wind,
                    density_scale: inputs.trajectory.density_scale,
                    atmosphere: opts.atmosphere,
                    cursor: Default::default(),
                },
                axes: opts.axes,
                aerodynamics: sopts.aerodynamics,
                trig: sopts.trig,
            };
            let plan = coupled_plan(v, &inputs.trajectory, sopts);
            let res = run_coupled(&sys, inputs.trajectory.entry_time_s, y0, opts, plan, &mut buffers);
            if let Flight::Coupled { lattice, .. } = sys.flight {
                buffers.lattice = Some(lattice.into_inner());
            }
            BUFFERS.with(|b| {
                let mut b = b.borrow_mut();
                if b.lattice.is_none() {
                    *b = buffers;
                }
            });
            res
        }
    }
}

/// The coupled model's step plan, fixed before the run: uniform, or the scheme's entry
/// phase ([`StepSchedule::Entry`]: `multiplier` dt until qbar first reaches its fraction of
/// the peak) placed on the sample's point-mass trajectory (the same entry state, scales and
/// atmosphere; integrated only through its qbar peak,
/// [`Trajectory::integrate_through_peak_qbar`]). The coupled flight's own qbar differs
/// from it by a few per cent near the peak (its drag is the attitude's C_A, C_N), and the
/// phase ends at 5 % of the peak, where the attitude motion is still a free rotation; a
/// trajectory that fails to integrate gives the uniform plan.
fn coupled_plan(v: &Vehicle, tp: &TrajectoryParams, sopts: &SimulationOptions) -> StepPlan {
    match sopts.schedule {
        StepSchedule::Uniform => StepPlan::UNIFORM,
        schedule @ StepSchedule::Entry { .. } => Trajectory::integrate_through_peak_qbar(v, tp)
            .map_or(StepPlan::UNIFORM, |traj| schedule.plan(&traj, sopts.dt_s)),
    }
}

#[allow(clippy::too_many_arguments)]
fn finish(
    sys: &SixDofSystem,
    status: Status,
    detail: String,
    t: f64,
    y: &State6,
    summary: Summary,
    steps: usize,
    history: History,
    flight: Trajectory,
    drift: f64,
) -> SixDofResult {
    let y7 = sys.aeroballistic_state(t, y);
    let l = sys.local(t, y);
    let deploy_condition = l.map_or([f64::NAN; 4], |l| {
        [l.altitude_m, l.cond.speed_m_s, l.cond.mach, l.cond.qbar_pa]
    });
    let lattice_nodes = match &sys.flight {
        Flight::Coupled { lattice, .. } => lattice.borrow().len(),
        Flight::Prescribed { .. } => 0,
    };
    SixDofResult {
        sim: SimulationResult::new(status, detail, t, y7, summary, steps, history),
        flight,
        state_end: y.as_slice().try_into().expect("14 states"),
        quaternion_drift_max: drift,
        deploy_condition,
        lattice_nodes,
    }
}

/// The prescribed configuration: the 7-state model's step grid and stop time.
fn run_prescribed(
    sys: &SixDofSystem,
    traj: &Trajectory,
    y0: State6,
    t_stop: f64,
    sopts: &SimulationOptions,
) -> SixDofResult {
    let mut y = y0;
    let mut t = traj.t0;
    let s7 = |t: f64, y: &State6| super::State::from(sys.aeroballistic_state(t, y));
    let mut observer = SummaryObserver::new(traj, t, &s7(t, &y), sopts.history_every);
    let (mut status, mut detail) = (Status::Ok, String::new());
    let (mut steps, mut drift) = (0, 0.0f64);
    let dt = sopts.dt_s;
    let n_full = ((t_stop - t) / dt).floor() as usize;
    let mut prev = s7(t, &y);
    for k in 0..=n_full {
        let h = if k < n_full { dt } else { t_stop - t };
        if h <= MIN_LAST_STEP_S {
            break;
        }
        let mut y_new = rk4_step(sys, t, &y, h);
        let t_new = if k < n_full {
            traj.t0 + (k + 1) as f64 * dt
        } else {
            t_stop
        };
        steps += 1;
        if !y_new.iter().all(|c| c.is_finite()) {
            status = Status::NonFinite;
            detail = format!("a state became non-finite in the step from t = {t:.3} s to {t_new:.3} s");
            break;
        }
        drift = drift.max(renormalise(&mut y_new));
        let next = s7(t_new, &y_new);
        observer.step(Some(k as u64 + 1), t, &prev, t_new, &next, h);
        y = y_new;
        t = t_new;
        prev = next;
    }
    let (summary, history) = observer.finish(t, &prev);
    finish(sys, status, detail, t, &y, summary, steps, history, traj.clone(), drift)
}

/// The coupled model: steps on the grid t0 + k dt until the trigger fires, the event found
/// within its step and integrated by a partial step.
fn run_coupled(
    sys: &SixDofSystem,
    t0: f64,
    y0: State6,
    opts: &SixDofOptions,
    plan: StepPlan,
    buffers: &mut Buffers,
) -> SixDofResult {
    let sopts = &opts.sim;
    let dt = sopts.dt_s;
    let trigger = &opts.trigger;
    let mut record = Record::new(t0, dt, buffers);
    let (mut y, mut t) = (y0, t0);
    let c0 = record.push(sys, t, &y);
    let (mut status, mut detail) = (Status::NotDeployed, String::new());
    let (mut steps, mut drift) = (0, 0.0f64);
    let n_max = match sopts.t_stop_s {
        Some(ts) => ((ts - t0) / dt).ceil().max(0.0) as usize,
        None => (MAX_FLIGHT_TIME_S / dt).ceil() as usize,
    };
    let watch = TriggerWatch::new(*trigger);
    let residual = |t: f64, y: &State6| sys.trigger_condition(t, y).map_or(f64::NAN, |c| watch.residual(&c));
    let mut g = c0.map_or(f64::NAN, |c| watch.observe(&c));
    if sopts.t_stop_s.is_none() && g >= 0.0 {
        status = Status::Ok; // already at the switch pressure at entry
    }
    let mut n: u64 = 0;
    // the derivative at the step's start (t, y): computed at the end of the previous step
    // from the flight condition the trigger and the record needed there (the same bits)
    let mut k1_next: Option<State6> = None;
    while status != Status::Ok && (n as usize) < n_max {
        let n_next = n + plan.multiplier_at(n);
        let mut t_new = t0 + n_next as f64 * dt;
        if let Some(ts) = sopts.t_stop_s {
            t_new = t_new.min(ts);
        }
        let h = t_new - t;
        if h <= MIN_LAST_STEP_S {
            break;
        }
        let k1 = k1_next.take().unwrap_or_else(|| sys.derivative(t, &y));
        let mut y_new = rk4_step_from(sys, t, &y, h, k1);
        steps += 1;
        if !y_new.iter().all(|c| c.is_finite()) {
            status = Status::NonFinite;
            detail = format!(
                "a state became non-finite in the step from t = {t:.3} s to {t_new:.3} s (altitude {:.0} m)",
                record.traj.altitude_m.last().copied().unwrap_or(f64::NAN)
            );
            break;
        }
        drift = drift.max(renormalise(&mut y_new));
        let l_new = sys.local(t_new, &y_new);
        let g_new = l_new.map_or(f64::NAN, |l| watch.observe(&trigger_condition_at(t_new, &l)));
        let event = sopts.t_stop_s.is_none() && g_new >= 0.0;
        if event {
            // the event lies in (t, t_new]: regula falsi on partial steps from (t, y)
            let (mut lo, mut g_lo, mut hi, mut g_hi) = (0.0, g, h, g_new);
            let mut best = (h, y_new);
            for _ in 0..EVENT_ITERATIONS {
                let he = lo + (hi - lo) * g_lo / (g_lo - g_hi);
                let mut ye = rk4_step_from(sys, t, &y, he, k1);
                renormalise(&mut ye);
                let ge = residual(t + he, &ye);
                let moved = (he - best.0).abs();
                best = (he, ye);
                if !ge.is_finite() || ge == 0.0 || moved < EVENT_TOLERANCE_S {
                    break;
                }
                if ge < 0.0 {
                    (lo, g_lo) = (he, ge);
                } else {
                    (hi, g_hi) = (he, ge);
                }
            }
            t_new = t + best.0;
            y_new = best.1;
            status = Status::Ok;
        }
        y = y_new;
        t = t_new;
        g = g_new;
        // the next step's first stage, when there is one (it reads the lattice: computed
        // only for a step that will be taken, so that the nodes are those of the flight)
        let next = !event
            && (n_next as usize) < n_max
            && sopts.t_stop_s.is_none_or(|ts| ts - t > MIN_LAST_STEP_S)
            && l_new.as_ref().is_some_and(|l| l.altitude_m >= MIN_ALTITUDE_M + 1.0);
        let _ = if event {
            record.push(sys, t, &y)
        } else if let (true, Some(l)) = (next, l_new.as_ref()) {
            let (k1, ang) = sys.derivative_at(t, &y, l);
            k1_next = Some(k1);
            record.push_local_angles(sys, t, &y, l_new, Some(&ang))
        } else {
            record.push_local(sys, t, &y, l_new)
        };
        record.grid.push(n_next);
        n = n_next;
        if status != Status::Ok && record.traj.altitude_m.last().is_some_and(|&h| h < MIN_ALTITUDE_M + 1.0) {
            break;
        }
    }
    if sopts.t_stop_s.is_some()
        && status == Status::NotDeployed
        && steps > 0
        && (t - sopts.t_stop_s.unwrap_or(t)).abs() <= MIN_LAST_STEP_S
    {
        status = Status::Ok;
    }
    if status == Status::NotDeployed {
        detail = format!(
            "the 6-DOF flight never reached {} (it ended at t = {t:.3} s, altitude {:.0} m)",
            trigger.describe(),
            record.traj.altitude_m.last().copied().unwrap_or(f64::NAN)
        );
    }
    // the summary over the recorded steps, with the windows of this flight's own qbar
    let flight = record.flight();
    let (summary, history) = if flight.len() >= 2 {
        let mut observer = SummaryObserver::new(
            &flight,
            flight.t[0],
            &super::State::from(record.y7[0]),
            sopts.history_every,
        );
        for j in 0..flight.len() - 1 {
            let (a, b) = (super::State::from(record.y7[j]), super::State::from(record.y7[j + 1]));
            observer.step(
                Some(record.grid[j]),
                flight.t[j],
                &a,
                flight.t[j + 1],
                &b,
                flight.t[j + 1] - flight.t[j],
            );
        }
        let last = super::State::from(*record.y7.last().expect("recorded"));
        observer.finish(t, &last)
    } else {
        (Summary::at_start(&record.y7[0]), History::default())
    };
    buffers.y7 = std::mem::take(&mut record.y7);
    buffers.grid = std::mem::take(&mut record.grid);
    let mut res = finish(sys, status, detail, t, &y, summary, steps, history, flight, drift);
    if res.sim.status == Status::Ok && res.sim.y_end.iter().enumerate().any(|(i, x)| i != 5 && !x.is_finite()) {
        res.sim.status = Status::NonFinite;
        res.sim.status_detail = "the deployment state is not finite".into();
    }
    res
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::simulate;
    use crate::wind::WindProfile;

    fn calm() -> &'static WindProfile {
        static CALM: std::sync::OnceLock<WindProfile> = std::sync::OnceLock::new();
        CALM.get_or_init(WindProfile::calm)
    }

    fn inputs(v: &Vehicle) -> SixDofInputs<'static> {
        SixDofInputs {
            attitude: SimulationInputs::nominal(v),
            trajectory: TrajectoryParams::nominal(v),
            wind: SampleWind::new(calm(), 1.0, 0.0),
        }
    }

    /// wrap_pi is (-pi, pi] with the bits of the rem_euclid form it replaced.
    #[test]
    fn wrap_pi_is_the_rem_euclid_form_bit_for_bit() {
        let tau = std::f64::consts::TAU;
        let reference = |a: f64| {
            let t = a.rem_euclid(tau);
            if t > std::f64::consts::PI {
                t - tau
            } else {
                t
            }
        };
        let mut a = -3.0e4;
        while a < 3.0e4 {
            for x in [a, -a, a * (1.0 + 1e-13), tau * (a / tau).round()] {
                assert_eq!(wrap_pi(x).to_bits(), reference(x).to_bits(), "{x}");
            }
            a += 0.7371;
        }
        for x in [
            0.0,
            -0.0,
            tau,
            -tau,
            std::f64::consts::PI,
            -std::f64::consts::PI,
            1e-300,
            -1e-300,
            1e7,
        ] {
            assert_eq!(wrap_pi(x).to_bits(), reference(x).to_bits(), "{x}");
        }
        assert!(wrap_pi(f64::NAN).is_nan());
    }

    /// Torque-free axisymmetric body (Ix = 115, Iy = Iz = 868 kg m^2): the exact solution
    /// has p constant, the body rates (q_b, r_b) rotating at Omega = (Iy - Ix) p / Iy and the
    /// body axis coning about the fixed angular momentum H at |H| / Iy. Returns the error of
    /// the body axis direction and of the body rates after 40 s at step `dt`.
    fn torque_free_error(dt: f64) -> (f64, f64, f64) {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let mut inp = inputs(&v);
        let (p0, q0, r0) = (1.5, 0.03, -0.02);
        inp.attitude.initial = [p0, q0, r0, 0.1, -0.3, 0.2, 0.4];
        let t_stop = traj.t0 + 40.0;
        let sim = SimulationOptions {
            dt_s: dt,
            aerodynamics: false,
            t_stop_s: Some(t_stop),
            ..Default::default()
        };
        let res = simulate_six_dof(&v, &traj, &inp, &SixDofOptions::prescribed(sim, MomentAxes::Paper));
        assert_eq!(res.sim.status, Status::Ok);
        let y0 = initial_state(&inp, Translation::Prescribed);
        let y1 = State6::from(res.state_end);
        let (ix, iy) = (v.config.mass.ix_kg_m2, v.config.mass.iy_kg_m2);
        let tt = t_stop - traj.t0;
        // body rates
        let w0 = Vector3::new(y0[10], y0[11], y0[12]);
        let om = (iy - ix) * w0.x / iy;
        let (c, s) = (math::cos(om * tt), math::sin(om * tt));
        let w_exact = Vector3::new(w0.x, w0.y * c + w0.z * s, -w0.y * s + w0.z * c);
        let w1 = Vector3::new(y1[10], y1[11], y1[12]);
        // body axis: rotated about H by |H|/Iy t (Rodrigues)
        let c0 = dcm(&quat_of(&y0));
        let h = c0 * Vector3::new(ix * w0.x, iy * w0.y, iy * w0.z);
        let (k, ang) = (h.normalize(), h.norm() / iy * tt);
        let x0 = c0.column(0).into_owned();
        let x_exact = x0 * math::cos(ang) + k.cross(&x0) * math::sin(ang) + k * k.dot(&x0) * (1.0 - math::cos(ang));
        let x1 = dcm(&quat_of(&y1)).column(0).into_owned();
        ((x1 - x_exact).norm(), (w1 - w_exact).norm(), res.quaternion_drift_max)
    }

    #[test]
    fn torque_free_matches_the_exact_solution_at_fourth_order() {
        let (ex1, ew1, d1) = torque_free_error(0.4);
        let (ex2, ew2, d2) = torque_free_error(0.2);
        let (ox, ow) = (math::log2(ex1 / ex2), math::log2(ew1 / ew2));
        println!("torque-free 6-DOF: axis errors {ex1:e}, {ex2:e} (order {ox:.3}); rate errors {ew1:e}, {ew2:e} (order {ow:.3}); quaternion drift per step {d1:e}, {d2:e}");
        assert!((3.8..=4.2).contains(&ox), "axis order {ox}");
        assert!((3.8..=4.2).contains(&ow), "rate order {ow}");
        assert!(ex2 < 1e-3 && ew2 < 1e-4, "{ex2:e} {ew2:e}");
        // the drift of |q| in one RK4 step is itself of the truncation order (dt^5)
        assert!(d2 < d1 / 16.0 && d1 < 1e-4, "drift {d1:e}, {d2:e}");
    }

    /// A triaxial body with products of inertia, torque-free: the inertial angular momentum
    /// and the rotational energy are conserved to the RK4 order (errors shrink ~16x per halving).
    #[test]
    fn torque_free_triaxial_conserves_momentum_and_energy() {
        let mut cfg = crate::config::VehicleConfig::paper();
        cfg.mass.iz_kg_m2 = Some(800.0);
        cfg.mass.ixy_kg_m2 = Some(12.0);
        cfg.mass.ixz_kg_m2 = Some(-8.0);
        cfg.mass.iyz_kg_m2 = Some(30.0);
        let v = Vehicle::new(cfg).unwrap();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let inertia = Inertia::new(&v.config.mass.tensor()).unwrap();
        let run = |dt: f64| {
            let mut inp = inputs(&v);
            inp.attitude.initial = [2.0, 0.4, -0.3, 0.2, 0.1, 0.0, 0.0];
            let sim = SimulationOptions {
                dt_s: dt,
                aerodynamics: false,
                t_stop_s: Some(traj.t0 + 30.0),
                ..Default::default()
            };
            let res = simulate_six_dof(&v, &traj, &inp, &SixDofOptions::prescribed(sim, MomentAxes::AlphaPlane));
            let moment = |y: &State6| {
                let w = Vector3::new(y[10], y[11], y[12]);
                (dcm(&quat_of(y)) * (inertia.tensor * w), inertia.energy(&w))
            };
            let (h0, e0) = moment(&initial_state(&inp, Translation::Prescribed));
            let (h1, e1) = moment(&State6::from(res.state_end));
            ((h1 - h0).norm() / h0.norm(), ((e1 - e0) / e0).abs())
        };
        let (h1, e1) = run(0.1);
        let (h2, e2) = run(0.05);
        println!("triaxial torque-free: |dH|/|H| {h1:e} -> {h2:e}, |dE|/E {e1:e} -> {e2:e}");
        assert!(
            h1 / h2 > 10.0 && e1 / e2 > 10.0,
            "not fourth order: H {h1:e}, {h2:e}; E {e1:e}, {e2:e}"
        );
        assert!(h2 < 1e-5 && e2 < 1e-5);
    }

    /// Step 2: where the 7-state assumptions hold (velocity direction fixed, the same flight
    /// condition), the 6-DOF model in the paper's axes is the 7-state model in another
    /// attitude formulation: the deployment rates agree within 0.01 deg/s.
    #[test]
    fn prescribed_flight_in_the_papers_axes_reproduces_the_7_state_model() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let inp = inputs(&v);
        // the prescribed configuration steps uniformly (it ignores the scheme's schedule):
        // the 7-state run it reproduces is the uniform-step one at its step
        let mut sim = SimulationOptions::for_scheme(crate::scheme::Scheme::Legacy);
        sim.dt_s = limits::DEFAULT_DT_S;
        let r7 = simulate(&v, &traj, &inp.attitude, &sim);
        let r6 = simulate_six_dof(&v, &traj, &inp, &SixDofOptions::prescribed(sim, MomentAxes::Paper)).sim;
        assert_eq!((r7.status, r6.status), (Status::Ok, Status::Ok));
        assert_eq!(r7.t_end_s, r6.t_end_s);
        for k in 0..3 {
            let d = (r7.y_end[k] - r6.y_end[k]).to_degrees().abs();
            assert!(
                d < 0.01,
                "rate {k}: {} vs {} deg/s",
                r7.y_end[k].to_degrees(),
                r6.y_end[k].to_degrees()
            );
        }
        assert!((r7.y_end[4] - r6.y_end[4]).to_degrees().abs() < 1e-3);
        assert!((r7.r_peak_rad_s - r6.r_peak_rad_s).to_degrees().abs() < 0.01);
        assert!((r7.t_spin_stop_s - r6.t_spin_stop_s).abs() < 1e-3);
    }

    /// The coupled model deploys at the pressure switch: the state at the event is
    /// integrated to the switch pressure (altitude 4572 m) off the step grid.
    #[test]
    fn coupled_model_deploys_at_the_pressure_switch() {
        let v = Vehicle::paper();
        let inp = inputs(&v);
        let res = simulate_six_dof(
            &v,
            &Trajectory::default(),
            &inp,
            &SixDofOptions::coupled(SimulationOptions::default()),
        );
        assert_eq!(res.sim.status, Status::Ok, "{}", res.sim.status_detail);
        let y = State6::from(res.state_end);
        let h = Vector3::new(y[0], y[1], y[2]).norm() - EARTH_RADIUS_M;
        assert!(
            (h - crate::constants::DEPLOYMENT_ALTITUDE_M).abs() < 1e-3,
            "deployment altitude {h}"
        );
        let frac = ((res.sim.t_end_s - inp.trajectory.entry_time_s) / limits::DEFAULT_DT_S).fract();
        assert!(frac > 1e-6 && frac < 1.0 - 1e-6, "event on the grid: {frac}");
        assert!(res.quaternion_drift_max < 1e-6);
        // the point-mass trajectory reaches the switch within a fraction of a second of it
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let t7 = traj.time_of_pressure(Trajectory::deployment_pressure_pa()).unwrap();
        assert!((t7 - res.sim.t_end_s).abs() < 0.5, "{t7} vs {}", res.sim.t_end_s);
    }

    /// The lattice spacing is converged: halving it changes the nominal deployment rates
    /// by less than 0.01 deg/s and the deployment time by less than 1 ms.
    #[test]
    fn lattice_spacing_converges() {
        let v = Vehicle::paper();
        let inp = inputs(&v);
        let run = |f: f64| {
            let mut o = SixDofOptions::coupled(SimulationOptions::default());
            o.lattice = LatticeSpacing {
                dln_mach: o.lattice.dln_mach * f,
                dlog10_re: o.lattice.dlog10_re * f,
            };
            simulate_six_dof(&v, &Trajectory::default(), &inp, &o)
        };
        let (a, b, c) = (run(2.0), run(1.0), run(0.5));
        let diff = |x: &SixDofResult, y: &SixDofResult| {
            (0..3)
                .map(|k| (x.sim.y_end[k] - y.sim.y_end[k]).to_degrees().abs())
                .fold(0.0, f64::max)
        };
        let (d1, d2) = (diff(&a, &b), diff(&b, &c));
        println!("lattice: nodes {} / {} / {}; max rate change on halving {d1:e} (2x -> 1x), {d2:e} (1x -> 0.5x) deg/s; deployment {:.6} / {:.6} / {:.6} s",
            a.lattice_nodes, b.lattice_nodes, c.lattice_nodes, a.sim.t_end_s, b.sim.t_end_s, c.sim.t_end_s);
        assert!(d2 < 0.01, "{d2}");
        assert!((b.sim.t_end_s - c.sim.t_end_s).abs() < 1e-3);
        assert!(d2 < d1, "no convergence: {d1} then {d2}");
    }

    /// The scheduled scheme's entry phase (steps of 2 dt until qbar first reaches 5 % of the
    /// peak of the sample's point-mass trajectory, fixed before the run) against uniform
    /// steps dt: it saves the entry phase's half steps and moves the nominal deployment
    /// state by less than the uniform run's own step error (its change from dt to dt / 2).
    #[test]
    fn entry_phase_schedule_error_vs_uniform_steps() {
        let v = Vehicle::paper();
        let inp = inputs(&v);
        let run = |schedule: StepSchedule, dt: f64| {
            let sim = SimulationOptions {
                schedule,
                dt_s: dt,
                ..SimulationOptions::default()
            };
            simulate_six_dof(&v, &Trajectory::default(), &inp, &SixDofOptions::coupled(sim))
        };
        let dt = limits::DEFAULT_DT_S;
        let scheduled = run(SimulationOptions::default().schedule, dt);
        let (uniform, half) = (run(StepSchedule::Uniform, dt), run(StepSchedule::Uniform, dt / 2.0));
        for r in [&scheduled, &uniform, &half] {
            assert_eq!(r.sim.status, Status::Ok, "{}", r.sim.status_detail);
        }
        let diff = |x: &SixDofResult, y: &SixDofResult| {
            (0..3)
                .map(|k| (x.sim.y_end[k] - y.sim.y_end[k]).to_degrees().abs())
                .fold(0.0, f64::max)
        };
        let (d_sched, d_step) = (diff(&scheduled, &uniform), diff(&uniform, &half));
        println!(
            "6-DOF entry schedule: {} steps vs {} uniform; max deployment rate change {d_sched:e} deg/s (uniform dt -> dt/2: {d_step:e}); deployment {:.6} / {:.6} / {:.6} s",
            scheduled.sim.steps, uniform.sim.steps, scheduled.sim.t_end_s, uniform.sim.t_end_s, half.sim.t_end_s
        );
        // the paper's entry: 5 % of the peak 19.6 s after entry, 196 long steps instead of 392
        assert!(
            uniform.sim.steps - scheduled.sim.steps > 150,
            "{} vs {}",
            scheduled.sim.steps,
            uniform.sim.steps
        );
        assert!(d_sched < d_step, "schedule {d_sched:e} vs step error {d_step:e} deg/s");
        assert!((scheduled.sim.t_end_s - uniform.sim.t_end_s).abs() < 1e-3);
    }

    /// Galilean check of the wind: a wind uniform in altitude with the entry velocity moved
    /// by the same vector leaves the air-relative flight unchanged (up to the curvature of
    /// the Earth under the 2 km drift), so the deployment state is the calm one.
    #[test]
    fn uniform_wind_is_a_change_of_frame() {
        let v = Vehicle::paper();
        let uniform = WindProfile::new(vec![0.0], vec![12.0], vec![-16.0]).unwrap();
        let calm_in = inputs(&v);
        let windy_in = SixDofInputs {
            wind: SampleWind::new(&uniform, 1.0, 0.0),
            ..calm_in
        };
        let o = SixDofOptions::coupled(SimulationOptions::default());
        let run = |inp: &SixDofInputs, dv: Vector3<f64>| {
            let model = MomentModel::new(&v.aero, inp.attitude.x_cg_m, inp.attitude.aero);
            let sys = SixDofSystem {
                arm_max: model.stations.arm.iter().fold(0.0, |m, &x| m.max(x)),
                pair: v.aero.pair_constants(model.stations.x_cg).with_lookup(o.sim.lookup),
                inertia: Inertia::new(&v.config.mass.tensor()).unwrap(),
                mass_kg: v.config.mass.mass_kg,
                drag_scale: 1.0,
                flight: Flight::Coupled {
                    lattice: RefCell::new(AeroLattice::with_sums(
                        &v.aero,
                        &model.stations,
                        o.lattice,
                        o.sim.node_sums,
                    )),
                    wind: inp.wind,
                    density_scale: 1.0,
                    atmosphere: o.atmosphere,
                    cursor: Default::default(),
                },
                model,
                axes: MomentAxes::AlphaPlane,
                aerodynamics: true,
                trig: o.sim.trig,
            };
            let mut y0 = initial_state(&calm_in, Translation::Coupled);
            for k in 0..3 {
                y0[3 + k] += dv[k];
            }
            run_coupled(
                &sys,
                calm_in.trajectory.entry_time_s,
                y0,
                &o,
                StepPlan::UNIFORM,
                &mut Buffers::default(),
            )
        };
        let a = run(&calm_in, Vector3::zeros());
        let b = run(&windy_in, Vector3::new(0.0, 12.0, -16.0)); // east = y, north = z at the entry point
        assert_eq!((a.sim.status, b.sim.status), (Status::Ok, Status::Ok));
        println!(
            "uniform wind: deployment {} vs {} s, r {} vs {} deg/s",
            a.sim.t_end_s,
            b.sim.t_end_s,
            a.sim.y_end[2].to_degrees(),
            b.sim.y_end[2].to_degrees()
        );
        // the 2.4 km drift lowers the flight over the curved Earth by d^2 / 2R = 0.5 m: 4 ms at 130 m/s
        assert!((a.sim.t_end_s - b.sim.t_end_s).abs() < 5e-3);
        for k in [0, 1, 2, 4] {
            assert!(
                (a.sim.y_end[k] - b.sim.y_end[k]).to_degrees().abs() < 2e-3,
                "state {k}: {} vs {}",
                a.sim.y_end[k],
                b.sim.y_end[k]
            );
        }
        assert!((a.deploy_condition[1] - b.deploy_condition[1]).abs() < 1e-2);
    }

    /// Step 4: with the c.g. 20.4 cm aft of the trim point the vehicle is statically
    /// unstable at 90 deg: the 7-state model stops at its Euler singularity, the 6-DOF model
    /// flies to deployment with status ok and reports its peaks (it leaves broadside by more
    /// than 20 deg; docs/six_dof.md shows where it goes).
    #[test]
    fn tumbling_vehicle_reaches_deployment_in_the_6dof_model() {
        let v = Vehicle::paper();
        let mut inp = inputs(&v);
        inp.attitude.x_cg_m += 0.204;
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let r7 = simulate(&v, &traj, &inp.attitude, &SimulationOptions::default());
        assert_eq!(r7.status, Status::EulerSingularity);
        let r6 = simulate_six_dof(&v, &traj, &inp, &SixDofOptions::coupled(SimulationOptions::default()));
        assert_eq!(r6.sim.status, Status::Ok, "{}", r6.sim.status_detail);
        assert!(
            r6.sim.alpha_dev_peak_rad.to_degrees() > 20.0,
            "peak |alpha - 90| {}",
            r6.sim.alpha_dev_peak_rad.to_degrees()
        );
        assert!(r6.sim.y_end.iter().enumerate().all(|(k, x)| k == 5 || x.is_finite()));
        assert!(r6.sim.r_peak_rad_s.is_finite());
    }
}
