//! Body-frame relative motion, eq. 18-20.
use nalgebra::{Matrix3, Vector3};

use crate::dual::Real;

/// `T(θ)` of eq. 18: rotates the planar part of `r_fᴮ` into world axes, keeps the angle.
#[allow(non_snake_case)]
pub fn T<S: Real>(theta: S) -> Matrix3<S> {
    let (s, c) = theta.sin_cos();
    let (o, l) = (S::zero(), S::one());
    Matrix3::new(c, -s, o, s, c, o, o, o, l)
}

/// An angle wrapped into [−π, π).
pub fn wrap_angle(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// A grasp `[x, y, θ]` with θ in degrees (as scenario files and reports write it).
pub fn grasp_in_degrees(r: &Vector3<f64>) -> [f64; 3] {
    [r.x, r.y, r.z.to_degrees()]
}

/// The distance between two grasps `r_fᴮ = [x, y, θ]`: `[mm, deg]`, the angle the shorter way.
pub fn grasp_error(a: &Vector3<f64>, b: &Vector3<f64>) -> [f64; 2] {
    [
        1e3 * (a.xy() - b.xy()).norm(),
        wrap_angle(a.z - b.z).abs().to_degrees(),
    ]
}

/// `dT/dθ`.
fn t_prime(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0)
}

/// `d²T/dθ²`.
fn t_second(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(-c, s, 0.0, -s, -c, 0.0, 0.0, 0.0, 0.0)
}

/// A relative configuration and its first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeMotion<T = f64> {
    /// Position (`[x, y, θ]`).
    pub r: Vector3<T>,
    /// Velocity.
    pub rd: Vector3<T>,
    /// Acceleration.
    pub rdd: Vector3<T>,
}

impl<T: Real> RelativeMotion<T> {
    /// World-axes `r_f, ṙ_f, r̈_f` from body-frame `r_fᴮ, ṙ_fᴮ, r̈_fᴮ` for object angle θ with
    /// rate θ̇ and acceleration θ̈ (eq. 18-20).
    pub fn to_world(&self, theta: T, theta_d: T, theta_dd: T) -> RelativeMotion<T> {
        // `T r`, `Ṫ r + T ṙ` and `T̈ r + 2Ṫ ṙ + T r̈` written out: T, dT/dθ and d²T/dθ² turn
        // the planar part only (their third rows are `[0, 0, 1]`, 0, 0), and one sin/cos serves
        // all three; entry for entry the products of the matrix form, in its order
        let (s, c) = theta.sin_cos();
        let (r, rd, rdd) = (&self.r, &self.rd, &self.rdd);
        let turn = |m: [T; 4], v: &Vector3<T>| [m[0] * v.x + m[1] * v.y, m[2] * v.x + m[3] * v.y];
        let t = [c, -s, s, c];
        let td = [-s * theta_d, -c * theta_d, c * theta_d, -s * theta_d];
        let w2 = theta_d * theta_d;
        let tdd = [
            -c * w2 + -s * theta_dd,
            s * w2 + -c * theta_dd,
            -s * w2 + c * theta_dd,
            -c * w2 + -s * theta_dd,
        ];
        let td2 = td.map(|x| x * 2.0);
        let (p, dp1, dp2) = (turn(t, r), turn(td, r), turn(t, rd));
        let (a1, a2, a3) = (turn(tdd, r), turn(td2, rd), turn(t, rdd));
        RelativeMotion {
            r: Vector3::new(p[0], p[1], r.z),
            rd: Vector3::new(dp1[0] + dp2[0], dp1[1] + dp2[1], rd.z),
            rdd: Vector3::new(a1[0] + a2[0] + a3[0], a1[1] + a2[1] + a3[1], rdd.z),
        }
    }
}

impl RelativeMotion {
    /// The inverse of [`RelativeMotion::to_world`]: body-frame motion from world-axes motion.
    pub fn to_body(&self, theta: f64, theta_d: f64, theta_dd: f64) -> RelativeMotion {
        let t_inv = T(theta).transpose();
        let td = t_prime(theta) * theta_d;
        let tdd = t_second(theta) * (theta_d * theta_d) + t_prime(theta) * theta_dd;
        let r = t_inv * self.r;
        let rd = t_inv * (self.rd - td * r);
        let rdd = t_inv * (self.rdd - tdd * r - 2.0 * td * rd);
        RelativeMotion { r, rd, rdd }
    }
}
