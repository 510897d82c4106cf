//! The cubic polynomial of §VII-A (4): fixed by its end positions and velocities.
use nalgebra::Vector3;

/// A vector cubic `a₀ + a₁t + a₂t² + a₃t³` on `[0, T]` from `p(0), ṗ(0), p(T), ṗ(T)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic {
    a: [Vector3<f64>; 4],
    duration: f64,
}

impl Cubic {
    /// The Hermite cubic through `(p0, v0)` at 0 and `(p1, v1)` at `duration > 0`.
    pub fn new(
        p0: Vector3<f64>,
        v0: Vector3<f64>,
        p1: Vector3<f64>,
        v1: Vector3<f64>,
        duration: f64,
    ) -> Self {
        let t = duration;
        let d = p1 - p0;
        let a2 = (d * 3.0 - (v0 * 2.0 + v1) * t) / (t * t);
        let a3 = ((v0 + v1) * t - d * 2.0) / (t * t * t);
        Self {
            a: [p0, v0, a2, a3],
            duration,
        }
    }

    /// Duration T.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Position, velocity and acceleration at `t`.
    pub fn eval(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let [a0, a1, a2, a3] = self.a;
        (
            a0 + (a1 + (a2 + a3 * t) * t) * t,
            a1 + (a2 * 2.0 + a3 * (3.0 * t)) * t,
            a2 * 2.0 + a3 * (6.0 * t),
        )
    }
}
