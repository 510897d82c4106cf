//! Body-frame relative motion, eq. 18-20.
use nalgebra::{Matrix3, Vector3};

/// `T(θ)` of eq. 18: rotates the planar part of `r_fᴮ` into world axes, keeps the angle.
#[allow(non_snake_case)]
pub fn T(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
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
pub struct RelativeMotion {
    /// Position (`[x, y, θ]`).
    pub r: Vector3<f64>,
    /// Velocity.
    pub rd: Vector3<f64>,
    /// Acceleration.
    pub rdd: Vector3<f64>,
}

impl RelativeMotion {
    /// World-axes `r_f, ṙ_f, r̈_f` from body-frame `r_fᴮ, ṙ_fᴮ, r̈_fᴮ` for object angle θ with
    /// rate θ̇ and acceleration θ̈ (eq. 18-20).
    pub fn to_world(&self, theta: f64, theta_d: f64, theta_dd: f64) -> RelativeMotion {
        let t = T(theta);
        let td = t_prime(theta) * theta_d;
        let tdd = t_second(theta) * (theta_d * theta_d) + t_prime(theta) * theta_dd;
        RelativeMotion {
            r: t * self.r,
            rd: td * self.r + t * self.rd,
            rdd: tdd * self.r + 2.0 * td * self.rd + t * self.rdd,
        }
    }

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
