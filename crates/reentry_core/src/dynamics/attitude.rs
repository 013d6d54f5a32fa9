//! The seven attitude equations of the paper, Eq. (6)-(10) (docs/model.md section 7),
//! in aeroballistic axes (which share the body's pitch and yaw rates, not its
//! roll rate), as an [`OdeSystem`] for the fixed-step RK4:
//!
//! dp/dt = L/Ix                                                    (9a)
//! dq/dt = (M - r p Ix)/Iy                                         (9b)
//! dr/dt = (N + q p Ix)/Iy                                         (9c)
//! dphi/dt = (q sin(phi) + r cos(phi)) tan(theta)                  (8a)
//! dtheta/dt = q cos(phi) - r sin(phi)                             (8b, printed with sin(theta): a typo)
//! dpsi/dt = (q sin(phi) + r cos(phi)) / cos(theta)                (8c)
//! dphi_b/dt = p                                                   (10)
//!
//! The moments L, M, N are Eq. (11) from the sample's [`AeroTimeline`]. The inertial z
//! axis is along the (nominal) velocity, so alpha = 90 deg + theta.
//! State vector order: [p, q, r, phi, theta, psi, phi_b], rad and rad/s.

use super::timeline::{AeroTimeline, StageConstants, StageState, TimelineAt};
use crate::aero::moments::MomentModel;
use crate::rk4::OdeSystem;
use crate::trig::Trig;
use nalgebra::SVector;
use std::cell::RefCell;

/// Number of attitude states.
pub const N_STATES: usize = 7;

/// The attitude state [p, q, r, phi, theta, psi, phi_b].
pub type State = SVector<f64, N_STATES>;

/// The attitude ODE of one sample.
pub struct AttitudeSystem<'a> {
    /// Moment model (vehicle aero, stations, sample parameters).
    pub model: MomentModel<'a>,
    /// The flight-condition parts of the moments at the trajectory nodes.
    pub timeline: AeroTimeline,
    /// Ix, kg m^2.
    pub ix: f64,
    /// Iy = Iz, kg m^2.
    pub iy: f64,
    /// False to switch the aerodynamic moments off (torque-free verification).
    pub aerodynamics: bool,
    /// How sin and cos of the angles are evaluated.
    pub trig: Trig,
    /// The stage constants for [`crate::tables::Lookup::Uniform`]
    /// ([`MomentModel::moments_at_state_uniform`]); None: the source path.
    pub uniform: Option<StageConstants>,
    /// The timeline at the last stage's time (RK4's two midpoint stages, and often the
    /// last stage of a step and the first of the next, share their time).
    /// Held in place (a stage reads it by reference: no copy of its 17 numbers per stage).
    pub last_at: RefCell<Option<(f64, TimelineAt)>>,
}

impl AttitudeSystem<'_> {
    /// `f` of the timeline at `t`, shared with the previous stage when at the same time.
    #[inline(always)]
    fn with_timeline_at<R>(&self, t: f64, f: impl FnOnce(&TimelineAt) -> R) -> R {
        let mut cache = self.last_at.borrow_mut();
        match &*cache {
            Some((t_at, at)) if t_at.to_bits() == t.to_bits() => f(at),
            _ => f(&cache.insert((t, self.timeline.at(t))).1),
        }
    }
}

impl OdeSystem<7> for AttitudeSystem<'_> {
    /// Eq. (8)-(10) with the moments of Eq. (11): by [`MomentModel::moments_at_state_uniform`]
    /// when the stage constants are there ([`crate::tables::Lookup::Uniform`], equal to the
    /// source path's to rounding), else [`MomentModel::moments_at_state`]. The attitude
    /// equations keep their divisions in both (not 1/cos(theta) once and products: a midpoint
    /// stage can fall on theta = 90 deg to the last bit, where tan(theta) ~ 1e16 and the
    /// step's outcome, flagged at the Euler limit or not, hangs on that bit; test
    /// `test_theta0_near_89_deg_hits_the_euler_singularity`).
    #[inline]
    fn derivative(&self, t: f64, y: &State) -> State {
        let (p, q, r, phi, theta, phib) = (y[0], y[1], y[2], y[3], y[4], y[6]);
        let (st, ct) = self.trig.sin_cos(theta);
        let [l, m, n] = if self.aerodynamics {
            let (sin_phib, cos_phib) = self.trig.sin_cos(phib);
            // alpha = 90 deg + theta: sin(alpha) = cos(theta), cos(alpha) = -sin(theta)
            let x = StageState {
                p,
                q,
                r,
                sin_a: ct,
                cos_a: -st,
                phib,
                sin_phib,
                cos_phib,
            };
            self.with_timeline_at(t, |at| match &self.uniform {
                Some(k) => self.model.moments_at_state_uniform(&self.timeline, at, &x, k),
                None => self.model.moments_at_state(&self.timeline, at, &x),
            })
        } else {
            [0.0; 3]
        };
        let (sf, cf) = self.trig.sin_cos(phi);
        let a = q * sf + r * cf;
        State::from([
            l / self.ix,
            (m - r * p * self.ix) / self.iy,
            (n + q * p * self.ix) / self.iy,
            a * st / ct,
            q * cf - r * sf,
            a / ct,
            p,
        ])
    }
}
