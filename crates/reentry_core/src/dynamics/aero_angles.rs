//! The mapping of an arbitrary attitude onto the paper's aeroballistic quantities
//! (derivation in `docs/six_dof.md`, section "Mapping").
//!
//! With the air-relative velocity of the vehicle in body axes v_b = (u, v, w), |v_b| = V:
//!
//! - total angle of attack: cos(alpha) = u / V, sin(alpha) = sqrt(v^2 + w^2) / V, alpha in [0, pi]
//!   (0: nose first), the paper's alpha = 90 deg + theta;
//! - aerodynamic roll angle: phi_a = atan2(v, w), the roll of the body about its axis
//!   measured from the plane of alpha; the transverse velocity is along
//!   (0, sin(phi_a), cos(phi_a)) in body axes;
//! - the aeroballistic frame of that plane: x_A = x_b, z_A = (0, sin(phi_a), cos(phi_a)) (the
//!   direction of the transverse velocity), y_A = z_A x x_A = (0, cos(phi_a), -sin(phi_a)),
//!   normal to the plane of alpha. The paper's frame at Euler roll phi = 0 is exactly this
//!   frame, and its body roll angle phi_b is then phi_a.
//! - rates resolved in it: p (body spin), q_A = omega . y_A (rate in the plane of alpha,
//!   positive increasing alpha), r_A = omega . z_A (the transverse rate about the axis in
//!   the plane of alpha, normal to the body axis: the paper's flat-spin yaw rate r when the
//!   body is broadside, alpha = 90 deg).
//!
//! The paper's 7-state model keeps its aeroballistic frame non-rolling (Eq. 9, its roll
//! rate is zero) and uses the integrated spin angle phi_b (Eq. 10, dphi_b/dt = p) where
//! this mapping has phi_a; the two differ by the paper's Euler roll angle,
//! phi_a = phi + phi_b. [`AeroAngles::with_frame_roll`] builds the same quantities for any
//! frame roll angle, so that the 6-DOF model can also be run in the paper's axes
//! (verification step 2).

use crate::math;
use crate::trig::Trig;
use nalgebra::Vector3;

/// The aeroballistic quantities of one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AeroAngles {
    /// sin(alpha) >= 0.
    pub sin_alpha: f64,
    /// cos(alpha).
    pub cos_alpha: f64,
    /// Roll angle of the aeroballistic frame from the body (rad): its y_A axis is
    /// (0, cos, -sin) and z_A (0, sin, cos) in body axes.
    pub frame_roll: f64,
    /// cos(frame_roll).
    pub cos_roll: f64,
    /// sin(frame_roll).
    pub sin_roll: f64,
    /// Spin rate about the body axis, rad/s.
    pub p: f64,
    /// Rate about y_A, rad/s.
    pub q: f64,
    /// Rate about z_A, rad/s.
    pub r: f64,
}

impl AeroAngles {
    /// The quantities in the frame of the plane of alpha (frame roll = phi_a) for the
    /// air-relative velocity `v_body` (m/s) and the body rates `omega` (rad/s).
    /// At alpha = 0 or 180 deg exactly (no transverse velocity) phi_a is taken as 0.
    #[inline(always)]
    pub fn alpha_plane(v_body: &Vector3<f64>, omega: &Vector3<f64>) -> Self {
        Self::alpha_plane_with(v_body, omega, Trig::Libm)
    }

    /// [`AeroAngles::alpha_plane`] with phi_a = atan2(v, w) evaluated as `trig` says.
    #[inline(always)]
    pub fn alpha_plane_with(v_body: &Vector3<f64>, omega: &Vector3<f64>, trig: Trig) -> Self {
        let vt = (v_body.y * v_body.y + v_body.z * v_body.z).sqrt();
        let (s, c) = if vt > 0.0 {
            (v_body.y / vt, v_body.z / vt)
        } else {
            (0.0, 1.0)
        };
        Self::build(v_body, omega, trig.atan2(v_body.y, v_body.z), s, c)
    }

    /// The quantities in a frame rolled by `frame_roll` from the body (the paper's frame:
    /// frame_roll = phi_b).
    #[inline(always)]
    pub fn with_frame_roll(v_body: &Vector3<f64>, omega: &Vector3<f64>, frame_roll: f64) -> Self {
        let (s, c) = math::sin_cos(frame_roll);
        Self::build(v_body, omega, frame_roll, s, c)
    }

    #[inline(always)]
    fn build(v_body: &Vector3<f64>, omega: &Vector3<f64>, frame_roll: f64, s: f64, c: f64) -> Self {
        let vt2 = v_body.y * v_body.y + v_body.z * v_body.z;
        let speed = (vt2 + v_body.x * v_body.x).sqrt();
        let (sin_alpha, cos_alpha) = if speed > 0.0 {
            (vt2.sqrt() / speed, v_body.x / speed)
        } else {
            (1.0, 0.0)
        };
        AeroAngles {
            sin_alpha,
            cos_alpha,
            frame_roll,
            cos_roll: c,
            sin_roll: s,
            p: omega.x,
            q: omega.y * c - omega.z * s,
            r: omega.y * s + omega.z * c,
        }
    }

    /// Total angle of attack alpha, rad, in [0, pi].
    pub fn alpha(&self) -> f64 {
        self.alpha_with(Trig::Libm)
    }

    /// [`AeroAngles::alpha`] evaluated as `trig` says.
    pub fn alpha_with(&self, trig: Trig) -> f64 {
        trig.atan2(self.sin_alpha, self.cos_alpha)
    }

    /// A vector given in the aeroballistic frame (x_A, y_A, z_A) in body axes.
    #[inline(always)]
    pub fn to_body(&self, a: [f64; 3]) -> Vector3<f64> {
        let (s, c) = (self.sin_roll, self.cos_roll);
        Vector3::new(a[0], a[1] * c + a[2] * s, -a[1] * s + a[2] * c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::rigid_body::{dcm, quat_axis, quat_from_euler_321, quat_mul};

    /// The paper's frame: Euler angles (psi, theta, phi) from an inertial frame whose z axis
    /// is the velocity, the body rolled by phi_b from it. The mapping must give
    /// alpha = 90 deg + theta, phi_a = phi + phi_b, and, in the paper's frame
    /// (frame roll phi_b), back the rates (p, q, r) that built omega.
    #[test]
    fn reproduces_the_papers_angles() {
        for &(psi, theta, phi, phib) in &[(0.3, -0.35, 0.0, 0.7), (1.2, 0.2, 0.4, -2.0), (-2.0, 0.05, -1.1, 3.0)] {
            let q = quat_mul(&quat_from_euler_321(psi, theta, phi), &quat_axis(0, phib));
            let c = dcm(&q);
            let v_body = c.transpose() * Vector3::new(0.0, 0.0, 130.0);
            let (p, qq, r) = (0.3, -0.05, 0.9);
            // omega in body axes from the aeroballistic rates (p, q, r): rotate by phi_b
            let omega = Vector3::new(
                p,
                qq * math::cos(phib) + r * math::sin(phib),
                -qq * math::sin(phib) + r * math::cos(phib),
            );
            let a = AeroAngles::alpha_plane(&v_body, &omega);
            assert!((a.alpha() - (std::f64::consts::FRAC_PI_2 + theta)).abs() < 1e-13);
            let d = (a.frame_roll - (phi + phib)).rem_euclid(std::f64::consts::TAU);
            assert!(
                !(1e-12..=std::f64::consts::TAU - 1e-12).contains(&d),
                "phi_a {} vs {}",
                a.frame_roll,
                phi + phib
            );
            let b = AeroAngles::with_frame_roll(&v_body, &omega, phib);
            assert!((b.p - p).abs() < 1e-15 && (b.q - qq).abs() < 1e-14 && (b.r - r).abs() < 1e-14);
            // at phi = 0 both frames coincide
            if phi == 0.0 {
                assert!((a.q - qq).abs() < 1e-14 && (a.r - r).abs() < 1e-14);
            }
            // to_body inverts the resolution of the rates
            let back = b.to_body([b.p, b.q, b.r]);
            assert!((back - omega).norm() < 1e-14);
        }
    }

    #[test]
    fn broadside_transverse_velocity_is_along_z_a() {
        // body rolled by 30 deg, velocity broadside: z_A is the velocity direction
        let v_body = Vector3::new(0.0, 50.0 * 0.5, 50.0 * 0.75f64.sqrt());
        let a = AeroAngles::alpha_plane(&v_body, &Vector3::zeros());
        assert!((a.alpha() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((a.frame_roll - 30f64.to_radians()).abs() < 1e-15);
        let z_a = a.to_body([0.0, 0.0, 1.0]);
        assert!((z_a - v_body / 50.0).norm() < 1e-15);
    }
}
