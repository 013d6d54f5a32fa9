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

/// [`rk4_step`] with its first stage k1 = f(t, y) given (a caller that has evaluated the
/// derivative at (t, y) anyway): the same arithmetic, so the same bits.
#[inline]
pub fn rk4_step_from<S: OdeSystem<N>, const N: usize>(sys: &S, t: f64, y: &SVector<f64, N>, h: f64, k1: SVector<f64, N>) -> SVector<f64, N> {
    let k2 = sys.derivative(t + 0.5 * h, &(y + k1 * (0.5 * h)));
    let k3 = sys.derivative(t + 0.5 * h, &(y + k2 * (0.5 * h)));
    let k4 = sys.derivative(t + h, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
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
        (y[0] - (2.0 * t).cos()).abs()
    }

    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        let (e1, e2) = (error(0.02), error(0.01));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.15, "order {order}");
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
        assert!((y[0] - 1.5f64.powi(4)).abs() < 1e-14);
    }
}
