//! Rigid-body kinematics and dynamics for the 6-DOF model (`docs/six_dof.md`):
//!
//! - attitude as a unit quaternion q = (w, x, y, z) that maps body to inertial
//!   components, v_i = q v_b q*, with dq/dt = q (x) (0, omega_b) / 2 (omega_b the body
//!   rates p, q, r in body axes);
//! - Euler's equations with the full inertia tensor I (body axes, products of inertia
//!   allowed): I d(omega)/dt = M - omega x (I omega);
//! - the 3-2-1 Euler angles (psi about z, theta about the new y, phi about the new x) of
//!   the paper's Eq. (8), to set the initial attitude and to read a frame back.
//!
//! Nothing here allocates.

use crate::math;
use nalgebra::{Matrix3, Vector3};

/// A quaternion (w, x, y, z).
pub type Quat = [f64; 4];

/// The identity rotation.
pub const QUAT_IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// The Hamilton product a (x) b.
#[inline(always)]
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The rotation by `angle` (rad) about the frame's own axis `axis` (0 = x, 1 = y, 2 = z).
#[inline]
pub fn quat_axis(axis: usize, angle: f64) -> Quat {
    let (s, c) = math::sin_cos(0.5 * angle);
    let mut q = [c, 0.0, 0.0, 0.0];
    q[1 + axis] = s;
    q
}

/// The frame rotated from the reference by the 3-2-1 Euler angles: Rz(psi) Ry(theta) Rx(phi).
pub fn quat_from_euler_321(psi: f64, theta: f64, phi: f64) -> Quat {
    quat_mul(&quat_mul(&quat_axis(2, psi), &quat_axis(1, theta)), &quat_axis(0, phi))
}

/// The norm |q|.
#[inline(always)]
pub fn quat_norm(q: &Quat) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

/// The direction cosine matrix C (body to reference: v_ref = C v_body) of a quaternion,
/// normalised on the fly (so that an RK4 stage's slightly non-unit quaternion is still
/// a rotation).
#[inline(always)]
pub fn dcm(q: &Quat) -> Matrix3<f64> {
    let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    let s = 2.0 / n2;
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    Matrix3::new(
        1.0 - s * (y * y + z * z),
        s * (x * y - w * z),
        s * (x * z + w * y),
        s * (x * y + w * z),
        1.0 - s * (x * x + z * z),
        s * (y * z - w * x),
        s * (x * z - w * y),
        s * (y * z + w * x),
        1.0 - s * (x * x + y * y),
    )
}

/// dq/dt = q (x) (0, omega) / 2 for body rates `omega` (rad/s).
#[inline(always)]
pub fn quat_rate(q: &Quat, omega: &Vector3<f64>) -> Quat {
    let r = quat_mul(q, &[0.0, omega.x, omega.y, omega.z]);
    [0.5 * r[0], 0.5 * r[1], 0.5 * r[2], 0.5 * r[3]]
}

/// The 3-2-1 Euler angles (psi, theta, phi) of the DCM `c` (frame to reference):
/// theta = -asin(C31), psi = atan2(C21, C11), phi = atan2(C32, C33).
pub fn euler_321(c: &Matrix3<f64>) -> (f64, f64, f64) {
    let theta = math::asin((-c[(2, 0)]).clamp(-1.0, 1.0));
    (
        math::atan2(c[(1, 0)], c[(0, 0)]),
        theta,
        math::atan2(c[(2, 1)], c[(2, 2)]),
    )
}

/// The inertia tensor and its inverse (body axes, kg m^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// The tensor I.
    pub tensor: Matrix3<f64>,
    /// Its inverse.
    pub inverse: Matrix3<f64>,
}

impl Inertia {
    /// From the rows of the tensor (see `MassConfig::tensor`); None if singular.
    pub fn new(rows: &[[f64; 3]; 3]) -> Option<Self> {
        let tensor = Matrix3::from_fn(|i, j| rows[i][j]);
        tensor.try_inverse().map(|inverse| Inertia { tensor, inverse })
    }

    /// Euler's equations: d(omega)/dt = I^-1 (M - omega x (I omega)), body axes.
    #[inline(always)]
    pub fn angular_acceleration(&self, omega: &Vector3<f64>, moment: &Vector3<f64>) -> Vector3<f64> {
        let h = self.tensor * omega;
        self.inverse * (moment - omega.cross(&h))
    }

    /// Rotational kinetic energy omega . I omega / 2, J.
    pub fn energy(&self, omega: &Vector3<f64>) -> f64 {
        0.5 * omega.dot(&(self.tensor * omega))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_angles_round_trip_and_the_body_x_axis() {
        let (psi, theta, phi) = (0.7, -0.4, 2.1);
        let c = dcm(&quat_from_euler_321(psi, theta, phi));
        let (a, b, d) = euler_321(&c);
        assert!((a - psi).abs() < 1e-14 && (b - theta).abs() < 1e-14 && (d - phi).abs() < 1e-14);
        // the body x axis in the reference frame: (cos t cos p, cos t sin p, -sin t)
        let x = c.column(0);
        assert!((x[0] - math::cos(theta) * math::cos(psi)).abs() < 1e-15);
        assert!((x[1] - math::cos(theta) * math::sin(psi)).abs() < 1e-15);
        assert!((x[2] + math::sin(theta)).abs() < 1e-15);
        assert!((c.transpose() * c - Matrix3::identity()).norm() < 1e-14);
    }

    #[test]
    fn principal_moments_of_a_rotated_tensor() {
        // diag(1, 2, 3) rotated by 0.7 rad about x: products appear, eigenvalues stay
        let r = dcm(&quat_axis(0, 0.7));
        let t = r * Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)) * r.transpose();
        let rows = [
            [t[(0, 0)], t[(0, 1)], t[(0, 2)]],
            [t[(1, 0)], t[(1, 1)], t[(1, 2)]],
            [t[(2, 0)], t[(2, 1)], t[(2, 2)]],
        ];
        let p = crate::config::principal_moments(&rows);
        assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12 && (p[2] - 3.0).abs() < 1e-12);
    }
}
