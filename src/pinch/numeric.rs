//! The numerically integrated pad limit surface, eq. 39-43.
//!
//! For a centre of rotation (COR) at distance `l_c` from the pad centre and angle ψ from the
//! y′ axis (Fig. 21), the sliding direction at patch point `r = [x_r, y_r]` is
//! `v̂ = [l_c cos ψ − y_r, l_c sin ψ + x_r] / Λ` (eq. 41), i.e. a unit rotation about the COR
//! point `c = l_c [−sin ψ, cos ψ]`, and the pad friction is
//! `f_t = −∫ μ v̂ p dA` (eq. 39/42), `m_z = −∫ μ (r × v̂) p dA` (eq. 40/43).
//! The integrals are elliptic (no closed form) and are evaluated by a midpoint rule on a polar
//! grid over the disk; the reverse rotation gives the opposite wrench.
use nalgebra::{Vector2, Vector3};

use super::params::{Finger, PinchParams};
use crate::error::Result;

/// A centre of rotation of the pad's relative motion (frame 𝓕′).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cor {
    /// Unit positive rotation about the point `l_c [−sin ψ, cos ψ]` (Fig. 21); `l_c ≥ 0`.
    Finite {
        /// Distance from the pad centre (m).
        l_c: f64,
        /// Angle from the y′ axis (rad).
        psi: f64,
    },
    /// The COR at infinity: pure translation with `v̂ = [cos β, sin β]`.
    AtInfinity {
        /// Direction of the sliding velocity (rad).
        beta: f64,
    },
}

/// The sweep used for fits and plots: `l_c` log-spaced from `10⁻³a` to `10³a` and at 0, ψ over
/// 24 directions, and 24 translation directions.
pub fn cor_sweep(a: f64) -> Vec<Cor> {
    let mut cors = vec![Cor::Finite { l_c: 0.0, psi: 0.0 }];
    let n_psi = 24;
    for j in 0..30 {
        let l_c = a * 10f64.powf(-3.0 + 6.0 * j as f64 / 29.0);
        for i in 0..n_psi {
            let psi = 2.0 * std::f64::consts::PI * i as f64 / n_psi as f64;
            cors.push(Cor::Finite { l_c, psi });
        }
    }
    for i in 0..n_psi {
        let beta = 2.0 * std::f64::consts::PI * i as f64 / n_psi as f64;
        cors.push(Cor::AtInfinity { beta });
    }
    cors
}

/// Midpoint rule on a polar grid of the disk of radius `a`: `(point, area weight)`.
fn patch_quadrature(a: f64, n_r: usize, n_theta: usize) -> Vec<(Vector2<f64>, f64)> {
    let dr = a / n_r as f64;
    let dth = 2.0 * std::f64::consts::PI / n_theta as f64;
    let mut pts = Vec::with_capacity(n_r * n_theta);
    for i in 0..n_r {
        let r = (i as f64 + 0.5) * dr;
        for j in 0..n_theta {
            let th = (j as f64 + 0.5) * dth;
            pts.push((Vector2::new(r * th.cos(), r * th.sin()), r * dr * dth));
        }
    }
    pts
}

/// Pad friction `[f_x, f_y, m_z]` in 𝓕′ for the relative motion about `cor` (eq. 42-43).
fn pad_friction(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
    cor: &Cor,
    quad: &[(Vector2<f64>, f64)],
) -> Vector3<f64> {
    let mut f = Vector3::zeros();
    for (r, w) in quad {
        let v = match *cor {
            Cor::Finite { l_c, psi } => Vector2::new(l_c * psi.cos() - r.y, l_c * psi.sin() + r.x),
            Cor::AtInfinity { beta } => Vector2::new(beta.cos(), beta.sin()),
        };
        let lambda = v.norm();
        if lambda == 0.0 {
            continue;
        }
        let v_hat = v / lambda;
        let wp = params.mu * params.pressure(finger, gamma, r) * w;
        f.x -= wp * v_hat.x;
        f.y -= wp * v_hat.y;
        f.z -= wp * (r.x * v_hat.y - r.y * v_hat.x);
    }
    f
}

/// Points of the numerically integrated limit surface of `finger` at pad distance γ, frame
/// 𝓕′, one per COR and its reverse (so `2 · cors.len()` points).
pub fn numeric_limit_surface(
    params: &PinchParams,
    finger: Finger,
    gamma: f64,
    cors: &[Cor],
) -> Result<Vec<Vector3<f64>>> {
    params.validate()?;
    params.check_gamma(gamma)?;
    let quad = patch_quadrature(params.a, 48, 96);
    let mut out = Vec::with_capacity(2 * cors.len());
    for cor in cors {
        let f = pad_friction(params, finger, gamma, cor, &quad);
        out.push(f);
        out.push(-f);
    }
    Ok(out)
}
