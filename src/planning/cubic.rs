//! The cubic polynomial of §VII-A (4): fixed by its end positions and velocities.
use nalgebra::Vector3;

use crate::dual::Real;

/// A vector cubic `a₀ + a₁t + a₂t² + a₃t³` on `[0, T]` from `p(0), ṗ(0), p(T), ṗ(T)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic<T = f64> {
    a: [Vector3<T>; 4],
    duration: T,
}

impl<T: Real> Cubic<T> {
    /// The Hermite cubic through `(p0, v0)` at 0 and `(p1, v1)` at `duration > 0`.
    pub fn new(
        p0: Vector3<T>,
        v0: Vector3<T>,
        p1: Vector3<T>,
        v1: Vector3<T>,
        duration: T,
    ) -> Self {
        let t = duration;
        let d = p1 - p0;
        let (two, three) = (T::from(2.0), T::from(3.0));
        let a2 = (d * three - (v0 * two + v1) * t) / (t * t);
        let a3 = ((v0 + v1) * t - d * two) / (t * t * t);
        Self {
            a: [p0, v0, a2, a3],
            duration,
        }
    }

    /// Duration T.
    pub fn duration(&self) -> T {
        self.duration
    }

    /// Position, velocity and acceleration at `t`.
    pub fn eval(&self, t: T) -> (Vector3<T>, Vector3<T>, Vector3<T>) {
        let [a0, a1, a2, a3] = self.a;
        (
            a0 + (a1 + (a2 + a3 * t) * t) * t,
            a1 + (a2 * T::from(2.0) + a3 * (t * 3.0)) * t,
            a2 * T::from(2.0) + a3 * (t * 6.0),
        )
    }
}
