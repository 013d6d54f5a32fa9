//! Classical fixed-step fourth-order Runge-Kutta (Kutta 1901; docs/model.md section 7):
//!
//! k1 = f(t, y), k2 = f(t + h/2, y + h k1/2), k3 = f(t + h/2, y + h k2/2),
//! k4 = f(t + h, y + h k3), y(t + h) = y + h (k1 + 2 k2 + 2 k3 + k4) / 6.
//!
//! States are `nalgebra::SVector`s on the stack: a step does not allocate.

use nalgebra::SVector;

/// A system of N first-order ODEs dy/dt = f(t, y).
pub trait OdeSystem<const N: usize> {
    /// The derivative f(t, y).
    fn derivative(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
}

/// One RK4 step of size `h` from (t, y).
#[inline]
pub fn rk4_step<S: OdeSystem<N>, const N: usize>(sys: &S, t: f64, y: &SVector<f64, N>, h: f64) -> SVector<f64, N> {
    rk4_step_from(sys, t, y, h, sys.derivative(t, y))
}

/// [`rk4_step`] with its first stage k1 = f(t, y) given (a caller that evaluated the
/// derivative at (t, y) anyway, at the end of its previous step, or that takes several
/// steps from the same (t, y)): the same arithmetic, so the same bits as [`rk4_step`] (test
/// `step_with_k1_is_rk4_step_bit_for_bit`).
#[inline]
pub fn rk4_step_from<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &SVector<f64, N>,
    h: f64,
    k1: SVector<f64, N>,
) -> SVector<f64, N> {
    let k2 = sys.derivative(t + 0.5 * h, &(y + k1 * (0.5 * h)));
    let k3 = sys.derivative(t + 0.5 * h, &(y + k2 * (0.5 * h)));
    let k4 = sys.derivative(t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Two systems' [`rk4_step`]s, `(sys, t, y, h)` each, stage by stage in turn: the same
/// operations on each as [`rk4_step`] (the same bits); the two independent chains of
/// dependent operations give the core work for each other's latencies
/// (the attitude runs of `dynamics::simulate_pair`).
#[inline]
#[allow(clippy::type_complexity)]
pub fn rk4_step_pair<S: OdeSystem<N>, const N: usize>(
    a: (&S, f64, &SVector<f64, N>, f64),
    b: (&S, f64, &SVector<f64, N>, f64),
) -> (SVector<f64, N>, SVector<f64, N>) {
    let ((sa, ta, ya, ha), (sb, tb, yb, hb)) = (a, b);
    let k1a = sa.derivative(ta, ya);
    let k1b = sb.derivative(tb, yb);
    rk4_step_from_pair((sa, ta, ya, ha, k1a), (sb, tb, yb, hb, k1b))
}

/// [`rk4_step_pair`] with each first stage k1 given (as [`rk4_step_from`]): the same bits
/// as two [`rk4_step_from`] calls (the point-mass trajectories of a pair).
#[inline]
#[allow(clippy::type_complexity)]
pub fn rk4_step_from_pair<S: OdeSystem<N>, const N: usize>(
    a: (&S, f64, &SVector<f64, N>, f64, SVector<f64, N>),
    b: (&S, f64, &SVector<f64, N>, f64, SVector<f64, N>),
) -> (SVector<f64, N>, SVector<f64, N>) {
    let ((sa, ta, ya, ha, k1a), (sb, tb, yb, hb, k1b)) = (a, b);
    let k2a = sa.derivative(ta + 0.5 * ha, &(ya + k1a * (0.5 * ha)));
    let k2b = sb.derivative(tb + 0.5 * hb, &(yb + k1b * (0.5 * hb)));
    let k3a = sa.derivative(ta + 0.5 * ha, &(ya + k2a * (0.5 * ha)));
    let k3b = sb.derivative(tb + 0.5 * hb, &(yb + k2b * (0.5 * hb)));
    let k4a = sa.derivative(ta + ha, &(ya + k3a * ha));
    let k4b = sb.derivative(tb + hb, &(yb + k3b * hb));
    (
        ya + (k1a + k2a * 2.0 + k3a * 2.0 + k4a) * (ha / 6.0),
        yb + (k1b + k2b * 2.0 + k3b * 2.0 + k4b) * (hb / 6.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;
    use nalgebra::Vector2;

    struct Oscillator(f64);
    impl OdeSystem<2> for Oscillator {
        fn derivative(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[1], -self.0 * self.0 * y[0])
        }
    }

    fn error(h: f64) -> f64 {
        let sys = Oscillator(2.0);
        let n = (5.0 / h).round() as usize;
        let mut y = Vector2::new(1.0, 0.0);
        for i in 0..n {
            y = rk4_step(&sys, i as f64 * h, &y, h);
        }
        let t = n as f64 * h;
        (y[0] - math::cos(2.0 * t)).abs()
    }

    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        let (e1, e2) = (error(0.02), error(0.01));
        let order = math::log2(e1 / e2);
        assert!((order - 4.0).abs() < 0.15, "order {order}");
    }

    #[test]
    fn step_with_k1_is_rk4_step_bit_for_bit() {
        // a non-linear system, so that any change in the stages' arithmetic shows in the bits
        struct Pendulum;
        impl OdeSystem<2> for Pendulum {
            fn derivative(&self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
                Vector2::new(
                    y[1],
                    -math::sin(y[0]) * (1.0 + 0.1 * t).sqrt() - 0.3 * y[1] * y[1].abs(),
                )
            }
        }
        let mut y = Vector2::new(1.1, -0.4);
        for k in 0..200 {
            let (t, h) = (k as f64 * 0.037, 0.037 + 1e-3 * (k % 7) as f64);
            let a = rk4_step(&Pendulum, t, &y, h);
            let b = rk4_step_from(&Pendulum, t, &y, h, Pendulum.derivative(t, &y));
            assert_eq!(
                (a[0].to_bits(), a[1].to_bits()),
                (b[0].to_bits(), b[1].to_bits()),
                "step {k}"
            );
            y = a;
        }
    }

    #[test]
    fn step_pair_is_two_rk4_steps_bit_for_bit() {
        // two different systems at different times and steps: each lane's result is its own
        // rk4_step's, to the bit (the pair only interleaves the stages)
        struct Damped(f64);
        impl OdeSystem<2> for Damped {
            fn derivative(&self, t: f64, y: &Vector2<f64>) -> Vector2<f64> {
                Vector2::new(
                    y[1],
                    -math::sin(y[0]) * self.0 * (1.0 + 0.1 * t).sqrt() - 0.3 * y[1] * y[1].abs(),
                )
            }
        }
        let (sa, sb) = (Damped(1.0), Damped(2.7));
        let (mut ya, mut yb) = (Vector2::new(1.1, -0.4), Vector2::new(-0.2, 3.0));
        for k in 0..300 {
            let (ta, ha) = (k as f64 * 0.037, 0.037 + 1e-3 * (k % 7) as f64);
            let (tb, hb) = (5.0 + k as f64 * 0.05, 0.05);
            let (pa, pb) = rk4_step_pair((&sa, ta, &ya, ha), (&sb, tb, &yb, hb));
            let (a, b) = (rk4_step(&sa, ta, &ya, ha), rk4_step(&sb, tb, &yb, hb));
            assert_eq!(
                [pa[0].to_bits(), pa[1].to_bits(), pb[0].to_bits(), pb[1].to_bits()],
                [a[0].to_bits(), a[1].to_bits(), b[0].to_bits(), b[1].to_bits()],
                "step {k}"
            );
            // and the two lanes are not the same computation
            assert_ne!(a, b);
            (ya, yb) = (a, b);
        }
    }

    struct Poly;
    impl OdeSystem<1> for Poly {
        fn derivative(&self, t: f64, _y: &SVector<f64, 1>) -> SVector<f64, 1> {
            SVector::<f64, 1>::new(4.0 * t * t * t)
        }
    }

    #[test]
    fn exact_for_cubic_quadrature() {
        // RK4 reduces to Simpson's rule for y' = f(t): exact for t^3.
        let y = rk4_step(&Poly, 1.0, &SVector::<f64, 1>::new(1.0), 0.5);
        assert!((y[0] - math::powi(1.5f64, 4)).abs() < 1e-14);
    }
}
